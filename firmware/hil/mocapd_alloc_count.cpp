// mocapd with an allocation counter, for the hardware-in-loop guest (firmware/hil/payloads/mocapd):
// the same mocapd_main as tools/mocapd.cpp, linked fully static with
//   -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=memalign,--wrap=aligned_alloc,
//   --wrap=posix_memalign,--wrap=write,--wrap=send
// In a static link --wrap redirects every reference to these symbols from any other object —
// ours, libstdc++'s operator new, libgpiod's, and libc's own (stdio, strerror, ...) — so every
// heap allocation of the process passes through here (test_runtime_alloc.cpp replaces the
// allocator instead, which a static glibc does not allow).
//
// Counting starts right after the first write to stdout (or send(), for --output udp:) — the
// first JSON line, i.e. once start-up and the first trigger are done — and the total goes to
// stderr at exit as one JSON line
//   {"allocations_after_first_line":N,"allocations_total":T,"line_writes":L}
// after mocapd's own counters line.
#include <unistd.h>

#include <atomic>
#include <cstddef>
#include <cstdio>

#include "mocap/runtime/daemon.h"
#include "mocap/runtime/device_list.h"
#include "mocap/runtime/strobe_gpio.h"
#include "mocap/runtime/trigger_gpio.h"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<uint64_t> g_allocations{0};  ///< after the first stdout line
std::atomic<uint64_t> g_allocations_total{0};  ///< all, start-up included: shows the hook works
std::atomic<uint64_t> g_line_writes{0};
inline void count_allocation() {
  g_allocations_total.fetch_add(1, std::memory_order_relaxed);
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* __real_malloc(size_t size);
void* __real_calloc(size_t n, size_t size);
void* __real_realloc(void* p, size_t size);
void* __real_memalign(size_t alignment, size_t size);
void* __real_aligned_alloc(size_t alignment, size_t size);
int __real_posix_memalign(void** out, size_t alignment, size_t size);
ssize_t __real_write(int fd, const void* buf, size_t n);
ssize_t __real_send(int fd, const void* buf, size_t n, int flags);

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
ssize_t __wrap_write(int fd, const void* buf, size_t n) {
  const ssize_t r = __real_write(fd, buf, n);
  if (fd == STDOUT_FILENO && r > 0) {
    g_line_writes.fetch_add(1, std::memory_order_relaxed);
    g_counting.store(true, std::memory_order_relaxed);
  }
  return r;
}
// The UDP output's lines (--output udp:...) start the count the same way.
ssize_t __wrap_send(int fd, const void* buf, size_t n, int flags) {
  const ssize_t r = __real_send(fd, buf, n, flags);
  if (r > 0) {
    g_line_writes.fetch_add(1, std::memory_order_relaxed);
    g_counting.store(true, std::memory_order_relaxed);
  }
  return r;
}
}

int main(int argc, char** argv) {
  mocap::MocapdExtensions extensions;
  extensions.make_gpio_trigger = mocap::make_gpio_trigger;
  extensions.list_devices = mocap::list_devices;
  extensions.make_strobe_check = mocap::make_strobe_check;
  const int code = mocap::mocapd_main(argc, argv, extensions);
  g_counting.store(false);
  char line[160];
  const int n = std::snprintf(line, sizeof line,
                              "{\"allocations_after_first_line\":%llu,\"allocations_total\":%llu,"
                              "\"line_writes\":%llu}\n",
                              static_cast<unsigned long long>(g_allocations.load()),
                              static_cast<unsigned long long>(g_allocations_total.load()),
                              static_cast<unsigned long long>(g_line_writes.load()));
  if (n > 0) (void)__real_write(STDERR_FILENO, line, static_cast<size_t>(n));
  return code;
}
