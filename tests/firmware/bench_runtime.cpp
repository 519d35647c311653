// Benchmark of the daemon loop (not a test): the synthetic bar model (synthetic_model.h, m = 2,
// 200×160 masks) and a frame stream from a file, through the real Daemon with a free-running
// soft trigger, JSON lines to /dev/null. Prints one JSON object: trigger → pose latency
// percentiles from the daemon's own histogram, and frame sets per second.
//   bench_runtime [--n N] [--frames F] [--write-demo DIR] [--vmc on]
// --write-demo also leaves DIR/model.blob and DIR/stream.bin for trying mocapd by hand:
//   mocapd --blob DIR/model.blob < DIR/stream.bin
// --vmc on also runs the two-bar model on the MakeHuman skeleton with the VMC stream off and on
// (to a UDP socket on the loopback), runs interleaved, and prints a second object: the bundle's
// bytes, the time of one encoding, the time of each pose's VMC record (encode + send) and the
// loop's frame sets per second either way.
#include <fcntl.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <fstream>
#include <memory>
#include <string>

#include "blob_writer.h"
#include "mocap/runtime/daemon.h"
#include "mocap/runtime/vmc_output.h"
#include "runtime_test_support.h"

using namespace mocap;
using namespace mocap::test;

namespace {
void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) {
    std::fprintf(stderr, "bench_runtime: cannot write %s\n", path.c_str());
    std::exit(1);
  }
}
// Times each record() of the recorder it wraps.
class TimedRecorder final : public PoseRecorder {
 public:
  explicit TimedRecorder(PoseRecorder& inner, size_t capacity) : inner_(inner) { times_ns_.reserve(capacity); }
  bool record(const Estimate& estimate) override {
    const uint64_t start_ns = monotonic_now_ns();
    const bool ok = inner_.record(estimate);
    if (times_ns_.size() < times_ns_.capacity()) times_ns_.push_back(monotonic_now_ns() - start_ns);
    return ok;
  }
  const char* error() const override { return inner_.error(); }
  std::vector<uint64_t>& times_ns() { return times_ns_; }

 private:
  PoseRecorder& inner_;
  std::vector<uint64_t> times_ns_;
};

struct VmcRun {
  double frame_sets_per_s = 0;
  uint64_t poses = 0;
};

