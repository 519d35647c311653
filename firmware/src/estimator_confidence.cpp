// The Estimator's confidence: a frame's distances scored against those of held-out training
// frames (Estimate::distance_score, ConfidenceCalibration).
#include "mocap/estimator.h"

#include <cmath>

#include "mocap/statistics.h"

namespace mocap {
namespace {

// The two distances in bits the score reads: the whole image's, or for part-knn their sums over
// the parts.
void image_distances(const Estimate& e, float& residual_bits, float& nearest_bits) {
  if (e.method != EstimateMethod::kPartKnn) {
    residual_bits = e.image_residual_bits;
    nearest_bits = static_cast<float>(e.neighbour_hamming[0]);
    return;
  }
  float residual = 0.0f;
  uint32_t nearest = 0;
  for (int32_t p = 0; p < e.part_count; ++p) {
    residual += e.part_residual_bits[p];
    nearest += e.part_neighbour_hamming[p][0];
  }
  residual_bits = residual;
  nearest_bits = static_cast<float>(nearest);
}

}  // namespace

void Estimator::score_confidence(Estimate& out) const {
  const ConfidenceCalibration& c = calibration_;
  const bool parts = out.method == EstimateMethod::kPartKnn;
  float residual_bits = 0.0f, nearest_bits = 0.0f;
  image_distances(out, residual_bits, nearest_bits);
  float sum = residual_bits / (parts ? c.typical_part_residual_bits : c.typical_residual_bits) +
              nearest_bits / (parts ? c.typical_part_hamming_bits : c.typical_hamming_bits);
  float terms = 2.0f, p95 = parts ? c.score_p95_part_knn : c.score_p95_image_knn;
  if (out.method == EstimateMethod::kOutOfSample) {
    sum += out.manifold_distance / c.typical_manifold_distance;
    terms = 3.0f;
    p95 = c.score_p95_out_of_sample;
  }
  out.distance_score = sum / terms;
  // Flat while the frame is as close as held-out training frames are, steep beyond.
  const float r = out.distance_score / (2.0f * p95);
  out.confidence = 1.0f / (1.0f + (r * r) * (r * r));
}

void Estimator::calibrate_confidence() {
  calibration_ = ConfidenceCalibration{};
  const int32_t n = model_.n;
  const int32_t frames = n < kConfidenceCalibrationFrames ? n : kConfidenceCalibrationFrames;
  float residual[kConfidenceCalibrationFrames], hamming[kConfidenceCalibrationFrames],
      manifold[kConfidenceCalibrationFrames];
  // Each camera's residual in bits: calibration_ is the default here, so camera_residual is raw.
  float camera_bits[kMaxCameras][kConfidenceCalibrationFrames];
  Estimate& e = calibration_estimate_;
  int32_t count = 0;
  // The image terms are the same for every whole-image method; without a manifold its distance is 0.
  const EstimateMethod whole_image = model_.d > 0 ? EstimateMethod::kOutOfSample : EstimateMethod::kImageKnn;
  for (int32_t f = 0; f < frames; ++f) {
    // Evenly spaced over the training set, which pose sets order by seed or by clip time.
    const int32_t i = static_cast<int32_t>(static_cast<int64_t>(f) * n / frames);
    if (!run(model_.packed_images + int64_t(i) * model_.words_per_image, whole_image, i, e, nullptr).ok()) continue;
    image_distances(e, residual[count], hamming[count]);
    manifold[count] = e.manifold_distance;
    for (int32_t cam = 0; cam < model_.m; ++cam) camera_bits[cam][count] = e.camera_residual[cam];
    ++count;
  }
  if (count == 0) return;
  ConfidenceCalibration c;
  c.frames = count;
  float scratch[kConfidenceCalibrationFrames];
  const auto median = [&](const float* v, int32_t values) {
    for (int32_t j = 0; j < values; ++j) scratch[j] = v[j];
    return percentile(scratch, values, 0.5);
  };
  c.typical_residual_bits = std::fmax(1.0f, median(residual, count));
  c.typical_hamming_bits = std::fmax(1.0f, median(hamming, count));
  for (int32_t cam = 0; cam < model_.m; ++cam)
    c.typical_camera_residual_bits[cam] = std::fmax(1.0f, median(camera_bits[cam], count));
  const float typical_manifold = median(manifold, count);
  c.typical_manifold_distance = typical_manifold > 0.0f ? typical_manifold : 1.0f;
  for (int32_t j = 0; j < count; ++j)
    scratch[j] = (residual[j] / c.typical_residual_bits + hamming[j] / c.typical_hamming_bits) / 2.0f;
  c.score_p95_image_knn = std::fmax(1e-6f, percentile(scratch, count, 0.95));
  for (int32_t j = 0; j < count; ++j)
    scratch[j] = (residual[j] / c.typical_residual_bits + hamming[j] / c.typical_hamming_bits +
                  manifold[j] / c.typical_manifold_distance) / 3.0f;
  c.score_p95_out_of_sample = std::fmax(1e-6f, percentile(scratch, count, 0.95));
  // part-knn's distances are sums over the parts' masked ones: their own medians and p95.
  int32_t part_count = 0;
  for (int32_t f = 0; f < frames && model_.part_count > 0; ++f) {
    const int32_t i = static_cast<int32_t>(static_cast<int64_t>(f) * n / frames);
    if (!run(model_.packed_images + int64_t(i) * model_.words_per_image, EstimateMethod::kPartKnn, i, e, nullptr).ok()) continue;
    image_distances(e, residual[part_count], hamming[part_count]);
    for (int32_t cam = 0; cam < model_.m; ++cam) camera_bits[cam][part_count] = e.camera_residual[cam];
    ++part_count;
  }
  if (part_count > 0) {
    c.typical_part_residual_bits = std::fmax(1.0f, median(residual, part_count));
    c.typical_part_hamming_bits = std::fmax(1.0f, median(hamming, part_count));
    for (int32_t cam = 0; cam < model_.m; ++cam)
      c.typical_part_camera_residual_bits[cam] = std::fmax(1.0f, median(camera_bits[cam], part_count));
    for (int32_t j = 0; j < part_count; ++j)
      scratch[j] = (residual[j] / c.typical_part_residual_bits + hamming[j] / c.typical_part_hamming_bits) / 2.0f;
    c.score_p95_part_knn = std::fmax(1e-6f, percentile(scratch, part_count, 0.95));
  }
  calibration_ = c;
}

}  // namespace mocap
