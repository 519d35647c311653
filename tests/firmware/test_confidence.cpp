// Estimate::confidence (estimator.h): calibrated at init from leave-one-out training frames, 1 on
// a training image, falling as the query moves away from the manifold.
#include <doctest/doctest.h>

#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "blob_writer.h"
#include "mocap/estimator.h"
#include "synthetic_model.h"

using namespace mocap;

namespace {

struct BarModel {
  std::vector<uint8_t> blob;
  BlobView view;
  std::unique_ptr<Estimator> estimator = std::make_unique<Estimator>();  // big: not on the stack
  std::unique_ptr<Estimate> estimate = std::make_unique<Estimate>();
  explicit BarModel(int32_t n, int32_t k = 8) : blob(write_blob(test::bar_model(n, 0.1, 1.5, k, 4))) {
    REQUIRE(open_blob(blob.data(), blob.size(), view).ok());
    EstimatorConfig cfg;
    cfg.filter = false;
    REQUIRE(estimator->init(view, cfg).ok());
  }
  const uint64_t* image(int32_t i) const {
    return view.model.packed_images + static_cast<size_t>(i) * view.model.words_per_image;
  }
  // Training image i with each of its D bits flipped with probability `fraction` (seeded by i).
  std::vector<uint64_t> flipped(int32_t i, double fraction) const {
    std::vector<uint64_t> out(image(i), image(i) + view.model.words_per_image);
    std::mt19937_64 rng(1000 + static_cast<uint64_t>(i));
    std::bernoulli_distribution flip(fraction);
    for (int32_t b = 0; b < view.model.m * kTileBits; ++b)
      if (flip(rng)) out[static_cast<size_t>(b / 64)] ^= uint64_t{1} << (b % 64);
    return out;
  }
  float confidence(const uint64_t* packed, EstimateMethod method) {
    REQUIRE(estimator->estimate_from_packed(packed, view.model.words_per_image, method, -1, *estimate).ok());
    return estimate->confidence;
  }
};

}  // namespace

TEST_SUITE("firmware.confidence") {
  TEST_CASE("a clean training image scores higher than the same image with 10 percent of its bits flipped") {
    BarModel bar(121);
    for (EstimateMethod method : {EstimateMethod::kOutOfSample, EstimateMethod::kImageKnn}) {
      for (int32_t i : {0, 30, 60, 90, 120}) {
        CAPTURE(i);
        const float clean = bar.confidence(bar.image(i), method);
        const std::vector<uint64_t> noisy = bar.flipped(i, 0.10);
        const float flipped = bar.confidence(noisy.data(), method);
        // A training image is its own nearest neighbour: every distance is zero but for the
        // regularised weights' small residual.
        CHECK(clean == doctest::Approx(1.0f).epsilon(1e-3));
        CHECK(flipped < 0.5f * clean);
        CHECK(bar.estimate->distance_score > 1.0f);
      }
    }
  }

  TEST_CASE("the confidence falls as more bits are flipped") {
    BarModel bar(121);
    const double fractions[] = {0.0, 0.005, 0.02, 0.05, 0.10};
    double previous = 1e9;
    for (double fraction : fractions) {
      double sum = 0;
      for (int32_t i = 5; i < 121; i += 10) {
        const std::vector<uint64_t> noisy = bar.flipped(i, fraction);
        sum += bar.confidence(noisy.data(), EstimateMethod::kOutOfSample);
      }
      CAPTURE(fraction);
      CHECK(sum < previous);
      previous = sum;
    }
  }

  TEST_CASE("the calibration is deterministic and uses 64 evenly spaced leave-one-out training frames") {
    BarModel a(121), b(121);
    const ConfidenceCalibration& ca = a.estimator->confidence_calibration();
    const ConfidenceCalibration& cb = b.estimator->confidence_calibration();
    CHECK(ca.frames == kConfidenceCalibrationFrames);
    CHECK(std::memcmp(&ca, &cb, sizeof ca) == 0);
    // Left out, a training frame is one grid step from its nearest neighbour: distances above zero.
    CHECK(ca.typical_hamming_bits > 1.0f);
    CHECK(ca.typical_residual_bits >= 1.0f);
    CHECK(ca.typical_manifold_distance > 0.0f);
    CHECK(ca.typical_manifold_distance < 0.1f);  // the grid step on the unit circle is 0.012
    CHECK(ca.score_p95_out_of_sample >= 1.0f);   // the median of each ratio is 1
    CHECK(ca.score_p95_image_knn >= 1.0f);
    // Re-initialising recomputes the same numbers.
    EstimatorConfig cfg;
    cfg.filter = false;
    REQUIRE(a.estimator->init(a.view, cfg).ok());
    CHECK(std::memcmp(&a.estimator->confidence_calibration(), &cb, sizeof cb) == 0);
  }

  TEST_CASE("a model whose n is not above k has no calibration frame and keeps the neutral calibration") {
    BarModel bar(8, 8);
    const ConfidenceCalibration& c = bar.estimator->confidence_calibration();
    CHECK(c.frames == 0);
    CHECK(c.typical_hamming_bits == 1.0f);
    CHECK(c.score_p95_out_of_sample == 1.0f);
    // The distances are then in raw units (bits, embedding units): still a defined score.
    const float confidence = bar.confidence(bar.image(3), EstimateMethod::kOutOfSample);
    CHECK(confidence > 0.0f);
    CHECK(confidence <= 1.0f);
  }
}
