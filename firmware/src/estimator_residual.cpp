// The Estimator's per-camera residual (Estimate::camera_residual): how far each camera's bits lie
// from the estimate's neighbours, in units of held-out training frames (ConfidenceCalibration).
#include "mocap/estimator.h"

#include "mocap/knn.h"

namespace mocap {

void Estimator::build_camera_masks() {
  const ModelView& mv = model_;
  const int32_t words = mv.words_per_image;
  for (int32_t c = 0; c < kMaxCameras; ++c)
    for (int32_t w = 0; w < kMaxWordsPerImage; ++w) camera_masks_[c][w] = 0;
  // pack_tiles' natural order: per tile row, the m cameras' S bits side by side; the bit order
  // then moves each of them (blob.h).
  const int32_t bits = mv.m * kTileBits;
  for (int32_t bit = 0; bit < bits; ++bit) {
    const int32_t camera = (bit / kTileSide) % mv.m;
    const int32_t at = mv.bit_order != nullptr ? mv.bit_order[bit] : bit;
    camera_masks_[camera][at >> 6] |= uint64_t{1} << (at & 63);
  }
  for (int32_t c = 0; c < mv.m; ++c) mask_word_span(camera_masks_[c], words, camera_span_[c][0], camera_span_[c][1]);
  for (int32_t p = 0; p < mv.part_count; ++p) {
    const uint64_t* part = mv.part_masks + int64_t(p) * words;
    for (int32_t c = 0; c < mv.m; ++c) {
      uint64_t* mask = part_camera_masks_[p][c];
      for (int32_t w = 0; w < words; ++w) mask[w] = part[w] & camera_masks_[c][w];
      mask_word_span(mask, words, part_camera_span_[p][c][0], part_camera_span_[p][c][1]);
    }
  }
}

namespace {

// Σ_j w̃_j · H_mask(x, a_j) over the words [span[0], span[1]), with w̃ the reconstruction weights'
// positive part normalised to sum 1 (a negative weight would make a distance count against itself;
// all non-positive: the plain mean).
float weighted_hamming(const uint64_t* packed, const ModelView& mv, const int32_t* index, const float* weights, int32_t k,
                       const uint64_t* mask, const int32_t* span) {
  if (span[1] <= span[0] || k < 1) return 0.0f;
  float positive = 0.0f;
  for (int32_t j = 0; j < k; ++j) positive += weights[j] > 0.0f ? weights[j] : 0.0f;
  float sum = 0.0f;
  for (int32_t j = 0; j < k; ++j) {
    const float w = positive > 0.0f ? (weights[j] > 0.0f ? weights[j] / positive : 0.0f) : 1.0f / static_cast<float>(k);
    if (w == 0.0f) continue;
    const uint64_t* a = mv.packed_images + int64_t(index[j]) * mv.words_per_image;
    sum += w * static_cast<float>(hamming_masked(packed + span[0], a + span[0], mask + span[0], span[1] - span[0]));
  }
  return sum;
}

}  // namespace

void Estimator::camera_residual_bits(const uint64_t* packed, const Estimate& e, float* bits) const {
  const ModelView& mv = model_;
  for (int32_t c = 0; c < mv.m; ++c) {
    if (e.k > 0) {
      bits[c] = weighted_hamming(packed, mv, e.neighbours, e.neighbour_weights, e.k, camera_masks_[c], camera_span_[c]);
      continue;
    }
    // part-knn without the whole-image scan: each part's neighbours, on the part's bits in camera c.
    float sum = 0.0f;
    for (int32_t p = 0; p < e.part_count; ++p)
      sum += weighted_hamming(packed, mv, e.part_neighbours[p], e.part_neighbour_weights[p], e.part_k,
                              part_camera_masks_[p][c], part_camera_span_[p][c]);
    bits[c] = sum;
  }
}

void Estimator::score_camera_residuals(const uint64_t* packed, Estimate& out) const {
  float bits[kMaxCameras];
  camera_residual_bits(packed, out, bits);
  const float* typical = out.method == EstimateMethod::kPartKnn ? calibration_.typical_part_camera_residual_bits.data()
                                                                : calibration_.typical_camera_residual_bits.data();
  out.camera_count = model_.m;
  for (int32_t c = 0; c < kMaxCameras; ++c) out.camera_residual[c] = c < model_.m ? bits[c] / typical[c] : 0.0f;
}

}  // namespace mocap