// One pass of the two-bar stream through the daemon, with `recorder` (may be null).
VmcRun run_two_bar(const std::string& stream_path, Estimator& estimator, const PoseLayout& layout,
                   PoseRecorder* recorder) {
  const int in = ::open(stream_path.c_str(), O_RDONLY);
  const int out = ::open("/dev/null", O_WRONLY);
  StreamCameraSource source(in, "stream");
  if (in < 0 || out < 0 || !source.open()) std::exit(1);
  SoftTrigger trigger(0.0);
  FdPoseOutput output(out);
  DaemonLoopConfig loop;
  loop.sync.camera_count = 2;
  auto daemon = std::make_unique<Daemon>(trigger, source, estimator, layout, output, loop);
  if (recorder != nullptr && !daemon->add_pose_recorder(recorder)) std::exit(1);
  const volatile std::sig_atomic_t stop = 0;
  const uint64_t start_ns = monotonic_now_ns();
  if (daemon->run(&stop) != DaemonExit::kInputEnded) std::exit(1);
  VmcRun r;
  r.frame_sets_per_s = static_cast<double>(daemon->counters().triggers) /
                       (static_cast<double>(monotonic_now_ns() - start_ns) * 1e-9);
  r.poses = daemon->counters().poses;
  ::close(in);
  ::close(out);
  return r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int bench_vmc(int32_t n, int32_t frame_count, const TempDir& dir) {
  const std::vector<uint8_t> blob_bytes = write_blob(makehuman_two_bar_model(n, 77));
  std::vector<StreamRecord> records;
  for (int32_t i = 0; i < frame_count; ++i) {
    StreamRecord r;
    r.sequence = static_cast<uint64_t>(i);
    r.timestamp_ns = r.sequence * 33'333'333ull;
    r.masks = two_bar_scene(0.2 + 1.2 * (i % 97) / 97.0, 1.4 - 1.1 * (i % 89) / 89.0);
    records.push_back(std::move(r));
  }
  const std::string stream_path = dir.write("two_bar.bin", frame_stream_bytes(records));
  BlobView blob;
  if (!open_blob(blob_bytes.data(), blob_bytes.size(), blob).ok()) return 1;
  auto estimator = std::make_unique<Estimator>();
  if (!estimator->init(blob, EstimatorConfig{}).ok()) return 1;
  PoseLayout layout;
  if (!pose_layout_from_blob(blob, layout)) return 1;
  UdpReceiver rx;
  auto vmc = std::make_unique<VmcOutput>();
  if (!vmc->open(blob, "127.0.0.1", rx.port())) {
    std::fprintf(stderr, "bench_runtime: %s\n", vmc->error());
    return 1;
  }
  constexpr int kRounds = 3;
  TimedRecorder timed(*vmc, static_cast<size_t>(kRounds) * static_cast<size_t>(frame_count));
  std::vector<double> off, on;
  uint64_t poses = 0;
  for (int round = 0; round < kRounds; ++round) {
    off.push_back(run_two_bar(stream_path, *estimator, layout, nullptr).frame_sets_per_s);
    const VmcRun r = run_two_bar(stream_path, *estimator, layout, &timed);
    on.push_back(r.frame_sets_per_s);
    poses += r.poses;
  }
  // The encoding alone, without the send: a pose with every joint turned.
  VmcBundle bundle;
  if (!bundle.layout(blob)) return 1;
  Estimate pose;
  pose.joint_count = 2;
  for (auto& q : pose.joint_rotations) q[0] = 0.8f, q[1] = 0.6f;
  constexpr int kEncodes = 100000;
  const uint64_t encode_start_ns = monotonic_now_ns();
  for (int i = 0; i < kEncodes; ++i) bundle.encode(pose, static_cast<float>(i));
  const double encode_ns = static_cast<double>(monotonic_now_ns() - encode_start_ns) / kEncodes;
  std::vector<uint64_t>& t = timed.times_ns();
  if (t.empty()) return 1;
  double sum = 0;
  for (uint64_t v : t) sum += static_cast<double>(v);
  std::sort(t.begin(), t.end());
  std::printf("{\"bench\":\"runtime_vmc\",\"n\":%d,\"m\":2,\"bones\":%d,\"bundle_bytes\":%zu,\"poses\":%llu,"
              "\"encode_ns\":%.0f,\"record_ns\":{\"mean\":%.0f,\"p50\":%llu,\"p99\":%llu,\"max\":%llu},"
              "\"frame_sets_per_s\":{\"vmc_off\":%.1f,\"vmc_on\":%.1f},\"bundles_refused\":%llu}\n",
              n, kVmcBoneCount, vmc->bundle_size(), static_cast<unsigned long long>(poses), encode_ns, sum / static_cast<double>(t.size()),
              static_cast<unsigned long long>(t[t.size() / 2]), static_cast<unsigned long long>(t[t.size() * 99 / 100]),
              static_cast<unsigned long long>(t.back()), median(off), median(on),
              static_cast<unsigned long long>(vmc->bundles_refused()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int32_t n = 256;
  int32_t frame_count = 2000;
  std::string demo_dir;
  bool vmc = false;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--n") {
      n = std::atoi(argv[i + 1]);
    } else if (key == "--frames") {
      frame_count = std::atoi(argv[i + 1]);
    } else if (key == "--write-demo") {
      demo_dir = argv[i + 1];
    } else if (key == "--vmc") {
      vmc = std::strcmp(argv[i + 1], "on") == 0;
    } else {
      std::fprintf(stderr, "bench_runtime: unknown option %s\n", key.c_str());
      return 2;
    }
  }
  if (n < 2 || n > kMaxN || frame_count < 1) {
    std::fprintf(stderr, "bench_runtime: --n must be 2..%d and --frames >= 1\n", kMaxN);
    return 2;
  }
  const std::vector<uint8_t> blob_bytes = write_blob(bar_model(n, 0.0, 1.5));
  // 97 distinct angles inside the model's range, cycled.
  std::vector<StreamRecord> records;
  for (int32_t i = 0; i < frame_count; ++i)
    records.push_back(bar_record(static_cast<uint64_t>(i), 0.05 + 1.4 * (i % 97) / 97.0));
  const std::vector<uint8_t> stream = frame_stream_bytes(records);

  TempDir dir;
  const std::string stream_path = dir.write("stream.bin", stream);
  if (!demo_dir.empty()) {
    write_bytes(demo_dir + "/model.blob", blob_bytes);
    write_bytes(demo_dir + "/stream.bin", stream);
  }
  BlobView blob;
  if (!open_blob(blob_bytes.data(), blob_bytes.size(), blob).ok()) return 1;
  auto estimator = std::make_unique<Estimator>();
  EstimatorConfig config;
  if (!estimator->init(blob, config).ok()) return 1;
  PoseLayout layout;
  if (!pose_layout_from_blob(blob, layout)) return 1;
  const int in = ::open(stream_path.c_str(), O_RDONLY);
  const int out = ::open("/dev/null", O_WRONLY);
  StreamCameraSource source(in, "stream");
  if (in < 0 || out < 0 || !source.open()) return 1;
  SoftTrigger trigger(0.0);
  FdPoseOutput output(out);
  DaemonLoopConfig loop;
  loop.sync.camera_count = 2;
  auto daemon = std::make_unique<Daemon>(trigger, source, *estimator, layout, output, loop);
  const volatile std::sig_atomic_t stop = 0;
  const uint64_t start_ns = monotonic_now_ns();
  const DaemonExit exit = daemon->run(&stop);
  const double seconds = static_cast<double>(monotonic_now_ns() - start_ns) * 1e-9;
  ::close(in);
  ::close(out);
  const RuntimeCounters& c = daemon->counters();
  std::printf("{\"bench\":\"runtime_loop\",\"n\":%d,\"m\":2,\"frame_px\":\"200x160\",\"frame_sets\":%llu,"
              "\"poses\":%llu,\"input_ended\":%s,\"latency_us\":{\"p50\":%llu,\"p99\":%llu,\"max\":%llu},"
              "\"frame_sets_per_s\":%.1f}\n",
              n, static_cast<unsigned long long>(c.triggers), static_cast<unsigned long long>(c.poses),
              exit == DaemonExit::kInputEnded ? "true" : "false",
              static_cast<unsigned long long>(c.latency.percentile_us(0.5)),
              static_cast<unsigned long long>(c.latency.percentile_us(0.99)),
              static_cast<unsigned long long>(c.latency.max_us()), static_cast<double>(c.triggers) / seconds);
  if (exit != DaemonExit::kInputEnded) return 1;
  return vmc ? bench_vmc(n, frame_count, dir) : 0;
}
