// part-knn's coarse-to-fine search (DESIGN §4 step 7): scans over each part's bits pooled 2×2 (a
// quarter of the bytes) and, before that, 4×4 (a sixteenth) keep the nearest candidates, and only
// those are measured at the next finer level. The scan's time is the bytes it streams, and a
// large model's full-resolution part bits outgrow the cache (as, at a larger n, the 2×2-pooled
// ones do). The pooled copies are derived from the model at init (no blob format change) and
// live in the PooledParts objects (static size).
#pragma once

#include <cstdint>

#include "mocap/blob.h"
#include "mocap/capacity.h"
#include "mocap/status.h"

namespace mocap {

/// Candidates the 2×2 scan may hand to the exact one (EstimatorConfig::pool2_candidates).
inline constexpr int32_t kMaxPool2Candidates = 256;
/// Candidates the 4×4 scan may hand to the 2×2 one (EstimatorConfig::pool4_candidates).
inline constexpr int32_t kMaxPool4Candidates = 2048;

/// Each part's training images pooled Side×Side: one cell of Side×Side tile pixels of one camera
/// gives Levels bits, a thermometer code of how many of its pixels are set: bit l when
/// count·(Levels + 1) ≥ (l + 1)·Side² (Levels 1: at least half). The Hamming distance of two codes
/// is then the difference of their quantised counts, so a cell an edge crosses partly still
/// counts. A part's cells are those with a pixel in the part's mask, in tile order (row by row
/// across the cameras' tiles side by side); its pooled image is one run of words, level after level
/// (bit l·cells + cell). MaxWords bounds n × the parts' words, as MaxWords per image at kMaxN.
template <int32_t Side, int32_t Levels, int32_t MaxWords>
class PooledParts {
 public:
  static_assert(kTileSide % Side == 0, "cells tile the silhouette");
  static_assert(Levels >= 1 && Levels < Side * Side, "a level per distinct count at most");
  static constexpr int32_t kSide = Side;
  static constexpr int32_t kLevels = Levels;
  static constexpr int32_t kCellsAcross = kTileSide / Side;                    ///< per tile, per row
  static constexpr int32_t kCellPixels = Side * Side;
  static constexpr int32_t kMaxCells = kMaxCameras * kCellsAcross * kCellsAcross;  ///< per part
  static constexpr int32_t kMaxPartWords = (Levels * kMaxCells + 63) / 64;

  static constexpr int32_t kMaxCodeBits = Levels * kMaxCells;

  /// Pools every training image of `model` for each of its parts. With `rare` > 0 a code bit on
  /// which at most a share `rare` of the training images differ from the rest is left out of
  /// every pooled image, the queries' too: it adds nearly the same to every image's distance, so
  /// it hardly ranks them, and the scan reads fewer words. kAboveCapacity naming `capacity_name`
  /// when n × the parts' words exceed kMaxN × MaxWords. A model without parts builds an empty
  /// index (part_count() 0).
  [[nodiscard]] Status build(const ModelView& model, const char* capacity_name, float rare = 0.0f);
  /// Forgets the parts (part_count() 0); the storage stays.
  void clear() { part_count_ = 0; }
  int32_t part_count() const { return part_count_; }
  /// Words of part p's pooled image (its kept code bits / 64, rounded up; pad bits zero).
  int32_t words(int32_t part) const { return words_[part]; }
  /// Part p's code bits kept (Levels × its cells unless build left rare ones out).
  int32_t kept_bits(int32_t part) const { return kept_count_[part]; }
  /// Part p's pooled training images, n rows of words(p), contiguous.
  const uint64_t* images(int32_t part) const { return images_ + offset_[part]; }
  /// Pools one packed image (words_per_image of the model) into part p's cells: `out` gets words(p).
  void pool(const uint64_t* packed, int32_t part, uint64_t* out) const;

 private:
  /// Every code bit of part p (bit l·cells + cell), before any is left out: Levels × cells bits.
  void pool_all(const uint64_t* packed, int32_t part, uint64_t* out) const;

  int32_t part_count_ = 0;
  int32_t words_[kMaxParts] = {};
  int32_t cells_[kMaxParts] = {};
  int32_t kept_count_[kMaxParts] = {};
  uint16_t kept_[kMaxParts][kMaxCodeBits] = {};  ///< the kept code bits, in order
  uint32_t set_count_[kMaxCodeBits] = {};        ///< build's scratch: per code bit, the images that have it
  int64_t offset_[kMaxParts] = {};
  /// Per part and cell, where its kCellPixels pixels sit in the packed image (the model's bit order).
  uint16_t pixels_[kMaxParts][kMaxCells * kCellPixels] = {};
  alignas(64) uint64_t images_[int64_t(kMaxN) * MaxWords] = {};
};

/// The 2×2 level, one bit a cell (2 of 4 pixels): its candidates are measured exactly
/// (rerank_hamming_masked).
using Pooled2Parts = PooledParts<2, 1, kMaxPool2Words>;
/// The 4×4 level, two bits a cell (6 and 11 of 16 pixels): its candidates are measured on
/// Pooled2Parts' rows (rerank_hamming). Two levels, because one majority bit of 16 pixels drops
/// too many of the exact neighbours from the candidates (docs/protocol_b.md).
using Pooled4Parts = PooledParts<4, 2, kMaxPool4Words>;
/// The 4×4 level, which every frame scans over all n, leaves out the code bits on which at most
/// one training image in a thousand differs from the rest (PooledParts::build's `rare`).
inline constexpr float kPool4RareShare = 0.001f;

extern template class PooledParts<2, 1, kMaxPool2Words>;
extern template class PooledParts<4, 2, kMaxPool4Words>;

}  // namespace mocap
