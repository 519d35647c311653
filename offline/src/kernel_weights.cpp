#include "mocap/offline/kernel_weights.h"

#include <cmath>

#include "mocap/knn.h"
#include "mocap/pose.h"
#include "mocap/popcount.h"
#include "mocap/project.h"
#include "mocap/sim/error.h"
#include "mocap/weights.h"

namespace mocap::offline {

Eigen::MatrixXd kernel_weights(const Spectrum& embedding, const Eigen::VectorXd& dimension_scale) {
  const Eigen::Index d = embedding.vectors.cols();
  Eigen::VectorXd scale = dimension_scale.size() == 0
                              ? Eigen::VectorXd::Constant(d, std::sqrt(static_cast<double>(embedding.vectors.rows())))
                              : dimension_scale;
  if (scale.size() != d) throw sim::Error("kernel_weights: dimension_scale has the wrong length");
  return embedding.vectors * scale.asDiagonal();
}

ShippedModel::ShippedModel(const uint64_t* images, int32_t n, int32_t cameras, int32_t words_per_image,
                           const Eigen::MatrixXd& kernel_weights_in, const Eigen::MatrixXd& poses_in, int32_t k,
                           int32_t k_out, double reg, uint32_t pose_encoding) {
  if (kernel_weights_in.rows() != n || poses_in.rows() != n)
    throw sim::Error("ShippedModel: kernel weights and poses must have n rows");
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> kf = kernel_weights_in.cast<float>();
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> pf = poses_in.cast<float>();
  kernel_weights.assign(kf.data(), kf.data() + kf.size());
  poses.assign(pf.data(), pf.data() + pf.size());
  view.n = n;
  view.m = cameras;
  view.words_per_image = words_per_image;
  view.d = static_cast<int32_t>(kernel_weights_in.cols());
  view.pose_dim = static_cast<int32_t>(poses_in.cols());
  view.k = k;
  view.k_out = k_out;
  view.reg = static_cast<float>(reg);
  view.pose_encoding = pose_encoding;
  view.packed_images = images;
  view.kernel_weights = kernel_weights.data();
  view.training_embedding = kernel_weights.data();
  view.training_poses = poses.data();
  const Status status = validate_model(view);
  if (!status.ok()) {
    char message[160];
    throw sim::Error(std::string("ShippedModel: ") + status.format(message, sizeof message));
  }
}

bool image_step(const ModelView& model, const uint64_t* packed, int32_t exclude_index, ImageStep& out) {
  HammingNeighbour nn[kMaxK];
  const int32_t k = knn_hamming(packed, model.packed_images, model.n, model.words_per_image, model.k, exclude_index, nn);
  if (k < model.k) return false;
  uint32_t h[kMaxK];
  for (int32_t j = 0; j < k; ++j) {
    out.neighbours[j] = nn[j].index;
    h[j] = nn[j].distance;
  }
  float gram[kMaxK * kMaxK];
  const int32_t words = model.words_per_image;
  hamming_gram<float>(h, k,
                      [&](int32_t j, int32_t l) {
                        return hamming(model.packed_images + int64_t(out.neighbours[j]) * words,
                                       model.packed_images + int64_t(out.neighbours[l]) * words, words);
                      },
                      gram);
  out.k = k;
  return reconstruction_weights<float>(gram, k, model.reg, out.weights);
}

void project_image_step(const ModelView& model, const ImageStep& step, float* y_out) {
  project_out_of_sample(model.kernel_weights, model.d, step.neighbours, step.weights, step.k, y_out);
}

bool pose_from_manifold(const ModelView& model, const float* y, int32_t k_out, int32_t exclude_index, float* pose_out) {
  if (k_out < 1 || k_out > kMaxKOut || k_out > kMaxK) return false;
  EuclideanNeighbour nn[kMaxKOut];
  if (knn_euclidean(y, model.training_embedding, model.n, model.d, k_out, exclude_index, nn) < k_out) return false;
  int32_t index[kMaxKOut];
  for (int32_t j = 0; j < k_out; ++j) index[j] = nn[j].index;
  float gram[kMaxKOut * kMaxKOut];
  euclidean_gram(y, model.training_embedding, model.d, index, k_out, gram);
  float w[kMaxKOut];
  if (!reconstruction_weights<float>(gram, k_out, model.reg, w)) return false;
  combine_poses(model.training_poses, model.pose_dim, index, w, k_out, pose_out);
  return project_pose(model.pose_encoding, model.pose_dim, pose_out);
}

bool pose_from_image_step(const ModelView& model, const ImageStep& step, float* pose_out) {
  combine_poses(model.training_poses, model.pose_dim, step.neighbours, step.weights, step.k, pose_out);
  return project_pose(model.pose_encoding, model.pose_dim, pose_out);
}

}  // namespace mocap::offline
