// Reconstruction weights of LLE (Saul & Roweis; scikit-learn's barycenter_weights), DESIGN §4.3.
// One implementation for the trainer (double) and the runtime (float): what is trained is what ships.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Cholesky>

#include "mocap/capacity.h"

namespace mocap {

/// Solves (G + reg·trace(G)·I) w = 1 and normalises w to sum 1.
/// `gram` is the k×k local Gram matrix G_jl = (x − a_j)·(x − a_l), row-major, k ≤ kMaxK.
/// Returns false (and leaves `w_out` untouched) when k is out of range, the data are not finite,
/// or the regularised system is singular. Never allocates.
template <typename Scalar>
[[nodiscard]] bool reconstruction_weights(const Scalar* gram, int32_t k, Scalar reg, Scalar* w_out) {
  using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor, kMaxK, kMaxK>;
  using Vec = Eigen::Matrix<Scalar, Eigen::Dynamic, 1, 0, kMaxK, 1>;
  if (k < 1 || k > kMaxK) return false;
  Mat g(k, k);
  Scalar trace = 0;
  for (int32_t i = 0; i < k; ++i)
    for (int32_t j = 0; j < k; ++j) g(i, j) = gram[i * k + j];
  for (int32_t i = 0; i < k; ++i) trace += g(i, i);
  if (!std::isfinite(static_cast<double>(trace))) return false;
  // scikit-learn regularises by reg·trace, and by reg alone when the trace is zero (duplicates).
  const Scalar r = trace > Scalar(0) ? reg * trace : reg;
  for (int32_t i = 0; i < k; ++i) g(i, i) += r;
  Eigen::LDLT<Mat> ldlt(g);
  if (ldlt.info() != Eigen::Success) return false;
  Vec w = ldlt.solve(Vec::Ones(k));
  const Scalar sum = w.sum();
  if (!std::isfinite(static_cast<double>(sum)) || std::abs(static_cast<double>(sum)) < 1e-30) return false;
  for (int32_t i = 0; i < k; ++i) w_out[i] = w(i) / sum;
  return true;
}

/// The local Gram matrix from Hamming distances alone (DESIGN §4.2): for binary vectors
/// (x − a)·(x − b) = (H(x,a) + H(x,b) − H(a,b)) / 2. `h_query[j]` = H(x, a_j); `h_pair(j, l)` = H(a_j, a_l).
template <typename Scalar, typename PairDistance>
void hamming_gram(const uint32_t* h_query, int32_t k, PairDistance&& h_pair, Scalar* gram_out) {
  for (int32_t j = 0; j < k; ++j) {
    gram_out[j * k + j] = static_cast<Scalar>(h_query[j]);
    for (int32_t l = j + 1; l < k; ++l) {
      const Scalar v = (static_cast<Scalar>(h_query[j]) + static_cast<Scalar>(h_query[l]) -
                        static_cast<Scalar>(h_pair(j, l))) / Scalar(2);
      gram_out[j * k + l] = v;
      gram_out[l * k + j] = v;
    }
  }
}

}  // namespace mocap
