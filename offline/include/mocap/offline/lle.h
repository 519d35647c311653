// The LLE matrices (DESIGN §4.3–4.4): reconstruction weights W of every point from its k-NN graph
// (firmware/include/mocap/weights.h, the same code the runtime runs), and M = (I − W)^T (I − W).
#pragma once

#include <cstdint>

#include <Eigen/SparseCore>

#include "mocap/offline/knn_graph.h"

namespace mocap::offline {

using SparseMatrix = Eigen::SparseMatrix<double>;

/// W (n×n, row i holds the k weights of point i on its neighbours, each row sums to 1) for packed
/// binary images; the local Gram matrices come from Hamming distances alone (hamming_gram).
/// Throws mocap::sim::Error naming the point when its regularised Gram system is singular.
SparseMatrix reconstruction_weight_matrix_binary(const uint64_t* images, int32_t words_per_image,
                                                 const KnnGraph& graph, double reg);

/// W for continuous points (n × dim, row-major): G_jl = (x − a_j)·(x − a_l), as scikit-learn's
/// barycenter_weights.
SparseMatrix reconstruction_weight_matrix(const double* points, int32_t dim, const KnnGraph& graph, double reg);

/// M = (I − W)^T (I − W), symmetrised exactly (so M == M^T bit for bit). M·1 = 0 up to rounding
/// because every row of W sums to 1.
SparseMatrix lle_matrix(const SparseMatrix& weights);

}  // namespace mocap::offline
