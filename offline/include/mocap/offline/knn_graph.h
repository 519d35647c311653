// Exact k-nearest-neighbour graphs for LLE (DESIGN §4.2, §4.4): over packed binary images by
// Hamming distance (= squared Euclidean distance of the 0/1 vectors), and over continuous vectors
// (poses, points in R^d) by squared Euclidean distance. Self is excluded; ties are broken by the
// smaller index, so the graph does not depend on the number of threads.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mocap::offline {

/// Row i lists the k nearest other points of point i, nearest first.
struct KnnGraph {
  int32_t n = 0;
  int32_t k = 0;
  std::vector<int32_t> index;       ///< n×k, row-major
  std::vector<double> distance_sq;  ///< n×k, squared Euclidean distance (Hamming for binary images)

  const int32_t* neighbours(int32_t i) const { return index.data() + static_cast<size_t>(i) * k; }
  const double* distances_sq(int32_t i) const { return distance_sq.data() + static_cast<size_t>(i) * k; }
};

/// `images`: n × words_per_image packed words (DESIGN §4.1), row-major. Requires 1 <= k < n.
/// `threads` = 0 uses every core. `progress` draws a progress line on stderr.
KnnGraph knn_graph_binary(const uint64_t* images, int32_t n, int32_t words_per_image, int32_t k,
                          int32_t threads = 0, bool progress = false);

/// `points`: n × dim doubles, row-major. Requires 1 <= k < n.
KnnGraph knn_graph_euclidean(const double* points, int32_t n, int32_t dim, int32_t k, int32_t threads = 0);

/// Connected components of the symmetrised graph (i ~ j when either lists the other).
struct Connectivity {
  int32_t components = 0;
  std::vector<int32_t> component_of;  ///< n, component id of each point
  std::vector<int32_t> sizes;         ///< size of each component, largest first
};
Connectivity graph_connectivity(const KnnGraph& graph);

/// Throws mocap::sim::Error naming `what` (e.g. "image k-NN graph"), the number of components
/// and their sizes when the graph is disconnected: LLE would then have extra zero eigenvalues.
void require_connected(const KnnGraph& graph, const std::string& what);

/// The `threads` argument resolved: 0 → hardware concurrency (at least 1).
int32_t resolve_threads(int32_t threads);

}  // namespace mocap::offline
