#include "mocap/offline/resolve.h"

#include <algorithm>
#include <vector>

#include <Eigen/QR>

#include "mocap/knn.h"
#include "mocap/popcount.h"
#include "mocap/sim/error.h"

namespace mocap::offline {

Eigen::VectorXd resolve_embedding(const LleProblem& problem, const TrainedManifold& trained, const uint64_t* query,
                                  const EigenSolverOptions& eigen) {
  const int32_t n = problem.n, k = problem.k;
  const size_t words = static_cast<size_t>(problem.words_per_image);
  std::vector<uint64_t> images(static_cast<size_t>(n + 1) * words);
  std::copy_n(problem.images, static_cast<size_t>(n) * words, images.begin());
  std::copy_n(query, words, images.begin() + static_cast<ptrdiff_t>(static_cast<size_t>(n) * words));

  // The (n+1)-point graph: the query's own k nearest training images, and the query entering the
  // lists of the training points it is closer to than their k-th neighbour (index n loses ties).
  KnnGraph graph;
  graph.n = n + 1;
  graph.k = k;
  graph.index = trained.image_graph.index;
  graph.distance_sq = trained.image_graph.distance_sq;
  std::vector<HammingNeighbour> query_nn(static_cast<size_t>(k));
  if (knn_hamming(query, problem.images, n, problem.words_per_image, k, -1, query_nn.data()) < k)
    throw sim::Error("resolve_embedding: fewer than k training images");
  for (int32_t i = 0; i < n; ++i) {
    const double d = hamming(query, problem.images + static_cast<size_t>(i) * words, problem.words_per_image);
    int32_t* nb = graph.index.data() + static_cast<size_t>(i) * k;
    double* nd = graph.distance_sq.data() + static_cast<size_t>(i) * k;
    if (!(d < nd[k - 1])) continue;
    int32_t pos = k - 1;
    while (pos > 0 && d < nd[pos - 1]) {
      nb[pos] = nb[pos - 1];
      nd[pos] = nd[pos - 1];
      --pos;
    }
    nb[pos] = n;
    nd[pos] = d;
  }
  for (int32_t l = 0; l < k; ++l) {
    graph.index.push_back(query_nn[static_cast<size_t>(l)].index);
    graph.distance_sq.push_back(query_nn[static_cast<size_t>(l)].distance);
  }
  const SparseMatrix m_image = lle_matrix(reconstruction_weight_matrix_binary(images.data(), problem.words_per_image,
                                                                              graph, problem.reg));
  SparseMatrix m_pose(n + 1, n + 1);
  {
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(static_cast<size_t>(trained.m_pose.nonZeros()));
    for (Eigen::Index c = 0; c < trained.m_pose.outerSize(); ++c)
      for (SparseMatrix::InnerIterator it(trained.m_pose, c); it; ++it)
        triplets.emplace_back(it.row(), it.col(), it.value());
    m_pose.setFromTriplets(triplets.begin(), triplets.end());
  }
  EigenSolverOptions options = eigen;
  options.dim = static_cast<int32_t>(trained.kernel_weights.cols());
  const Spectrum s = smallest_eigenvectors(
      aligned_matrix(m_image, trained.scale_image, m_pose, trained.scale_pose, trained.mu), options);

  // Least-squares affine map [Y'_train 1] · B ≈ K, applied to the query's row.
  const Eigen::Index d = s.vectors.cols();
  Eigen::MatrixXd a(n, d + 1);
  a.leftCols(d) = s.vectors.topRows(n);
  a.col(d).setOnes();
  const Eigen::MatrixXd b = a.colPivHouseholderQr().solve(trained.kernel_weights);
  Eigen::RowVectorXd q(d + 1);
  q.head(d) = s.vectors.row(n);
  q(d) = 1.0;
  return (q * b).transpose();
}

}  // namespace mocap::offline
