// Estimate::camera_residual (estimator.h, estimator_residual.cpp): per camera, the estimate's
// neighbours' weighted Hamming distance on that camera's bits, over its median on the
// leave-one-out calibration frames.
#include <doctest/doctest.h>

#include <memory>
#include <vector>

#include "blob_writer.h"
#include "mocap/estimator.h"
#include "mocap/knn.h"
#include "synthetic_model.h"

using namespace mocap;

namespace {

// Camera c's bits of a packed image in the model's bit order (a reference independent of the
// estimator's masks): pack_tiles puts tile row r of camera c at bits r·m·S + c·S ... + S − 1.
std::vector<uint64_t> camera_mask(const ModelView& mv, int32_t camera) {
  std::vector<uint64_t> mask(static_cast<size_t>(mv.words_per_image), 0);
  for (int32_t r = 0; r < kTileSide; ++r)
    for (int32_t x = 0; x < kTileSide; ++x) {
      const int32_t bit = (r * mv.m + camera) * kTileSide + x;
      const int32_t at = mv.bit_order != nullptr ? mv.bit_order[bit] : bit;
      mask[static_cast<size_t>(at / 64)] |= uint64_t{1} << (at % 64);
    }
  return mask;
}

// Σ_j w̃_j H_mask(x, a_j) with w̃ the positive weights normalised, as the header describes.
double weighted_distance(const ModelView& mv, const uint64_t* packed, const int32_t* index, const float* weights,
                         int32_t k, const std::vector<uint64_t>& mask) {
  double positive = 0, sum = 0;
  for (int32_t j = 0; j < k; ++j) positive += weights[j] > 0 ? weights[j] : 0;
  for (int32_t j = 0; j < k; ++j) {
    if (!(weights[j] > 0)) continue;
    const uint64_t* a = mv.packed_images + static_cast<size_t>(index[j]) * mv.words_per_image;
    sum += weights[j] / positive * hamming_masked(packed, a, mask.data(), mv.words_per_image);
  }
  return sum;
}

// A model's blob, opened, and an Estimator on it running `method` without the filter.
struct Model {
  std::vector<uint8_t> bytes;
  BlobView view;
  std::unique_ptr<Estimator> est = std::make_unique<Estimator>();  // big: not on the stack
  std::unique_ptr<Estimate> e = std::make_unique<Estimate>();
  Model(const BlobContents& contents, EstimateMethod method) : bytes(write_blob(contents)) {
    REQUIRE(open_blob(bytes.data(), bytes.size(), view).ok());
    EstimatorConfig cfg;
    cfg.method = method;
    cfg.filter = false;
    REQUIRE(est->init(view, cfg).ok());
  }
};

}  // namespace

TEST_SUITE("firmware.camera_residual") {
  TEST_CASE("each camera's residual is its neighbours' weighted distance on its own bits over its training median") {
    // Given the bar model and frames between its training angles
    Model model(test::bar_model(121, 0.1, 1.5, 8, 4), EstimateMethod::kImageKnn);
    const BlobView& view = model.view;
    Estimator* est = model.est.get();
    Estimate* e = model.e.get();
    const ConfidenceCalibration& cal = est->confidence_calibration();
    const double step = 1.4 / 120;
    double mean[2] = {0, 0};
    for (int32_t i = 0; i < 20; ++i) {
      const double angle = 0.1 + (6 * i + 0.5) * step;
      CAPTURE(angle);
      const std::vector<test::Mask> masks = test::bar_scene(angle);
      const FrameView frames[2] = {masks[0].view(), masks[1].view()};
      REQUIRE(est->estimate(frames, 2, uint64_t(i), uint64_t(i) * 33000000, *e).ok());
      // Then camera c's value times its median is the reference distance on camera c's bits
      REQUIRE(e->camera_count == 2);
      for (int32_t c = 0; c < 2; ++c) {
        CHECK(cal.typical_camera_residual_bits[c] >= 1.0f);
        const double bits = weighted_distance(view.model, est->packed(), e->neighbours, e->neighbour_weights, e->k,
                                              camera_mask(view.model, c));
        CHECK(e->camera_residual[c] * cal.typical_camera_residual_bits[c] == doctest::Approx(bits).epsilon(1e-4));
        mean[c] += e->camera_residual[c] / 20;
      }
    }
    // And a frame between training images is about as far as the held-out calibration frames
    for (double m : mean) {
      CHECK(m > 0.2);
      CHECK(m < 2.0);
    }
  }

  TEST_CASE("a camera whose silhouette disagrees with the other's has the larger residual, the other stays near 1") {
    Model model(test::bar_model(121, 0.1, 1.5, 8, 4), EstimateMethod::kOutOfSample);
    Estimator* est = model.est.get();
    Estimate* e = model.e.get();
    for (double angle : {0.4, 0.8, 1.2}) {
      CAPTURE(angle);
      // Camera 1 sees the bar of another angle: as if it had turned.
      std::vector<test::Mask> masks = test::bar_scene(angle);
      masks[1] = test::bar_scene(angle + 0.6)[1];
      const FrameView frames[2] = {masks[0].view(), masks[1].view()};
      REQUIRE(est->estimate(frames, 2, 1, 1, *e).ok());
      CHECK(e->camera_residual[1] > 3.0f);
      CHECK(e->camera_residual[1] > 3.0f * e->camera_residual[0]);
    }
  }

  TEST_CASE("part-knn's residual sums its parts' neighbours' distances, each on its mask's bits in the camera") {
    Model model(test::two_bar_model(200, 0.1, 1.5, 5, 8, 4), EstimateMethod::kPartKnn);
    Estimator* est = model.est.get();
    Estimate* e = model.e.get();
    const ModelView& mv = model.view.model;
    const ConfidenceCalibration& cal = est->confidence_calibration();
    for (double a : {0.3, 0.9}) {
      for (double b : {0.5, 1.3}) {
        const std::vector<test::Mask> masks = test::two_bar_scene(a, b);
        const FrameView frames[2] = {masks[0].view(), masks[1].view()};
        REQUIRE(est->estimate(frames, 2, 1, 1, *e).ok());
        REQUIRE(e->k == 0);  // the parts cover both joints: no whole-image scan
        REQUIRE(e->part_count == 2);
        for (int32_t c = 0; c < 2; ++c) {
          const std::vector<uint64_t> camera = camera_mask(mv, c);
          double bits = 0;
          for (int32_t p = 0; p < e->part_count; ++p) {
            std::vector<uint64_t> mask = camera;
            for (size_t w = 0; w < mask.size(); ++w) mask[w] &= mv.part_masks[static_cast<size_t>(p) * mask.size() + w];
            bits += weighted_distance(mv, est->packed(), e->part_neighbours[p], e->part_neighbour_weights[p], e->part_k,
                                      mask);
          }
          CHECK(e->camera_residual[c] * cal.typical_part_camera_residual_bits[c] == doctest::Approx(bits).epsilon(1e-4));
          CHECK(e->camera_residual[c] < 4.0f);
        }
      }
    }
  }
}
