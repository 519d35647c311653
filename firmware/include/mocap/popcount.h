// Hamming distance over packed images (DESIGN §4.2): XOR + popcount with the widest SIMD the target
// was compiled for, chosen at compile time: AVX-512 VPOPCNTDQ (__AVX512VPOPCNTDQ__), AVX2 nibble
// lookup (__AVX2__), NEON vcnt (__ARM_NEON), __builtin_popcountll where the target has a popcount instruction, else
// a SWAR count (baseline x86-64 has no POPCNT). The kernels live in one
// translation unit, so callers built with other flags get the same code (no ODR surprises).
#pragma once

#include <cstdint>

namespace mocap {

/// H(a, b): the number of differing bits over `words` 64-bit words (words >= 0). Never fails.
uint32_t hamming(const uint64_t* a, const uint64_t* b, int32_t words);

/// The compiled backend: "avx512-vpopcntdq", "avx2", "neon", "builtin" or "swar".
const char* popcount_backend();

}  // namespace mocap
