#include "mocap/offline/lle.h"

#include <array>
#include <vector>

#include "mocap/capacity.h"
#include "mocap/popcount.h"
#include "mocap/sim/error.h"
#include "mocap/weights.h"

namespace mocap::offline {
namespace {

void check_k(const KnnGraph& graph) {
  if (graph.k > kMaxK)
    throw sim::Error("LLE weights: k = " + std::to_string(graph.k) + " is above the compiled capacity kMaxK = " +
                     std::to_string(kMaxK));
}

SparseMatrix from_rows(const KnnGraph& graph, const std::vector<double>& w) {
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(w.size());
  for (int32_t i = 0; i < graph.n; ++i)
    for (int32_t l = 0; l < graph.k; ++l)
      triplets.emplace_back(i, graph.neighbours(i)[l], w[static_cast<size_t>(i) * graph.k + l]);
  SparseMatrix m(graph.n, graph.n);
  m.setFromTriplets(triplets.begin(), triplets.end());
  return m;
}

[[noreturn]] void singular(int32_t i) {
  throw sim::Error("LLE weights: the regularised Gram system of point " + std::to_string(i) +
                   " is singular or not finite; raise --reg");
}

}  // namespace

SparseMatrix reconstruction_weight_matrix_binary(const uint64_t* images, int32_t words_per_image,
                                                 const KnnGraph& graph, double reg) {
  check_k(graph);
  const int32_t k = graph.k;
  std::vector<double> w(static_cast<size_t>(graph.n) * k);
  std::array<uint32_t, kMaxK> h{};
  std::array<double, kMaxK * kMaxK> gram{};
  const auto image = [&](int32_t i) { return images + static_cast<size_t>(i) * words_per_image; };
  for (int32_t i = 0; i < graph.n; ++i) {
    const int32_t* nb = graph.neighbours(i);
    for (int32_t l = 0; l < k; ++l) h[static_cast<size_t>(l)] = static_cast<uint32_t>(graph.distances_sq(i)[l]);
    hamming_gram<double>(h.data(), k, [&](int32_t a, int32_t b) { return hamming(image(nb[a]), image(nb[b]), words_per_image); },
                         gram.data());
    if (!reconstruction_weights<double>(gram.data(), k, reg, w.data() + static_cast<size_t>(i) * k)) singular(i);
  }
  return from_rows(graph, w);
}

SparseMatrix reconstruction_weight_matrix(const double* points, int32_t dim, const KnnGraph& graph, double reg) {
  check_k(graph);
  const int32_t k = graph.k;
  std::vector<double> w(static_cast<size_t>(graph.n) * k);
  std::array<double, kMaxK * kMaxK> gram{};
  std::vector<double> c(static_cast<size_t>(k) * dim);
  for (int32_t i = 0; i < graph.n; ++i) {
    const double* x = points + static_cast<size_t>(i) * dim;
    for (int32_t l = 0; l < k; ++l) {
      const double* a = points + static_cast<size_t>(graph.neighbours(i)[l]) * dim;
      for (int32_t q = 0; q < dim; ++q) c[static_cast<size_t>(l) * dim + q] = a[q] - x[q];
    }
    for (int32_t a = 0; a < k; ++a)
      for (int32_t b = a; b < k; ++b) {
        double s = 0;
        for (int32_t q = 0; q < dim; ++q) s += c[static_cast<size_t>(a) * dim + q] * c[static_cast<size_t>(b) * dim + q];
        gram[static_cast<size_t>(a) * k + b] = s;
        gram[static_cast<size_t>(b) * k + a] = s;
      }
    if (!reconstruction_weights<double>(gram.data(), k, reg, w.data() + static_cast<size_t>(i) * k)) singular(i);
  }
  return from_rows(graph, w);
}

SparseMatrix lle_matrix(const SparseMatrix& weights) {
  SparseMatrix identity(weights.rows(), weights.cols());
  identity.setIdentity();
  const SparseMatrix a = identity - weights;
  SparseMatrix m = a.transpose() * a;
  // The sparse product may sum (i,j) and (j,i) in different orders; averaging with the transpose
  // makes the two entries equal exactly, which the LDLT and the symmetric eigensolver assume.
  SparseMatrix t = m.transpose();
  m = (m + t) * 0.5;
  m.prune(0.0);
  return m;
}

}  // namespace mocap::offline
