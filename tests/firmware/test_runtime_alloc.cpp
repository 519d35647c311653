// Proves DESIGN §6 for the daemon: after start-up, the per-frame path allocates nothing.
//
// Every allocation in the process is counted by the hooks of firmware/testing/alloc_counter.h,
// which replace the C allocator itself and operator new, so also those made inside libc (stdio,
// strerror, ...) are seen. Counting starts when start-up is done, right before the loop waits for
// its first trigger, and covers every trigger: frames read, synced, estimated, formatted and
// written, drops included. The loop is run in this process both directly (Daemon::run) and
// through mocapd_main, whose hooks (MocapdExtensions::before_first_trigger and
// after_last_trigger) arm and stop the count; there every output of the host is covered: stdout,
// UDP, the VMC stream and the BVH recording, with each method.
//
// Under AddressSanitizer the allocator belongs to ASan and the hooks wrap our own objects only,
// missing libc's allocations, so the tests are skipped (the release and cross builds run them).
#include <doctest/doctest.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "blob_writer.h"
#include "mocap/runtime/daemon.h"
#include "runtime_test_support.h"

#if defined(__SANITIZE_ADDRESS__)
#define MOCAP_ALLOC_HOOKS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MOCAP_ALLOC_HOOKS 0
#endif
#endif
#ifndef MOCAP_ALLOC_HOOKS
#define MOCAP_ALLOC_HOOKS 1
#endif

using namespace mocap;
using namespace mocap::test;
using mocap::testing::allocation_count;
using mocap::testing::reset_allocation_count;
using mocap::testing::set_allocation_counting;

namespace {

// Writes to /dev/null and checks that every line is a JSON record.
class NullOutput final : public PoseOutput {
 public:
  NullOutput() : fd_(::open("/dev/null", O_WRONLY)) {}
  ~NullOutput() override { ::close(fd_); }
  bool write_line(const char* line, size_t length) override {
    ++lines_;
    if (std::strncmp(line, "{\"sequence\":", 12) != 0) ++malformed_;
    return ::write(fd_, line, length) == static_cast<ssize_t>(length);
  }
  const char* error() const override { return ""; }
  uint64_t lines() const { return lines_; }
  uint64_t malformed() const { return malformed_; }

