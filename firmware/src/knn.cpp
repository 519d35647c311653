#include "mocap/knn.h"

#include "popcount_kernel.h"

namespace mocap {
namespace {

// Insertion into a sorted array of `count` entries (count < capacity, or the new one beats the
// last): k is at most a few dozen, so this beats a heap and needs no storage beyond `out`.
// Strictly-greater shifting keeps equal distances in index order.
template <typename Neighbour, typename DistanceOf>
int32_t insert_sorted(Neighbour* out, int32_t count, int32_t capacity, const Neighbour& entry,
                      DistanceOf distance_of) {
  int32_t pos = count < capacity ? count : capacity - 1;
  while (pos > 0 && distance_of(out[pos - 1]) > distance_of(entry)) {
    out[pos] = out[pos - 1];
    --pos;
  }
  out[pos] = entry;
  return count < capacity ? count + 1 : count;
}

}  // namespace

uint32_t image_popcount(const uint64_t* image, int32_t words) {
  uint32_t sum = 0;
  for (int32_t i = 0; i < words; ++i) sum += detail::popcount64(image[i]);
  return sum;
}

int32_t knn_hamming(const uint64_t* query, const uint64_t* images, int32_t n, int32_t words,
                    int32_t k, int32_t exclude_index, HammingNeighbour* out,
                    const uint32_t* image_popcounts) {
  if (k < 1 || n < 1 || words < 0) return 0;
  int32_t count = 0;
  uint32_t worst = UINT32_MAX;
  const uint32_t query_popcount = image_popcounts != nullptr ? image_popcount(query, words) : 0;
  const int32_t half = words / 2;
  const uint64_t* row = images;
  for (int32_t j = 0; j < n; ++j, row += words) {
    if (j == exclude_index) continue;
    uint32_t dist;
    if (count < k) {
      dist = detail::hamming_kernel(query, row, words);
    } else {
      // Only strictly closer images enter, so a lower bound >= worst rules an image out.
      if (image_popcounts != nullptr) {
        const uint32_t pc = image_popcounts[j];
        const uint32_t bound = pc > query_popcount ? pc - query_popcount : query_popcount - pc;
        if (bound >= worst) continue;
      }
      dist = detail::hamming_kernel(query, row, half);
      if (dist >= worst) continue;
      dist += detail::hamming_kernel(query + half, row + half, words - half);
    }
    // Strictly closer only: among equal distances the earliest index stays (stable order).
    if (count < k || dist < worst) {
      count = insert_sorted(out, count, k, HammingNeighbour{j, dist},
                            [](const HammingNeighbour& e) { return e.distance; });
      if (count == k) worst = out[k - 1].distance;
    }
  }
  return count;
}

void mask_word_span(const uint64_t* mask, int32_t words, int32_t& first, int32_t& end) {
  first = 0;
  while (first < words && mask[first] == 0) ++first;
  end = words;
  while (end > first && mask[end - 1] == 0) --end;
  if (first == end) first = end = 0;
}

uint32_t hamming_masked(const uint64_t* a, const uint64_t* b, const uint64_t* mask, int32_t words) {
  int32_t lo, hi;
  mask_word_span(mask, words, lo, hi);
  return detail::hamming_masked_kernel(a + lo, b + lo, mask + lo, hi - lo);
}

uint32_t masked_popcount(const uint64_t* image, const uint64_t* mask, int32_t words) {
  uint32_t sum = 0;
  for (int32_t i = 0; i < words; ++i) sum += detail::popcount64(image[i] & mask[i]);
  return sum;
}

int32_t knn_hamming_masked(const uint64_t* query, const uint64_t* images, int32_t n, int32_t words,
                           const uint64_t* mask, int32_t k, int32_t exclude_index, HammingNeighbour* out,
                           const uint16_t* masked_popcounts) {
  if (k < 1 || n < 1 || words < 0) return 0;
  int32_t lo, hi;
  mask_word_span(mask, words, lo, hi);
  const int32_t span = hi - lo, half = span / 2;
  const uint64_t* q = query + lo;
  const uint64_t* mk = mask + lo;
  const uint32_t query_popcount = masked_popcounts != nullptr ? masked_popcount(q, mk, span) : 0;
  int32_t count = 0;
  uint32_t worst = UINT32_MAX;
  const uint64_t* row = images + lo;
  for (int32_t j = 0; j < n; ++j, row += words) {
    if (j == exclude_index) continue;
    if (count == k && masked_popcounts != nullptr) {
      const uint32_t pc = masked_popcounts[j];
      if ((pc > query_popcount ? pc - query_popcount : query_popcount - pc) >= worst) continue;
    }
    uint32_t dist = detail::hamming_masked_kernel(q, row, mk, half);
    if (count == k && dist >= worst) continue;
    dist += detail::hamming_masked_kernel(q + half, row + half, mk + half, span - half);
    if (count < k || dist < worst) {
      count = insert_sorted(out, count, k, HammingNeighbour{j, dist},
                            [](const HammingNeighbour& e) { return e.distance; });
      if (count == k) worst = out[k - 1].distance;
    }
  }
  return count;
}

namespace {

// The k nearest of `count` candidates by `distance_of(index)`, nearest first, ties by index.
template <typename DistanceOf>
int32_t rerank(const HammingNeighbour* candidates, int32_t count, int32_t k, HammingNeighbour* out,
               DistanceOf distance_of) {
  if (k < 1 || count < 1) return 0;
  // Index as the tie-break, so the order does not depend on the candidates' (coarse) order.
  const auto key = [](const HammingNeighbour& e) { return (uint64_t{e.distance} << 32) | static_cast<uint32_t>(e.index); };
  int32_t found = 0;
  for (int32_t c = 0; c < count; ++c) {
    const int32_t j = candidates[c].index;
    const HammingNeighbour entry{j, distance_of(j)};
    if (found < k || key(entry) < key(out[k - 1])) found = insert_sorted(out, found, k, entry, key);
  }
  return found;
}

}  // namespace

int32_t rerank_hamming_masked(const uint64_t* query, const uint64_t* images, int32_t words, const uint64_t* mask,
                              const HammingNeighbour* candidates, int32_t count, int32_t k, HammingNeighbour* out) {
  if (words < 0) return 0;
  int32_t lo, hi;
  mask_word_span(mask, words, lo, hi);
  return rerank(candidates, count, k, out, [&](int32_t j) {
    return detail::hamming_masked_kernel(query + lo, images + int64_t(j) * words + lo, mask + lo, hi - lo);
  });
}

int32_t rerank_hamming(const uint64_t* query, const uint64_t* images, int32_t words, const HammingNeighbour* candidates,
                       int32_t count, int32_t k, HammingNeighbour* out) {
  if (words < 0) return 0;
  return rerank(candidates, count, k, out,
                [&](int32_t j) { return detail::hamming_kernel(query, images + int64_t(j) * words, words); });
}

namespace {

// Every row's distance into `distances` (exclude_index gets UINT16_MAX: never taken) and its
// histogram, 4 interleaved copies so that equal neighbouring distances (similar images sit side by
// side) do not serialise on one counter. W > 0: the row length known at compile time, unrolled;
// short rows are all this is for, so plain POPCNT beats the vector kernel's set-up per row.
template <int32_t W>
void distances_and_histogram(const uint64_t* query, const uint64_t* images, int32_t n, int32_t words,
                             int32_t exclude_index, uint16_t* distances, uint32_t (*histogram)[64 * kMaxSelectWords + 1]) {
  const int32_t length = W > 0 ? W : words;
  const uint64_t* row = images;
  for (int32_t j = 0; j < n; ++j, row += length) {
    const uint32_t dist = detail::hamming_scalar(query, row, length);
    distances[j] = static_cast<uint16_t>(dist);
    ++histogram[j & 3][dist];
  }
  if (exclude_index >= 0 && exclude_index < n) {
    --histogram[exclude_index & 3][distances[exclude_index]];
    distances[exclude_index] = UINT16_MAX;
  }
}

}  // namespace

int32_t select_hamming(const uint64_t* query, const uint64_t* images, int32_t n, int32_t words, int32_t k,
                       int32_t exclude_index, HammingNeighbour* out, uint16_t* distances) {
  if (k < 1 || n < 1 || words < 0 || words > kMaxSelectWords) return 0;
  constexpr int32_t kBins = 64 * kMaxSelectWords + 1;
  static_assert(kBins < UINT16_MAX, "distances fit in uint16 below the exclusion mark");
  uint32_t histogram[4][kBins];
  const int32_t bins = 64 * words + 1;
  for (auto& h : histogram)
    for (int32_t b = 0; b < bins; ++b) h[b] = 0;
  switch (words) {
    case 4: distances_and_histogram<4>(query, images, n, words, exclude_index, distances, histogram); break;
    case 5: distances_and_histogram<5>(query, images, n, words, exclude_index, distances, histogram); break;
    case 6: distances_and_histogram<6>(query, images, n, words, exclude_index, distances, histogram); break;
    case 7: distances_and_histogram<7>(query, images, n, words, exclude_index, distances, histogram); break;
    case 8: distances_and_histogram<8>(query, images, n, words, exclude_index, distances, histogram); break;
    case 9: distances_and_histogram<9>(query, images, n, words, exclude_index, distances, histogram); break;
    case 10: distances_and_histogram<10>(query, images, n, words, exclude_index, distances, histogram); break;
    case 11: distances_and_histogram<11>(query, images, n, words, exclude_index, distances, histogram); break;
    case 12: distances_and_histogram<12>(query, images, n, words, exclude_index, distances, histogram); break;
    default: distances_and_histogram<0>(query, images, n, words, exclude_index, distances, histogram); break;
  }
  // The k-th distance: every image below it is taken, and the earliest `at_cut` at it.
  int32_t below = 0, cut = 0;
  while (cut < bins) {
    const int32_t here = static_cast<int32_t>(histogram[0][cut] + histogram[1][cut] + histogram[2][cut] + histogram[3][cut]);
    if (below + here >= k) break;
    below += here;
    ++cut;
  }
  int32_t at_cut = cut < bins ? k - below : 0;
  int32_t count = 0;
  for (int32_t j = 0; j < n; ++j) {
    const int32_t dist = distances[j];
    if (dist < cut || (dist == cut && at_cut-- > 0)) out[count++] = HammingNeighbour{j, static_cast<uint32_t>(dist)};
  }
  return count;
}

int32_t knn_euclidean(const float* query, const float* points, int32_t n, int32_t d, int32_t k,
                      int32_t exclude_index, EuclideanNeighbour* out) {
  if (k < 1 || n < 1 || d < 1) return 0;
  int32_t count = 0;
  float worst = 0;
  const float* row = points;
  for (int32_t j = 0; j < n; ++j, row += d) {
    if (j == exclude_index) continue;
    float dist = 0;
    for (int32_t c = 0; c < d; ++c) {
      const float diff = row[c] - query[c];
      dist += diff * diff;
    }
    if (count < k || dist < worst) {
      count = insert_sorted(out, count, k, EuclideanNeighbour{j, dist},
                            [](const EuclideanNeighbour& e) { return e.distance_sq; });
      if (count == k) worst = out[k - 1].distance_sq;
    }
  }
  return count;
}

}  // namespace mocap
