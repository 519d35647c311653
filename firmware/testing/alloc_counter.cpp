// The allocation hooks behind alloc_counter.h, in one of two ways chosen at build time:
//
// - default (dynamic link): this object REPLACES the C allocator (malloc, calloc, realloc,
//   memalign, aligned_alloc, posix_memalign, valloc, pvalloc forward to glibc's __libc_* entry
//   points), so every allocation in the process is seen — also those made inside libc.so (stdio,
//   strerror, strdup, ...), which a -Wl,--wrap hook on our own objects would miss.
// - MOCAP_ALLOC_COUNTER_WRAP (fully static link, and AddressSanitizer builds): a static glibc
//   does not allow replacing its allocator (__libc_malloc lives in the same object as malloc),
//   and under ASan the allocator belongs to ASan; there the C functions are hooked with
//   -Wl,--wrap=... (the CMake target adds the flags). In a static link --wrap redirects every
//   reference from any object — ours, libstdc++'s, libgpiod's and libc's own — so it sees as
//   much as the replacement does; in a dynamic ASan build it sees our objects only.
//
// operator new/delete are replaced in both ways and go through malloc, so each is counted once.
#include "alloc_counter.h"

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace {
// Plain atomics with static initialisation: the hooks run before and after every constructor.
std::atomic<bool> g_counting{false};
std::atomic<uint64_t> g_allocations{0};
std::atomic<uint64_t> g_allocations_total{0};
inline void count_allocation() {
  g_allocations_total.fetch_add(1, std::memory_order_relaxed);
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

namespace mocap::testing {
void set_allocation_counting(bool on) { g_counting.store(on, std::memory_order_relaxed); }
void reset_allocation_count() { g_allocations.store(0, std::memory_order_relaxed); }
uint64_t allocation_count() { return g_allocations.load(); }
uint64_t allocation_total() { return g_allocations_total.load(); }
}  // namespace mocap::testing

extern "C" {
#if MOCAP_ALLOC_COUNTER_WRAP
void* __real_malloc(size_t size);
void* __real_calloc(size_t n, size_t size);
void* __real_realloc(void* p, size_t size);
void* __real_memalign(size_t alignment, size_t size);
void* __real_aligned_alloc(size_t alignment, size_t size);
int __real_posix_memalign(void** out, size_t alignment, size_t size);

void* __wrap_malloc(size_t size) {
  count_allocation();
  return __real_malloc(size);
}
void* __wrap_calloc(size_t n, size_t size) {
  count_allocation();
  return __real_calloc(n, size);
}
void* __wrap_realloc(void* p, size_t size) {
  count_allocation();
  return __real_realloc(p, size);
}
void* __wrap_memalign(size_t alignment, size_t size) {
  count_allocation();
  return __real_memalign(alignment, size);
}
void* __wrap_aligned_alloc(size_t alignment, size_t size) {
  count_allocation();
  return __real_aligned_alloc(alignment, size);
}
int __wrap_posix_memalign(void** out, size_t alignment, size_t size) {
  count_allocation();
  return __real_posix_memalign(out, alignment, size);
}
#else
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
#endif
}

namespace {
void* counted_new(size_t size) {
  void* p = std::malloc(size == 0 ? 1 : size);  // counted by the malloc hook
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* counted_new_aligned(size_t size, std::align_val_t al) {
  void* p = nullptr;  // counted by the posix_memalign hook
  if (posix_memalign(&p, static_cast<size_t>(al), size == 0 ? 1 : size) != 0) throw std::bad_alloc();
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
