// part-knn's coarse-to-fine search (DESIGN §4 step 7): a first scan over each part's bits pooled
// 2×2 (a quarter of the bytes) keeps the nearest candidates, and only those are measured exactly.
// The scan's time is the bytes it streams: at n ≈ 9300 the full-resolution part bits (17 MB) no
// longer fit the cache, so n could not grow within the 1 ms budget. The pooled copy is derived
// from the model at init (no blob format change) and lives in the CoarseParts object (static size).
#pragma once

#include <cstdint>

#include "mocap/blob.h"
#include "mocap/capacity.h"
#include "mocap/status.h"

namespace mocap {

/// One pooled cell: 2×2 tile pixels of one camera, set when at least 2 of its 4 pixels are.
inline constexpr int32_t kCoarseSide = kTileSide / 2;
inline constexpr int32_t kMaxCoarseCells = kMaxCameras * kCoarseSide * kCoarseSide;  ///< per part
/// Candidates the coarse scan may hand to the exact one (EstimatorConfig::coarse_candidates).
inline constexpr int32_t kMaxCoarseCandidates = 256;

class CoarseParts {
 public:
  /// Pools every training image of `model` for each of its parts: a part's cells are those with a
  /// pixel in the part's mask. kAboveCapacity ("coarse words") when n × the parts' words exceed
  /// kMaxN × kMaxCoarseWords. A model without parts builds an empty index (part_count() 0).
  [[nodiscard]] Status build(const ModelView& model);
  /// Forgets the parts (part_count() 0); the storage stays.
  void clear() { part_count_ = 0; }
  int32_t part_count() const { return part_count_; }
  /// Words of part p's pooled image (its cells / 64, rounded up; pad bits zero).
  int32_t words(int32_t part) const { return words_[part]; }
  /// Part p's pooled training images, n rows of words(p), contiguous.
  const uint64_t* images(int32_t part) const { return images_ + offset_[part]; }
  /// Pools one packed image (words_per_image of the model) into part p's cells: `out` gets words(p).
  void pool(const uint64_t* packed, int32_t part, uint64_t* out) const;

 private:
  int32_t part_count_ = 0;
  int32_t words_[kMaxParts] = {};
  int32_t cells_[kMaxParts] = {};
  int64_t offset_[kMaxParts] = {};
  /// Per part and cell, where its 4 pixels sit in the packed image (the model's bit order).
  uint16_t pixels_[kMaxParts][kMaxCoarseCells][4] = {};
  alignas(64) uint64_t images_[int64_t(kMaxN) * kMaxCoarseWords] = {};
};

}  // namespace mocap
