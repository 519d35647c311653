// Proves DESIGN §6 for the daemon: after start-up, the per-frame path allocates nothing.
//
// Every allocation in the process is counted by the hooks of firmware/testing/alloc_counter.h,
// which replace the C allocator itself and operator new, so also those made inside libc (stdio,
// strerror, ...) are seen. Counting starts when the daemon writes its first JSON line, i.e. once
// start-up and the first frame are done, and covers every later trigger: frames read, synced,
// estimated, formatted and written, drops included.
//
// Under AddressSanitizer the allocator belongs to ASan and the hooks wrap our own objects only,
// missing libc's allocations, so the tests are skipped (the release and cross builds run them).
#include <doctest/doctest.h>
#include <fcntl.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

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

// Writes to /dev/null and starts counting allocations once the first line is out.
class CountingOutput final : public PoseOutput {
 public:
  CountingOutput() : fd_(::open("/dev/null", O_WRONLY)) {}
  ~CountingOutput() override { ::close(fd_); }
  bool write_line(const char* line, size_t length) override {
    if (lines_ == 0) set_allocation_counting(true);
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

AllocationRun run_counted(Trigger& trigger, CameraSource& source, Model& model, int32_t m) {
  CountingOutput output;
  DaemonLoopConfig loop;
  loop.sync.camera_count = m;
  auto daemon = std::make_unique<Daemon>(trigger, source, *model.estimator, model.layout, output, loop);
  const volatile std::sig_atomic_t stop = 0;
  reset_allocation_count();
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

  TEST_CASE("the daemon loop over a stream allocates nothing after the first frame, drops included" * doctest::skip(!MOCAP_ALLOC_HOOKS)) {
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

  TEST_CASE("the daemon loop over PGM files at a soft trigger rate allocates nothing after the first frame" * doctest::skip(!MOCAP_ALLOC_HOOKS)) {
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
}
