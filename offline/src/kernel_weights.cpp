#include "mocap/offline/kernel_weights.h"

#include <array>
#include <cmath>
#include <vector>

#include "mocap/capacity.h"
#include "mocap/sim/error.h"
#include "mocap/weights.h"

namespace mocap::offline {
namespace {

inline bool before(uint32_t d, int32_t j, uint32_t d_ref, int32_t j_ref) {
  return d < d_ref || (d == d_ref && j < j_ref);
}

// Weights of `query`'s k nearest training images (the §4.3 solve on the Hamming Gram matrix).
bool image_weights(const uint64_t* query, const uint64_t* images, int32_t n, int32_t words, int32_t k, double reg,
                   std::array<int32_t, kMaxK>& index, std::array<double, kMaxK>& w) {
  if (k < 1 || k > kMaxK || k > n) return false;
  std::array<uint32_t, kMaxK> h{};
  knn_query_binary(query, images, n, words, k, -1, index.data(), h.data());
  std::array<double, kMaxK * kMaxK> gram{};
  const auto image = [&](int32_t i) { return images + static_cast<size_t>(i) * words; };
  hamming_gram<double>(h.data(), k, [&](int32_t a, int32_t b) { return hamming_distance(image(index[a]), image(index[b]), words); },
                       gram.data());
  return reconstruction_weights<double>(gram.data(), k, reg, w.data());
}

}  // namespace

Eigen::MatrixXd kernel_weights(const Spectrum& embedding, const Eigen::VectorXd& dimension_scale) {
  const Eigen::Index d = embedding.vectors.cols();
  Eigen::VectorXd scale = dimension_scale.size() == 0
                              ? Eigen::VectorXd::Constant(d, std::sqrt(static_cast<double>(embedding.vectors.rows())))
                              : dimension_scale;
  if (scale.size() != d) throw sim::Error("kernel_weights: dimension_scale has the wrong length");
  return embedding.vectors * scale.asDiagonal();
}

void knn_query_binary(const uint64_t* query, const uint64_t* images, int32_t n, int32_t words_per_image,
                      int32_t k, int32_t exclude, int32_t* index_out, uint32_t* distance_out) {
  int32_t count = 0;
  for (int32_t j = 0; j < n; ++j) {
    if (j == exclude) continue;
    const uint32_t d = hamming_distance(query, images + static_cast<size_t>(j) * words_per_image, words_per_image);
    if (count == k && !before(d, j, distance_out[k - 1], index_out[k - 1])) continue;
    int32_t pos = count < k ? count++ : k - 1;
    while (pos > 0 && before(d, j, distance_out[pos - 1], index_out[pos - 1])) {
      distance_out[pos] = distance_out[pos - 1];
      index_out[pos] = index_out[pos - 1];
      --pos;
    }
    distance_out[pos] = d;
    index_out[pos] = j;
  }
}

bool project_out_of_sample(const uint64_t* query, const uint64_t* images, int32_t n, int32_t words_per_image,
                           const Eigen::MatrixXd& kernel_weights, int32_t k, double reg, Eigen::VectorXd& y_out) {
  std::array<int32_t, kMaxK> index{};
  std::array<double, kMaxK> w{};
  if (!image_weights(query, images, n, words_per_image, k, reg, index, w)) return false;
  Eigen::VectorXd y = Eigen::VectorXd::Zero(kernel_weights.cols());
  for (int32_t j = 0; j < k; ++j) y += w[static_cast<size_t>(j)] * kernel_weights.row(index[static_cast<size_t>(j)]).transpose();
  y_out = y;
  return true;
}

bool pose_from_manifold(const Eigen::VectorXd& y, const Eigen::MatrixXd& manifold, const Eigen::MatrixXd& poses,
                        int32_t k_out, double reg, Eigen::VectorXd& pose_out) {
  const int32_t n = static_cast<int32_t>(manifold.rows());
  if (k_out < 1 || k_out > kMaxKOut || k_out > n || k_out > kMaxK) return false;
  std::array<int32_t, kMaxKOut> index{};
  std::array<double, kMaxKOut> dist{};
  int32_t count = 0;
  for (int32_t j = 0; j < n; ++j) {
    const double d = (manifold.row(j).transpose() - y).squaredNorm();
    if (count == k_out && !(d < dist[static_cast<size_t>(k_out - 1)])) continue;
    int32_t pos = count < k_out ? count++ : k_out - 1;
    while (pos > 0 && d < dist[static_cast<size_t>(pos - 1)]) {
      dist[static_cast<size_t>(pos)] = dist[static_cast<size_t>(pos - 1)];
      index[static_cast<size_t>(pos)] = index[static_cast<size_t>(pos - 1)];
      --pos;
    }
    dist[static_cast<size_t>(pos)] = d;
    index[static_cast<size_t>(pos)] = j;
  }
  std::array<double, kMaxK * kMaxK> gram{};
  for (int32_t a = 0; a < k_out; ++a)
    for (int32_t b = a; b < k_out; ++b) {
      const double g = (manifold.row(index[static_cast<size_t>(a)]).transpose() - y)
                           .dot(manifold.row(index[static_cast<size_t>(b)]).transpose() - y);
      gram[static_cast<size_t>(a * k_out + b)] = g;
      gram[static_cast<size_t>(b * k_out + a)] = g;
    }
  std::array<double, kMaxK> w{};
  if (!reconstruction_weights<double>(gram.data(), k_out, reg, w.data())) return false;
  Eigen::VectorXd pose = Eigen::VectorXd::Zero(poses.cols());
  for (int32_t j = 0; j < k_out; ++j) pose += w[static_cast<size_t>(j)] * poses.row(index[static_cast<size_t>(j)]).transpose();
  pose_out = pose;
  return true;
}

bool pose_from_image_neighbours(const uint64_t* query, const uint64_t* images, int32_t n, int32_t words_per_image,
                                const Eigen::MatrixXd& poses, int32_t k, double reg, Eigen::VectorXd& pose_out) {
  std::array<int32_t, kMaxK> index{};
  std::array<double, kMaxK> w{};
  if (!image_weights(query, images, n, words_per_image, k, reg, index, w)) return false;
  Eigen::VectorXd pose = Eigen::VectorXd::Zero(poses.cols());
  for (int32_t j = 0; j < k; ++j) pose += w[static_cast<size_t>(j)] * poses.row(index[static_cast<size_t>(j)]).transpose();
  pose_out = pose;
  return true;
}

}  // namespace mocap::offline
