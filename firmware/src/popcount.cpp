#include "mocap/popcount.h"

#include "popcount_kernel.h"

namespace mocap {

uint32_t hamming(const uint64_t* a, const uint64_t* b, int32_t words) {
  return detail::hamming_kernel(a, b, words);
}

const char* popcount_backend() { return MOCAP_POPCOUNT_BACKEND; }

}  // namespace mocap
