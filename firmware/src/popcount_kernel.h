// Private to the core: the compile-time-selected XOR+popcount kernel, shared by popcount.cpp and
// knn.cpp so the scan inlines it.
#pragma once

#include <cstdint>

#if defined(__AVX512F__) && defined(__AVX512VPOPCNTDQ__)
#include <immintrin.h>
#define MOCAP_POPCOUNT_BACKEND "avx512-vpopcntdq"
#elif defined(__AVX2__)
#include <immintrin.h>
#define MOCAP_POPCOUNT_BACKEND "avx2"
#elif defined(__ARM_NEON)
#include <arm_neon.h>
#define MOCAP_POPCOUNT_BACKEND "neon"
#elif defined(__POPCNT__) || !(defined(__x86_64__) || defined(__i386__))
#define MOCAP_POPCOUNT_BACKEND "builtin"
#else
#define MOCAP_POPCOUNT_BACKEND "swar"
#endif

namespace mocap {
namespace detail {

inline uint32_t popcount64(uint64_t v) {
#if defined(__POPCNT__) || defined(__ARM_NEON) || !(defined(__x86_64__) || defined(__i386__))
  return static_cast<uint32_t>(__builtin_popcountll(v));
#else
  // Baseline x86-64 has no POPCNT, and __builtin_popcountll would become a libgcc call per word:
  // the SWAR count (Hacker's Delight 5-2) is several times faster.
  v = v - ((v >> 1) & 0x5555555555555555ull);
  v = (v & 0x3333333333333333ull) + ((v >> 2) & 0x3333333333333333ull);
  v = (v + (v >> 4)) & 0x0F0F0F0F0F0F0F0Full;
  return static_cast<uint32_t>((v * 0x0101010101010101ull) >> 56);
#endif
}

inline uint32_t hamming_scalar(const uint64_t* a, const uint64_t* b, int32_t words) {
  uint32_t sum = 0;
  for (int32_t i = 0; i < words; ++i) sum += popcount64(a[i] ^ b[i]);
  return sum;
}

inline uint32_t hamming_masked_scalar(const uint64_t* a, const uint64_t* b, const uint64_t* mask, int32_t words) {
  uint32_t sum = 0;
  for (int32_t i = 0; i < words; ++i) sum += popcount64((a[i] ^ b[i]) & mask[i]);
  return sum;
}

/// |a xor b| over `words` words, or with Masked |(a xor b) and mask| (part-knn's distance): one
/// kernel, the mask one more AND per vector.
template <bool Masked>
inline uint32_t xor_popcount_kernel(const uint64_t* a, const uint64_t* b, const uint64_t* mask, int32_t words) {
#if defined(__AVX512F__) && defined(__AVX512VPOPCNTDQ__)
  __m512i acc = _mm512_setzero_si512();
  int32_t i = 0;
  for (; i + 8 <= words; i += 8) {
    __m512i x = _mm512_xor_si512(_mm512_loadu_si512(a + i), _mm512_loadu_si512(b + i));
    if constexpr (Masked) x = _mm512_and_si512(x, _mm512_loadu_si512(mask + i));
    acc = _mm512_add_epi64(acc, _mm512_popcnt_epi64(x));
  }
  if (i < words) {
    // Masked loads: the tail never touches memory past the last word.
    const __mmask8 tail = static_cast<__mmask8>((1u << (words - i)) - 1u);
    __m512i x = _mm512_xor_si512(_mm512_maskz_loadu_epi64(tail, a + i), _mm512_maskz_loadu_epi64(tail, b + i));
    if constexpr (Masked) x = _mm512_and_si512(x, _mm512_maskz_loadu_epi64(tail, mask + i));
    acc = _mm512_add_epi64(acc, _mm512_popcnt_epi64(x));
  }
  // Through memory rather than _mm512_reduce_add_epi64, whose GCC 12 expansion trips
  // -Wmaybe-uninitialized (a false positive inside the intrinsic header).
  alignas(64) uint64_t lanes[8];
  _mm512_store_si512(reinterpret_cast<__m512i*>(lanes), acc);
  return static_cast<uint32_t>(lanes[0] + lanes[1] + lanes[2] + lanes[3] + lanes[4] + lanes[5] + lanes[6] + lanes[7]);
#elif defined(__AVX2__)
  // Muła's nibble lookup: popcount of each byte by two PSHUFBs, summed by PSADBW.
  const __m256i lut = _mm256_setr_epi8(0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4, 0, 1, 1, 2, 1,
                                       2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4);
  const __m256i low = _mm256_set1_epi8(0x0f);
  __m256i acc = _mm256_setzero_si256();
  int32_t i = 0;
  for (; i + 4 <= words; i += 4) {
    __m256i x = _mm256_xor_si256(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + i)),
                                 _mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + i)));
    if constexpr (Masked) x = _mm256_and_si256(x, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(mask + i)));
    const __m256i cnt = _mm256_add_epi8(_mm256_shuffle_epi8(lut, _mm256_and_si256(x, low)),
                                        _mm256_shuffle_epi8(lut, _mm256_and_si256(_mm256_srli_epi16(x, 4), low)));
    acc = _mm256_add_epi64(acc, _mm256_sad_epu8(cnt, _mm256_setzero_si256()));
  }
  const uint64_t sum = static_cast<uint64_t>(_mm256_extract_epi64(acc, 0)) +
                       static_cast<uint64_t>(_mm256_extract_epi64(acc, 1)) +
                       static_cast<uint64_t>(_mm256_extract_epi64(acc, 2)) +
                       static_cast<uint64_t>(_mm256_extract_epi64(acc, 3));
  const uint32_t tail = Masked ? hamming_masked_scalar(a + i, b + i, mask + i, words - i) : hamming_scalar(a + i, b + i, words - i);
  return static_cast<uint32_t>(sum) + tail;
#elif defined(__ARM_NEON)
  // vcnt per byte, pairwise-accumulated into 16-bit lanes: each step adds at most 16 per lane, so
  // even kMaxWordsPerImage words stay far below 65535.
  uint16x8_t acc = vdupq_n_u16(0);
  int32_t i = 0;
  for (; i + 2 <= words; i += 2) {
    uint8x16_t x = veorq_u8(vreinterpretq_u8_u64(vld1q_u64(a + i)), vreinterpretq_u8_u64(vld1q_u64(b + i)));
    if constexpr (Masked) x = vandq_u8(x, vreinterpretq_u8_u64(vld1q_u64(mask + i)));
    acc = vpadalq_u8(acc, vcntq_u8(x));
  }
  const uint64x2_t wide = vpaddlq_u32(vpaddlq_u16(acc));
  const uint64_t sum = vgetq_lane_u64(wide, 0) + vgetq_lane_u64(wide, 1);
  const uint32_t tail = Masked ? hamming_masked_scalar(a + i, b + i, mask + i, words - i) : hamming_scalar(a + i, b + i, words - i);
  return static_cast<uint32_t>(sum) + tail;
#else
  return Masked ? hamming_masked_scalar(a, b, mask, words) : hamming_scalar(a, b, words);
#endif
}

inline uint32_t hamming_kernel(const uint64_t* a, const uint64_t* b, int32_t words) {
  return xor_popcount_kernel<false>(a, b, nullptr, words);
}

inline uint32_t hamming_masked_kernel(const uint64_t* a, const uint64_t* b, const uint64_t* mask, int32_t words) {
  return xor_popcount_kernel<true>(a, b, mask, words);
}

}  // namespace detail
}  // namespace mocap
