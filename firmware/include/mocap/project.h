// The out-of-sample projection and pose synthesis (DESIGN §4.6–4.7) on plain arrays, so the trainer
// can call them on its own matrices. Row-major; `indices` select rows. Never allocate.
#pragma once

#include <cstdint>

namespace mocap {

/// y = Σ_j w_j K_{indices_j}: the out-of-sample projection with kernel_weights K (n × d).
void project_out_of_sample(const float* kernel_weights, int32_t d, const int32_t* indices,
                           const float* weights, int32_t k, float* y_out);

/// G_jl = (y − Y_j)·(y − Y_l) for the k selected rows of `points` (n × d): the local Gram in R^d.
void euclidean_gram(const float* y, const float* points, int32_t d, const int32_t* indices,
                    int32_t k, float* gram_out);

/// pose = Σ_j w_j P_{indices_j} over training_poses P (n × pose_dim), before projection.
void combine_poses(const float* training_poses, int32_t pose_dim, const int32_t* indices,
                   const float* weights, int32_t k, float* pose_out);

/// wᵀ G w: for weights summing to 1 this is |x − Σ w_j a_j|², the reconstruction residual.
float reconstruction_residual(const float* gram, const float* weights, int32_t k);

}  // namespace mocap
