// Proves DESIGN §6 for the daemon: after start-up, the per-frame path allocates nothing.
//
// This binary replaces the C allocator itself (malloc, calloc, realloc, memalign, aligned_alloc,
// posix_memalign, valloc, pvalloc forward to glibc's __libc_* entry points) and operator new, so
// every allocation in the process is seen — also those made inside libc (stdio, strerror, ...),
// which a -Wl,--wrap hook on our own objects would miss. Counting starts when the daemon writes
// its first JSON line, i.e. once start-up and the first frame are done, and covers every later
// trigger: frames read, synced, estimated, formatted and written, drops included.
//
// Under AddressSanitizer the allocator belongs to ASan, so the hooks are left out and the tests
// are skipped (the release and cross builds run them).
#include <doctest/doctest.h>
#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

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

namespace {
std::atomic<bool> g_counting{false};
std::atomic<uint64_t> g_allocations{0};
inline void count_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if MOCAP_ALLOC_HOOKS
extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t n, size_t size);
void* __libc_realloc(void* p, size_t size);
void* __libc_memalign(size_t alignment, size_t size);
void* __libc_valloc(size_t size);
void* __libc_pvalloc(size_t size);
void __libc_free(void* p);

void* malloc(size_t size) {
  count_allocation();
  return __libc_malloc(size);
}
void* calloc(size_t n, size_t size) {
  count_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, size_t size) {
  count_allocation();
  return __libc_realloc(p, size);
}
void free(void* p) { __libc_free(p); }
void* memalign(size_t alignment, size_t size) {
  count_allocation();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(size_t alignment, size_t size) {
  count_allocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** p, size_t alignment, size_t size) {
  count_allocation();
  void* q = __libc_memalign(alignment, size);
  if (q == nullptr) return ENOMEM;
  *p = q;
  return 0;
}
void* valloc(size_t size) {
  count_allocation();
  return __libc_valloc(size);
}
void* pvalloc(size_t size) {
  count_allocation();
  return __libc_pvalloc(size);
}
}

namespace {
void* counted_new(size_t size) {
  void* p = std::malloc(size == 0 ? 1 : size);  // counted by malloc above
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* counted_new_aligned(size_t size, std::align_val_t al) {
  void* p = aligned_alloc(static_cast<size_t>(al), size == 0 ? static_cast<size_t>(al) : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(size_t size) { return counted_new(size); }
void* operator new[](size_t size) { return counted_new(size); }
void* operator new(size_t size, const std::nothrow_t&) noexcept { return std::malloc(size == 0 ? 1 : size); }
void* operator new[](size_t size, const std::nothrow_t&) noexcept { return std::malloc(size == 0 ? 1 : size); }
void* operator new(size_t size, std::align_val_t al) { return counted_new_aligned(size, al); }
void* operator new[](size_t size, std::align_val_t al) { return counted_new_aligned(size, al); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { std::free(p); }
#endif

using namespace mocap;
using namespace mocap::test;

namespace {

// Writes to /dev/null and starts counting allocations once the first line is out.
class CountingOutput final : public PoseOutput {
 public:
  CountingOutput() : fd_(::open("/dev/null", O_WRONLY)) {}
  ~CountingOutput() override { ::close(fd_); }
  bool write_line(const char* line, size_t length) override {
    if (lines_ == 0) g_counting = true;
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
  g_allocations = 0;
  const DaemonExit exit = daemon->run(&stop);
  g_counting = false;
  AllocationRun r;
  r.exit = exit;
  r.counters = daemon->counters();
  r.lines = output.lines();
  r.malformed = output.malformed();
  r.allocations = g_allocations.load();
  return r;
}

}  // namespace

TEST_SUITE("runtime zero allocation") {
  TEST_CASE("the allocation hooks see operator new and allocations made inside libc" * doctest::skip(!MOCAP_ALLOC_HOOKS)) {
    g_allocations = 0;
    g_counting = true;
    auto p = std::make_unique<int>(3);
    char* copy = strdup("allocated by libc itself");
    g_counting = false;
    std::free(copy);
    CHECK(*p == 3);
    CHECK(g_allocations.load() == 2);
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
