#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "mocap/estimator.h"
#include "mocap/offline/align.h"
#include "mocap/offline/kernel_weights.h"
#include "mocap/offline/resolve.h"
#include "mocap/offline/synthetic.h"

using namespace mocap::offline;

namespace {

double direction_error_deg(const float* estimate, const double* truth) {
  double a[3], b[3], e[kSyntheticPoseDim];
  for (int32_t c = 0; c < kSyntheticPoseDim; ++c) e[c] = estimate[c];
  arm_direction_from_pose(e, a);
  arm_direction_from_pose(truth, b);
  return angle_between_deg(a, b);
}

LleProblem problem_of(const SyntheticArmSet& set) {
  LleProblem p;
  p.images = set.images.data();
  p.n = set.n;
  p.words_per_image = set.words_per_image;
  p.poses = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      set.poses.data(), set.n, kSyntheticPoseDim);
  p.cameras = set.cameras;
  p.threads = 2;
  return p;
}

}  // namespace

TEST_SUITE("offline.align") {
  TEST_CASE("after normalisation the pose embedding costs one per dimension in both terms") {
    const SyntheticArmSet set = make_synthetic_arm_set(400, 2, 31);
    const TrainedManifold t = train_manifold(problem_of(set), 1.0, EigenSolverOptions{});
    const Spectrum p = smallest_eigenvectors(t.m_pose / t.scale_pose, EigenSolverOptions{3});
    CHECK(p.values.mean() == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(embedding_cost(t.m_image / t.scale_image, t.pose_spectrum.vectors) == doctest::Approx(1.0).epsilon(1e-9));
    CHECK(embedding_cost(t.m_pose / t.scale_pose, t.pose_spectrum.vectors) == doctest::Approx(1.0).epsilon(1e-6));
  }

  TEST_CASE("alignment improves the leave-out pose error over image-only LLE in an ambiguous case") {
    // Given one camera: an arm and its mirror image through the image plane look almost alike
    const SyntheticArmSet set = make_synthetic_arm_set(1200, 1, 32);
    AlignmentSearch search;
    search.mu_grid = {0.0, 0.1, 1.0, 10.0};
    // When mu and k_out are chosen by leave-out validation on the training set
    const AlignmentChoice choice = choose_alignment(problem_of(set), search, EigenSolverOptions{}, direction_error_deg);
    double image_only = HUGE_VAL;
    for (const AlignmentCandidate& c : choice.table)
      if (c.mu == 0.0) image_only = std::min(image_only, c.mean_error);
    INFO("chosen mu " << choice.mu << ", k_out " << choice.k_out << ": " << choice.mean_error
                      << " deg; image-only LLE " << image_only << " deg");
    // Then an aligned manifold wins, by a wide margin
    CHECK(choice.mu > 0.0);
    CHECK(choice.mean_error < 0.7 * image_only);
  }

  TEST_CASE("the equation-7 re-solve and the out-of-sample projection agree on easy data") {
    // Given two cameras at ±45° (little ambiguity) and test poses drawn apart from training
    const SyntheticArmSet train = make_synthetic_arm_set(400, 2, 33);
    const SyntheticArmSet test = make_synthetic_arm_set(12, 2, 34);
    const LleProblem problem = problem_of(train);
    const TrainedManifold t = train_manifold(problem, 1.0, EigenSolverOptions{});
    const ShippedModel model(problem.images, problem.n, problem.cameras, problem.words_per_image, t.kernel_weights,
                             problem.poses, problem.k, 10, problem.reg, mocap::kPoseEncodingRot6d);
    double oos_sum = 0, resolve_sum = 0;
    for (int32_t q = 0; q < test.n; ++q) {
      const uint64_t* image = test.images.data() + static_cast<size_t>(q) * test.words_per_image;
      ImageStep step;
      REQUIRE(image_step(model.view, image, -1, step));
      float y_oos[3], pose_oos[kSyntheticPoseDim], pose_resolve[kSyntheticPoseDim];
      project_image_step(model.view, step, y_oos);
      const Eigen::VectorXf y_resolve = resolve_embedding(problem, t, image, EigenSolverOptions{}).cast<float>();
      REQUIRE(pose_from_manifold(model.view, y_oos, 10, -1, pose_oos));
      REQUIRE(pose_from_manifold(model.view, y_resolve.data(), 10, -1, pose_resolve));
      const double* truth = test.poses.data() + static_cast<size_t>(q) * kSyntheticPoseDim;
      oos_sum += direction_error_deg(pose_oos, truth);
      resolve_sum += direction_error_deg(pose_resolve, truth);
    }
    const double oos_mean = oos_sum / test.n, resolve_mean = resolve_sum / test.n;
    INFO("mean error: oos " << oos_mean << " deg, resolve " << resolve_mean << " deg");
    CHECK(oos_mean < 5.0);
    CHECK(resolve_mean < 5.0);
    CHECK(std::abs(oos_mean - resolve_mean) < 1.0);
  }

  TEST_CASE("the offline out-of-sample path equals the firmware Estimator bit for bit") {
    const SyntheticArmSet train = make_synthetic_arm_set(300, 2, 35);
    const SyntheticArmSet test = make_synthetic_arm_set(20, 2, 36);
    const LleProblem problem = problem_of(train);
    const TrainedManifold t = train_manifold(problem, 1.0, EigenSolverOptions{});
    const ShippedModel model(problem.images, problem.n, problem.cameras, problem.words_per_image, t.kernel_weights,
                             problem.poses, problem.k, 9, problem.reg, mocap::kPoseEncodingRot6d);
    static mocap::Estimator estimator;  // ~63 MB: static storage, not the stack
    mocap::EstimatorConfig config;
    config.filter = false;
    REQUIRE(estimator.init(model.view, config).ok());
    for (int32_t q = 0; q < test.n; ++q) {
      const uint64_t* image = test.images.data() + static_cast<size_t>(q) * test.words_per_image;
      ImageStep step;
      REQUIRE(image_step(model.view, image, -1, step));
      float y[3], pose[kSyntheticPoseDim], baseline[kSyntheticPoseDim];
      project_image_step(model.view, step, y);
      REQUIRE(pose_from_manifold(model.view, y, 9, -1, pose));
      REQUIRE(pose_from_image_step(model.view, step, baseline));
      mocap::Estimate oos, knn;
      REQUIRE(estimator.estimate_from_packed(image, problem.words_per_image, mocap::EstimateMethod::kOutOfSample, -1, oos).ok());
      REQUIRE(estimator.estimate_from_packed(image, problem.words_per_image, mocap::EstimateMethod::kImageKnn, -1, knn).ok());
      for (int32_t c = 0; c < 3; ++c) CHECK(y[c] == oos.manifold_coords[c]);
      for (int32_t c = 0; c < kSyntheticPoseDim; ++c) {
        CHECK(pose[c] == oos.unfiltered_pose[c]);
        CHECK(baseline[c] == knn.unfiltered_pose[c]);
      }
    }
  }
}
