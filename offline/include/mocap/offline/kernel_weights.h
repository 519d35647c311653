// Kernel weights and the shipped out-of-sample path (DESIGN §4.6–4.7; Bengio et al. 2004, the LLE
// case). For a new image x with k nearest training images j and reconstruction weights w_j(x), the
// embedding is y = Σ_j w_j(x) K_j; in the c → ∞ limit of the LLE kernel K = Y^tr (what
// scikit-learn's transform does), and a per-dimension scale is allowed. Pose synthesis then finds
// the k_out nearest training rows to y, weighs them as in §4.3 and combines their poses.
//
// Everything after training runs through the firmware core's own functions in float (knn.h,
// weights.h, project.h, pose.h), composed in the order of Estimator::run, so what the trainer
// validates and the evaluator measures is what ships (tests check bit equality with the Estimator).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "mocap/blob.h"
#include "mocap/capacity.h"
#include "mocap/offline/eigensolver.h"

namespace mocap::offline {

/// K = Y · diag(dimension_scale) (n × d). An empty scale uses sqrt(n) for every dimension: unit
/// variance per coordinate (the eigenvectors have unit norm), friendly to float32 in the blob; a
/// uniform scale changes neither neighbours nor reconstruction weights.
Eigen::MatrixXd kernel_weights(const Spectrum& embedding, const Eigen::VectorXd& dimension_scale = {});

/// The float arrays of a model as the firmware reads them, and a ModelView over them. The blob's
/// training embedding is K itself, so y and the training rows live in one space. Not copyable
/// (the view points into the vectors); `images` must outlive it.
struct ShippedModel {
  std::vector<float> kernel_weights;  ///< n × d
  std::vector<float> poses;           ///< n × P
  ModelView view;

  ShippedModel(const uint64_t* images, int32_t n, int32_t cameras, int32_t words_per_image,
               const Eigen::MatrixXd& kernel_weights, const Eigen::MatrixXd& poses, int32_t k, int32_t k_out,
               double reg, uint32_t pose_encoding);
  ShippedModel(const ShippedModel&) = delete;
  ShippedModel& operator=(const ShippedModel&) = delete;
};

/// The image half of the estimator: k nearest training images (skipping `exclude_index`, or −1)
/// and their reconstruction weights. False when the weights fail.
struct ImageStep {
  int32_t k = 0;
  int32_t neighbours[kMaxK] = {};
  float weights[kMaxK] = {};
};
[[nodiscard]] bool image_step(const ModelView& model, const uint64_t* packed, int32_t exclude_index, ImageStep& out);

/// y = Σ w_j K_j (d floats).
void project_image_step(const ModelView& model, const ImageStep& step, float* y_out);

/// The manifold half: k_out nearest training rows to y (skipping `exclude_index`), weights,
/// combined pose projected onto valid rotations (pose_dim floats). False on a numerical failure.
[[nodiscard]] bool pose_from_manifold(const ModelView& model, const float* y, int32_t k_out, int32_t exclude_index,
                                      float* pose_out);

/// The image-knn baseline: the poses of the image neighbours combined with the image weights,
/// projected.
[[nodiscard]] bool pose_from_image_step(const ModelView& model, const ImageStep& step, float* pose_out);

}  // namespace mocap::offline
