#include "mocap/project.h"

namespace mocap {

void project_out_of_sample(const float* kernel_weights, int32_t d, const int32_t* indices,
                           const float* weights, int32_t k, float* y_out) {
  for (int32_t c = 0; c < d; ++c) y_out[c] = 0.0f;
  for (int32_t j = 0; j < k; ++j) {
    const float* row = kernel_weights + static_cast<int64_t>(indices[j]) * d;
    for (int32_t c = 0; c < d; ++c) y_out[c] += weights[j] * row[c];
  }
}

void euclidean_gram(const float* y, const float* points, int32_t d, const int32_t* indices,
                    int32_t k, float* gram_out) {
  for (int32_t j = 0; j < k; ++j) {
    const float* a = points + static_cast<int64_t>(indices[j]) * d;
    for (int32_t l = j; l < k; ++l) {
      const float* b = points + static_cast<int64_t>(indices[l]) * d;
      // Differences first: better conditioned than expanding into squared norms.
      float g = 0.0f;
      for (int32_t c = 0; c < d; ++c) g += (y[c] - a[c]) * (y[c] - b[c]);
      gram_out[j * k + l] = g;
      gram_out[l * k + j] = g;
    }
  }
}

void combine_poses(const float* training_poses, int32_t pose_dim, const int32_t* indices,
                   const float* weights, int32_t k, float* pose_out) {
  for (int32_t c = 0; c < pose_dim; ++c) pose_out[c] = 0.0f;
  for (int32_t j = 0; j < k; ++j) {
    const float* row = training_poses + static_cast<int64_t>(indices[j]) * pose_dim;
    for (int32_t c = 0; c < pose_dim; ++c) pose_out[c] += weights[j] * row[c];
  }
}

float reconstruction_residual(const float* gram, const float* weights, int32_t k) {
  float sum = 0.0f;
  for (int32_t j = 0; j < k; ++j)
    for (int32_t l = 0; l < k; ++l) sum += weights[j] * gram[j * k + l] * weights[l];
  return sum;
}

}  // namespace mocap