 private:
  int fd_;
  uint64_t lines_ = 0;
  uint64_t malformed_ = 0;
};

struct Model {
  std::vector<uint8_t> bytes = write_blob(bar_model(64, 0.0, 1.5));
  BlobView blob;
  std::unique_ptr<Estimator> estimator = std::make_unique<Estimator>();
  PoseLayout layout;
  Model() {
    REQUIRE(open_blob(bytes.data(), bytes.size(), blob).ok());
    REQUIRE(estimator->init(blob, EstimatorConfig{}).ok());
    REQUIRE(pose_layout_from_blob(blob, layout));
  }
};

struct AllocationRun {
  DaemonExit exit = DaemonExit::kError;
  RuntimeCounters counters;
  uint64_t lines = 0;
  uint64_t malformed = 0;
  uint64_t allocations = 0;
};

// Runs the loop to its end, counting from right before the first trigger.
AllocationRun run_counted(Trigger& trigger, CameraSource& source, Model& model, int32_t m) {
  NullOutput output;
  DaemonLoopConfig loop;
  loop.sync.camera_count = m;
  auto daemon = std::make_unique<Daemon>(trigger, source, *model.estimator, model.layout, output, loop);
  const volatile std::sig_atomic_t stop = 0;
  reset_allocation_count();
  set_allocation_counting(true);
  const DaemonExit exit = daemon->run(&stop);
  set_allocation_counting(false);
  AllocationRun r;
  r.exit = exit;
  r.counters = daemon->counters();
  r.lines = output.lines();
  r.malformed = output.malformed();
  r.allocations = allocation_count();
  return r;
}

// mocapd_main in this process, counted from its before_first_trigger hook to after_last_trigger.
int g_loops_counted = 0;
void arm_count() {
  ++g_loops_counted;
  reset_allocation_count();
  set_allocation_counting(true);
}
void stop_count() { set_allocation_counting(false); }

struct MocapdRun {
  int exit_code = -1;
  int loops_counted = 0;  ///< 1 when the hooks ran (start-up succeeded)
  uint64_t allocations = 0;
  std::vector<std::string> out;  ///< the lines mocapd wrote to stdout
  std::string err;
};

// Redirects stdout and stderr to files of `dir` while mocapd_main runs.
MocapdRun run_mocapd_counted(const TempDir& dir, std::vector<std::string> args) {
  args.insert(args.begin(), "mocapd");
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  MocapdExtensions extensions;
  extensions.before_first_trigger = arm_count;
  extensions.after_last_trigger = stop_count;
  std::fflush(stdout);
  std::fflush(stderr);
  const int saved_out = ::dup(STDOUT_FILENO), saved_err = ::dup(STDERR_FILENO);
  const int out = ::open(dir.file("mocapd.out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int err = ::open(dir.file("mocapd.err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  REQUIRE(saved_out >= 0);
  REQUIRE(saved_err >= 0);
  REQUIRE(out >= 0);
  REQUIRE(err >= 0);
  ::dup2(out, STDOUT_FILENO);
  ::dup2(err, STDERR_FILENO);
  g_loops_counted = 0;
  reset_allocation_count();
  MocapdRun r;
  r.exit_code = mocapd_main(static_cast<int>(argv.size()), argv.data(), extensions);
  r.allocations = allocation_count();
  r.loops_counted = g_loops_counted;
  std::fflush(stdout);
  std::fflush(stderr);
  ::dup2(saved_out, STDOUT_FILENO);
  ::dup2(saved_err, STDERR_FILENO);
  for (const int fd : {saved_out, saved_err, out, err}) ::close(fd);
  r.out = read_lines(dir.file("mocapd.out"));
  for (const std::string& line : read_lines(dir.file("mocapd.err"))) r.err += line + "\n";
  return r;
}

// mocapd sending `scheme` (udp or vmc) to a port of 127.0.0.1 that was free a moment ago and is
// closed now: nobody listens, the kernel refuses the sends, and that allocates nothing either.
void check_unheard_run_allocates_nothing(const TempDir& dir, const std::string& blob, const std::string& frames,
                                         const std::string& scheme) {
  uint16_t closed_port = 0;
  {
    UdpReceiver gone;
    closed_port = gone.port();
  }
  const MocapdRun unheard = run_mocapd_counted(
      dir, {"--blob", blob, "--camera", "files:" + frames, "--output",
            scheme + ":127.0.0.1:" + std::to_string(closed_port)});
  CHECK_MESSAGE(unheard.exit_code == 0, unheard.err);
  CHECK(unheard.loops_counted == 1);
  CHECK(unheard.allocations == 0);
}

size_t count_poses(const std::vector<std::string>& lines) {
  size_t poses = 0;
  for (const std::string& line : lines) poses += line.find("\"pose\":[") != std::string::npos;
  return poses;
}

}  // namespace

TEST_SUITE("runtime zero allocation") {
  TEST_CASE("the allocation hooks see operator new and allocations made inside libc" * doctest::skip(!MOCAP_ALLOC_HOOKS)) {
    reset_allocation_count();
    set_allocation_counting(true);
    auto p = std::make_unique<int>(3);
    char* copy = strdup("allocated by libc itself");
    set_allocation_counting(false);
    std::free(copy);
    CHECK(*p == 3);
    CHECK(allocation_count() == 2);
  }

  TEST_CASE("the daemon loop over a stream allocates nothing from the first trigger on, drops included" * doctest::skip(!MOCAP_ALLOC_HOOKS)) {
    Model model;
    // 400 frame sets over the model's range, with lost sets (sequence gaps) and empty silhouettes.
    std::vector<StreamRecord> records;
    for (uint64_t i = 0; i < 400; ++i) {
      if (i % 50 == 17) continue;
      StreamRecord r = bar_record(i, 0.05 + 1.4 * static_cast<double>(i % 97) / 97.0);
      if (i % 50 == 33) std::fill(r.masks[1].pixels.begin(), r.masks[1].pixels.end(), 0);
      records.push_back(std::move(r));
    }
    TempDir dir;
    const int in = ::open(dir.write("stream", frame_stream_bytes(records)).c_str(), O_RDONLY);
    REQUIRE(in >= 0);
    StreamCameraSource source(in, "stream");
    REQUIRE(source.open());
    SoftTrigger trigger(0.0);
    const AllocationRun r = run_counted(trigger, source, model, 2);
    ::close(in);
    CHECK(r.exit == DaemonExit::kInputEnded);
    CHECK(r.lines == 400);
    CHECK(r.malformed == 0);
    CHECK(r.counters.poses == 384);
    CHECK(r.counters.drops_missing == 8);
    CHECK(r.counters.drops_estimate == 8);
    CHECK(r.allocations == 0);
  }

  TEST_CASE("the daemon loop over PGM files at a soft trigger rate allocates nothing from the first trigger on" * doctest::skip(!MOCAP_ALLOC_HOOKS)) {
    Model model;
    TempDir dir;
    for (int32_t i = 0; i < 60; ++i) {
      const std::vector<Mask> masks = bar_scene(0.1 + 0.02 * i);
      for (int32_t c = 0; c < 2; ++c) {
        char name[64];
        std::snprintf(name, sizeof name, "frame_%06d_cam%d.pgm", i, c);
        dir.write(name, pgm_bytes(masks[static_cast<size_t>(c)]));
      }
    }
    PgmFrameReader reader;
    FramePattern pattern;
    ErrorLine error;
    REQUIRE(pattern.parse("frame_%06d_cam%d.pgm", error));
    FileSequenceSource source(dir.path(), pattern, reader);
    REQUIRE(source.open());
    SoftTrigger trigger(200.0);
    const AllocationRun r = run_counted(trigger, source, model, 2);
    CHECK(r.exit == DaemonExit::kInputEnded);
    // A slow machine (qemu) may miss deadlines; those frames are then discarded as stale, which
    // is part of the path under test. Every trigger still gives exactly one line.
    CHECK(r.counters.triggers >= 30);
    CHECK(r.lines == r.counters.triggers);
    CHECK(r.counters.frames_stale == 2 * r.counters.triggers_missed);
    CHECK(r.allocations == 0);
  }

  TEST_CASE("mocapd with part-knn, and with each other method, allocates nothing from the first trigger on" * doctest::skip(!MOCAP_ALLOC_HOOKS)) {
    TempDir dir, frames;
    const std::string blob = dir.write("parts.blob", write_blob(two_bar_model(120, 0.1, 1.5, 77)));
    write_two_bar_frames(frames.path(), 40);
    for (const std::string method : {"part-knn", "image-knn", "oos"}) {
      CAPTURE(method);
      for (const std::string filter : {"on", "off"}) {
        CAPTURE(filter);
        const MocapdRun r = run_mocapd_counted(
            dir, {"--blob", blob, "--camera", "files:" + frames.path(), "--method", method, "--filter", filter});
        CHECK_MESSAGE(r.exit_code == 0, r.err);
        CHECK(r.loops_counted == 1);
        CHECK(r.out.size() == 40);
        CHECK(count_poses(r.out) == 40);
        CHECK(r.allocations == 0);
      }
    }
  }

  TEST_CASE("mocapd sending its lines over UDP allocates nothing from the first trigger on, listened to or not" * doctest::skip(!MOCAP_ALLOC_HOOKS)) {
    TempDir dir, frames;
    const std::string blob = dir.write("parts.blob", write_blob(two_bar_model(120, 0.1, 1.5, 77)));
    write_two_bar_frames(frames.path(), 40);
    UdpReceiver rx;
    const MocapdRun heard = run_mocapd_counted(
        dir, {"--blob", blob, "--camera", "files:" + frames.path(), "--output",
              "udp:127.0.0.1:" + std::to_string(rx.port())});
    CHECK_MESSAGE(heard.exit_code == 0, heard.err);
    CHECK(heard.loops_counted == 1);
    CHECK(heard.out.empty());
    CHECK(heard.allocations == 0);
    size_t datagrams = 0;
    while (!rx.next(200).empty()) ++datagrams;
    CHECK(datagrams == 40);

    check_unheard_run_allocates_nothing(dir, blob, frames.path(), "udp");
  }

  TEST_CASE("mocapd streaming VMC bundles allocates nothing from the first trigger on, listened to or not" * doctest::skip(!MOCAP_ALLOC_HOOKS)) {
    TempDir dir, frames;
    const std::string blob = dir.write("body.blob", write_blob(makehuman_two_bar_model(120, 77)));
    write_two_bar_frames(frames.path(), 40);
    UdpReceiver rx;
    for (const std::string filter : {"on", "off"}) {
      CAPTURE(filter);
      const MocapdRun heard = run_mocapd_counted(
          dir, {"--blob", blob, "--camera", "files:" + frames.path(), "--filter", filter, "--output",
                "vmc:127.0.0.1:" + std::to_string(rx.port())});
      CHECK_MESSAGE(heard.exit_code == 0, heard.err);
      CHECK(heard.loops_counted == 1);
      CHECK(count_poses(heard.out) == 40);  // the JSON lines stay on stdout
      CHECK(heard.allocations == 0);
      size_t bundles = 0;
      for (std::string d = rx.next(200); !d.empty(); d = rx.next(200)) bundles += d.rfind("#bundle", 0) == 0;
      CHECK(bundles == 40);
    }
    check_unheard_run_allocates_nothing(dir, blob, frames.path(), "vmc");
  }

  TEST_CASE("mocapd recording a BVH file allocates nothing from the first trigger on" * doctest::skip(!MOCAP_ALLOC_HOOKS)) {
    TempDir dir, frames;
    const std::string blob = dir.write("parts.blob", write_blob(two_bar_model(120, 0.1, 1.5, 77)));
    write_two_bar_frames(frames.path(), 40);
    for (const std::string filter : {"on", "off"}) {
      CAPTURE(filter);
      const std::string bvh = dir.file("poses_filter_" + filter + ".bvh");
      const MocapdRun r = run_mocapd_counted(
          dir, {"--blob", blob, "--camera", "files:" + frames.path(), "--trigger", "soft:200", "--bvh", bvh,
                "--filter", filter});
      CHECK_MESSAGE(r.exit_code == 0, r.err);
      CHECK(r.loops_counted == 1);
      CHECK(r.out.size() >= 20);  // a slow machine (qemu) may miss deadlines: stale frame sets
      CHECK(r.allocations == 0);
      // The frame count is written at the end: one frame per pose line.
      const std::vector<std::string> lines = read_lines(bvh);
      const auto frames_line = std::find_if(lines.begin(), lines.end(), [](const std::string& l) {
        return l.rfind("Frames: ", 0) == 0;
      });
      REQUIRE(frames_line != lines.end());
      CHECK(std::strtoull(frames_line->c_str() + 8, nullptr, 10) == count_poses(r.out));
    }
  }
}
