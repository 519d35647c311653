// Kernel weights and the out-of-sample path (DESIGN §4.6–4.7; Bengio et al. 2004, the LLE case).
// For a new image x with k nearest training images j and reconstruction weights w_j(x), the
// embedding is y = Σ_j w_j(x) K_j. In the c → ∞ limit of the LLE kernel K = Y^tr (what
// scikit-learn's transform does); a per-dimension scale is allowed. Pose synthesis then finds the
// k_out nearest training rows of K to y, weighs them as in §4.3 (Euclidean Gram in R^d) and
// combines their poses. This is the evaluation twin of the firmware Estimator: same weights code
// (weights.h), same order of neighbours (distance, then index).
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "mocap/offline/eigensolver.h"

namespace mocap::offline {

/// K = Y · diag(dimension_scale) (n × d). An empty scale uses sqrt(n) for every dimension: unit
/// variance per coordinate (the eigenvectors have unit norm), friendly to float32 in the blob; a
/// uniform scale changes neither neighbours nor reconstruction weights.
Eigen::MatrixXd kernel_weights(const Spectrum& embedding, const Eigen::VectorXd& dimension_scale = {});

/// The k nearest rows of `images` (n × words) to `query` by Hamming distance, nearest first, ties by
/// index; `exclude` (or −1) is skipped. Writes k indices and distances.
void knn_query_binary(const uint64_t* query, const uint64_t* images, int32_t n, int32_t words_per_image,
                      int32_t k, int32_t exclude, int32_t* index_out, uint32_t* distance_out);

/// y = Σ_j w_j(x) K_j over the k nearest training images. Returns false when the weights fail.
[[nodiscard]] bool project_out_of_sample(const uint64_t* query, const uint64_t* images, int32_t n,
                                         int32_t words_per_image, const Eigen::MatrixXd& kernel_weights,
                                         int32_t k, double reg, Eigen::VectorXd& y_out);

/// The combined (not yet re-orthonormalised) pose of the k_out nearest rows of `manifold` (n × d)
/// to y: Σ w_j poses_j with the §4.3 weights in R^d. `poses` is n × P. Returns false on failure.
[[nodiscard]] bool pose_from_manifold(const Eigen::VectorXd& y, const Eigen::MatrixXd& manifold,
                                      const Eigen::MatrixXd& poses, int32_t k_out, double reg,
                                      Eigen::VectorXd& pose_out);

/// The image-knn baseline: the poses of the k nearest training images combined directly with
/// their image reconstruction weights (a silhouette lookup).
[[nodiscard]] bool pose_from_image_neighbours(const uint64_t* query, const uint64_t* images, int32_t n,
                                              int32_t words_per_image, const Eigen::MatrixXd& poses,
                                              int32_t k, double reg, Eigen::VectorXd& pose_out);

}  // namespace mocap::offline
