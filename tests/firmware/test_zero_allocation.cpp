// Proves DESIGN §6: the core allocates nothing. Every operator new and every malloc/calloc/realloc/
// aligned_alloc/posix_memalign call in this process (the latter through -Wl,--wrap=..., which
// covers the core's own object code) is counted while `g_counting` is set.
#include <doctest/doctest.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

#include "blob_writer.h"
#include "mocap/estimator.h"
#include "synthetic_model.h"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<uint64_t> g_allocations{0};
void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* __real_malloc(size_t size);
void* __real_calloc(size_t n, size_t size);
void* __real_realloc(void* p, size_t size);
void* __real_aligned_alloc(size_t alignment, size_t size);
int __real_posix_memalign(void** p, size_t alignment, size_t size);
void* __wrap_malloc(size_t size) { count(); return __real_malloc(size); }
void* __wrap_calloc(size_t n, size_t size) { count(); return __real_calloc(n, size); }
void* __wrap_realloc(void* p, size_t size) { count(); return __real_realloc(p, size); }
void* __wrap_aligned_alloc(size_t alignment, size_t size) { count(); return __real_aligned_alloc(alignment, size); }
int __wrap_posix_memalign(void** p, size_t alignment, size_t size) { count(); return __real_posix_memalign(p, alignment, size); }
}

namespace {
void* counted_new(size_t size) {
  count();
  void* p = __real_malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* counted_new_aligned(size_t size, std::align_val_t al) {
  count();
  void* p = nullptr;
  if (__real_posix_memalign(&p, static_cast<size_t>(al), size == 0 ? 1 : size) != 0) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(size_t size) { return counted_new(size); }
void* operator new[](size_t size) { return counted_new(size); }
void* operator new(size_t size, const std::nothrow_t&) noexcept { count(); return __real_malloc(size == 0 ? 1 : size); }
void* operator new[](size_t size, const std::nothrow_t&) noexcept { count(); return __real_malloc(size == 0 ? 1 : size); }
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

using namespace mocap;

namespace {
Estimator g_estimator;  // static storage, as the header asks
Estimate g_estimate;
void* volatile g_sink = nullptr;
}  // namespace

TEST_SUITE("firmware.zero_allocation") {
  TEST_CASE("the allocation hooks count operator new and malloc") {
    g_allocations = 0;
    g_counting = true;
    auto v = std::make_unique<std::vector<int>>(100);
    const uint64_t after_new = g_allocations.load();
    g_sink = std::malloc(64);  // stored through a volatile, so the call cannot be elided
    g_counting = false;
    std::free(g_sink);
    CHECK(after_new == 2);  // the vector object and its buffer
    CHECK(g_allocations.load() == 3);
  }

  TEST_CASE("opening a blob, initialising and 1000 estimates from 640x480 masks allocate nothing") {
    // Given a blob and the frames of 20 bar angles, prepared before counting starts
    const std::vector<uint8_t> blob = write_blob(test::bar_model(200, 0.1, 1.5));
    std::vector<std::vector<test::Mask>> scenes;
    for (int i = 0; i < 20; ++i) scenes.push_back(test::bar_scene(0.15 + 0.065 * i, 640, 480));
    const test::Mask empty = test::blank_mask(640, 480);

    g_allocations = 0;
    g_counting = true;
    BlobView view;
    const bool opened = open_blob(blob.data(), blob.size(), view).ok();
    EstimatorConfig cfg;
    const bool initialised = opened && g_estimator.init(view, cfg).ok();
    int ok_count = 0, status_count = 0;
    uint64_t t_ns = 1'000'000'000ull;
    for (uint64_t seq = 0; initialised && seq < 1000; ++seq, t_ns += 10'000'000) {
      const auto& masks = scenes[seq % scenes.size()];
      const FrameView frames[2] = {masks[0].view(), seq % 100 == 99 ? empty.view() : masks[1].view()};
      if (g_estimator.estimate(frames, 2, seq, t_ns, g_estimate).ok()) ++ok_count;
      else ++status_count;
      if (seq % 10 == 0 &&
          g_estimator.estimate_from_packed(view.model.packed_images, view.model.words_per_image,
                                           EstimateMethod::kImageKnn, 0, g_estimate).ok())
        ++ok_count;
    }
    char msg[128];
    g_estimate.status.format(msg, sizeof msg);  // formatting a message must not allocate either
    g_counting = false;

    // Then nothing was allocated, and the runs did real work
    REQUIRE(opened);
    REQUIRE(initialised);
    MESSAGE("allocations during " << ok_count + status_count << " estimates: " << g_allocations.load());
    CHECK(ok_count == 990 + 100);
    CHECK(status_count == 10);
    CHECK(g_allocations.load() == 0);
  }
}
