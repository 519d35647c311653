// Counts every heap allocation of the process, for the zero-allocation checks (DESIGN §6): the
// firmware tests (tests/firmware/test_zero_allocation.cpp, test_runtime_alloc.cpp) and the HIL
// guest's mocapd (firmware/hil/mocapd_alloc_count.cpp). Link the OBJECT library
// mocap_alloc_counter (or mocap_alloc_counter_static for a fully static link); linking it is what
// installs the hooks, over malloc/calloc/realloc/memalign/aligned_alloc/posix_memalign and
// operator new. An allocation is counted while counting is on; the total counts all of them.
#pragma once

#include <cstdint>

namespace mocap::testing {

/// Turns counting on or off; allocations made while it is on add to allocation_count().
void set_allocation_counting(bool on);
/// Sets allocation_count() back to zero (the total is kept).
void reset_allocation_count();
/// Allocations made while counting was on, since the last reset.
uint64_t allocation_count();
/// Every allocation since the process started, counting on or off: shows the hooks are in.
uint64_t allocation_total();

}  // namespace mocap::testing
