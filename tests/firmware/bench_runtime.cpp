// Benchmark of the daemon loop (not a test): the synthetic bar model (synthetic_model.h, m = 2,
// 200×160 masks) and a frame stream from a file, through the real Daemon with a free-running
// soft trigger, JSON lines to /dev/null. Prints one JSON object: trigger → pose latency
// percentiles from the daemon's own histogram, and frame sets per second.
//   bench_runtime [--n N] [--frames F] [--write-demo DIR]
// --write-demo also leaves DIR/model.blob and DIR/stream.bin for trying mocapd by hand:
//   mocapd --blob DIR/model.blob < DIR/stream.bin
#include <fcntl.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>

#include "blob_writer.h"
#include "mocap/runtime/daemon.h"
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
}  // namespace

int main(int argc, char** argv) {
  int32_t n = 256;
  int32_t frame_count = 2000;
  std::string demo_dir;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--n") {
      n = std::atoi(argv[i + 1]);
    } else if (key == "--frames") {
      frame_count = std::atoi(argv[i + 1]);
    } else if (key == "--write-demo") {
      demo_dir = argv[i + 1];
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
  return exit == DaemonExit::kInputEnded ? 0 : 1;
}
