#include "mocap/offline/knn_graph.h"

#include <algorithm>
#include <atomic>
#include <numeric>
#include <thread>

#include "mocap/offline/progress.h"
#include "mocap/popcount.h"
#include "mocap/sim/error.h"

namespace mocap::offline {
namespace {

// The k best (distance, index) pairs seen so far for one row, sorted; lexicographic order makes
// the result independent of the order in which candidates arrive.
struct TopK {
  double* dist;
  int32_t* idx;
  int32_t count;
  int32_t k;

  void offer(double d, int32_t j) {
    if (count == k && !(d < dist[k - 1] || (d == dist[k - 1] && j < idx[k - 1]))) return;
    int32_t pos = count < k ? count++ : k - 1;
    while (pos > 0 && (d < dist[pos - 1] || (d == dist[pos - 1] && j < idx[pos - 1]))) {
      dist[pos] = dist[pos - 1];
      idx[pos] = idx[pos - 1];
      --pos;
    }
    dist[pos] = d;
    idx[pos] = j;
  }
};

// Each unordered pair is measured once: the block pairs (bi <= bj) are dealt to the threads, each
// thread keeps its own k best for every row, and the per-thread lists are merged at the end.
template <typename Distance>
KnnGraph symmetric_knn(int32_t n, int32_t k, int32_t threads, bool progress, const Distance& distance) {
  if (k < 1 || k >= n)
    throw sim::Error("k-NN graph: k = " + std::to_string(k) + " must be in [1, n - 1] with n = " + std::to_string(n));
  threads = resolve_threads(threads);
  constexpr int32_t kBlock = 64;
  const int32_t blocks = (n + kBlock - 1) / kBlock;
  const int64_t pairs = static_cast<int64_t>(blocks) * (blocks + 1) / 2;
  std::vector<std::vector<double>> dist(static_cast<size_t>(threads), std::vector<double>(static_cast<size_t>(n) * k));
  std::vector<std::vector<int32_t>> idx(static_cast<size_t>(threads), std::vector<int32_t>(static_cast<size_t>(n) * k));
  std::vector<std::vector<int32_t>> count(static_cast<size_t>(threads), std::vector<int32_t>(static_cast<size_t>(n), 0));
  Progress bar("k-NN graph", pairs, progress);
  std::atomic<int64_t> next_pair{0};

  const auto worker = [&](int32_t t) {
    double* d_t = dist[static_cast<size_t>(t)].data();
    int32_t* i_t = idx[static_cast<size_t>(t)].data();
    int32_t* c_t = count[static_cast<size_t>(t)].data();
    const auto row = [&](int32_t i) { return TopK{d_t + static_cast<size_t>(i) * k, i_t + static_cast<size_t>(i) * k, c_t[i], k}; };
    for (int64_t p = next_pair.fetch_add(1); p < pairs; p = next_pair.fetch_add(1)) {
      // Unrank p into (bi, bj) with bi <= bj, row-major over the upper triangle of blocks.
      int32_t bi = 0;
      int64_t rest = p;
      while (rest >= blocks - bi) rest -= blocks - bi++;
      const int32_t bj = bi + static_cast<int32_t>(rest);
      const int32_t i_end = std::min(n, (bi + 1) * kBlock), j_end = std::min(n, (bj + 1) * kBlock);
      for (int32_t i = bi * kBlock; i < i_end; ++i) {
        TopK ti = row(i);
        for (int32_t j = bi == bj ? i + 1 : bj * kBlock; j < j_end; ++j) {
          const double d = distance(i, j);
          ti.offer(d, j);
          TopK tj = row(j);
          tj.offer(d, i);
          c_t[j] = tj.count;
        }
        c_t[i] = ti.count;
      }
      bar.advance();
    }
  };
  std::vector<std::thread> pool;
  for (int32_t t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& th : pool) th.join();
  bar.finish();

  KnnGraph graph;
  graph.n = n;
  graph.k = k;
  graph.index.resize(static_cast<size_t>(n) * k);
  graph.distance_sq.resize(static_cast<size_t>(n) * k);
  for (int32_t i = 0; i < n; ++i) {
    TopK merged{graph.distance_sq.data() + static_cast<size_t>(i) * k, graph.index.data() + static_cast<size_t>(i) * k, 0, k};
    for (int32_t t = 0; t < threads; ++t)
      for (int32_t l = 0; l < count[static_cast<size_t>(t)][static_cast<size_t>(i)]; ++l)
        merged.offer(dist[static_cast<size_t>(t)][static_cast<size_t>(i) * k + l], idx[static_cast<size_t>(t)][static_cast<size_t>(i) * k + l]);
  }
  return graph;
}

int32_t find_root(std::vector<int32_t>& parent, int32_t i) {
  while (parent[static_cast<size_t>(i)] != i) {
    parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
    i = parent[static_cast<size_t>(i)];
  }
  return i;
}

}  // namespace

int32_t resolve_threads(int32_t threads) {
  if (threads > 0) return threads;
  return std::max(1, static_cast<int32_t>(std::thread::hardware_concurrency()));
}

KnnGraph knn_graph_binary(const uint64_t* images, int32_t n, int32_t words_per_image, int32_t k,
                          int32_t threads, bool progress) {
  if (words_per_image < 1) throw sim::Error("k-NN graph: words_per_image must be >= 1");
  const size_t stride = static_cast<size_t>(words_per_image);
  return symmetric_knn(n, k, threads, progress, [&](int32_t i, int32_t j) {
    return static_cast<double>(hamming(images + stride * static_cast<size_t>(i),
                                             images + stride * static_cast<size_t>(j), words_per_image));
  });
}

KnnGraph knn_graph_euclidean(const double* points, int32_t n, int32_t dim, int32_t k, int32_t threads) {
  if (dim < 1) throw sim::Error("k-NN graph: dim must be >= 1");
  const size_t stride = static_cast<size_t>(dim);
  return symmetric_knn(n, k, threads, false, [&](int32_t i, int32_t j) {
    const double* a = points + stride * static_cast<size_t>(i);
    const double* b = points + stride * static_cast<size_t>(j);
    double s = 0;
    for (int32_t c = 0; c < dim; ++c) s += (a[c] - b[c]) * (a[c] - b[c]);
    return s;
  });
}

Connectivity graph_connectivity(const KnnGraph& graph) {
  std::vector<int32_t> parent(static_cast<size_t>(graph.n));
  std::iota(parent.begin(), parent.end(), 0);
  for (int32_t i = 0; i < graph.n; ++i)
    for (int32_t l = 0; l < graph.k; ++l) {
      const int32_t a = find_root(parent, i), b = find_root(parent, graph.neighbours(i)[l]);
      if (a != b) parent[static_cast<size_t>(std::max(a, b))] = std::min(a, b);
    }
  Connectivity c;
  c.component_of.resize(static_cast<size_t>(graph.n));
  std::vector<int32_t> id_of_root(static_cast<size_t>(graph.n), -1);
  for (int32_t i = 0; i < graph.n; ++i) {
    const int32_t r = find_root(parent, i);
    if (id_of_root[static_cast<size_t>(r)] < 0) {
      id_of_root[static_cast<size_t>(r)] = c.components++;
      c.sizes.push_back(0);
    }
    c.component_of[static_cast<size_t>(i)] = id_of_root[static_cast<size_t>(r)];
    ++c.sizes[static_cast<size_t>(id_of_root[static_cast<size_t>(r)])];
  }
  std::sort(c.sizes.begin(), c.sizes.end(), std::greater<int32_t>());
  return c;
}

void require_connected(const KnnGraph& graph, const std::string& what) {
  const Connectivity c = graph_connectivity(graph);
  if (c.components == 1) return;
  std::string sizes;
  for (size_t i = 0; i < c.sizes.size() && i < 8; ++i) sizes += (i ? ", " : "") + std::to_string(c.sizes[i]);
  if (c.sizes.size() > 8) sizes += ", ...";
  throw sim::Error(what + " (n = " + std::to_string(graph.n) + ", k = " + std::to_string(graph.k) +
                   ") is disconnected: " + std::to_string(c.components) + " components of sizes " + sizes +
                   "; raise k or sample the poses more densely");
}

}  // namespace mocap::offline
