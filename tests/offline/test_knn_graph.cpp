#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "mocap/offline/knn_graph.h"
#include "mocap/popcount.h"
#include "mocap/sim/error.h"

using namespace mocap::offline;

TEST_SUITE("offline.knn_graph") {
  TEST_CASE("the binary k-NN graph equals a brute-force sort with ties broken by index, for any thread count") {
    // Given few-bit random images, so that many distances tie
    const int32_t n = 300, words = 2, k = 7;
    std::mt19937_64 rng(3);
    std::vector<uint64_t> images(n * words);
    for (auto& w : images) w = rng() & rng() & rng();
    // When the graph is built with one and with two threads
    const KnnGraph one = knn_graph_binary(images.data(), n, words, k, 1);
    const KnnGraph two = knn_graph_binary(images.data(), n, words, k, 2);
    // Then both equal the brute-force (distance, index) order, self excluded
    CHECK(one.index == two.index);
    CHECK(one.distance_sq == two.distance_sq);
    for (int32_t i = 0; i < n; ++i) {
      std::vector<std::pair<uint32_t, int32_t>> all;
      for (int32_t j = 0; j < n; ++j)
        if (j != i) all.emplace_back(mocap::hamming(&images[i * words], &images[j * words], words), j);
      std::sort(all.begin(), all.end());
      for (int32_t l = 0; l < k; ++l) {
        REQUIRE(one.neighbours(i)[l] == all[l].second);
        REQUIRE(one.distances_sq(i)[l] == static_cast<double>(all[l].first));
      }
    }
  }

  TEST_CASE("the euclidean k-NN graph excludes self and lists neighbours nearest first") {
    const int32_t n = 200, dim = 4, k = 9;
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<double> p(n * dim);
    for (auto& v : p) v = u(rng);
    const KnnGraph g = knn_graph_euclidean(p.data(), n, dim, k, 2);
    for (int32_t i = 0; i < n; ++i) {
      std::vector<std::pair<double, int32_t>> all;
      for (int32_t j = 0; j < n; ++j) {
        if (j == i) continue;
        double s = 0;
        for (int32_t c = 0; c < dim; ++c) s += (p[i * dim + c] - p[j * dim + c]) * (p[i * dim + c] - p[j * dim + c]);
        all.emplace_back(s, j);
      }
      std::sort(all.begin(), all.end());
      for (int32_t l = 0; l < k; ++l) {
        REQUIRE(g.neighbours(i)[l] == all[l].second);
        // Not bit-exact: FMA contraction (-march=native) may round the sums differently.
        REQUIRE(g.distances_sq(i)[l] == doctest::Approx(all[l].first).epsilon(1e-12));
      }
    }
  }

  TEST_CASE("a disconnected graph is an error that names the components and their sizes") {
    // Given two clusters far apart: 30 points near 0 and 20 near 100
    std::vector<double> p;
    for (int32_t i = 0; i < 30; ++i) p.push_back(0.01 * i);
    for (int32_t i = 0; i < 20; ++i) p.push_back(100.0 + 0.01 * i);
    const KnnGraph g = knn_graph_euclidean(p.data(), 50, 1, 5, 1);
    const Connectivity c = graph_connectivity(g);
    CHECK(c.components == 2);
    CHECK(c.sizes == std::vector<int32_t>{30, 20});
    std::string message;
    try {
      require_connected(g, "pose k-NN graph");
    } catch (const mocap::sim::Error& e) {
      message = e.what();
    }
    CHECK(message.find("pose k-NN graph (n = 50, k = 5) is disconnected: 2 components of sizes 30, 20") == 0);
  }

  TEST_CASE("a connected graph passes the connectivity check") {
    std::vector<double> p;
    for (int32_t i = 0; i < 50; ++i) p.push_back(0.01 * i * i);
    const KnnGraph g = knn_graph_euclidean(p.data(), 50, 1, 3, 1);
    CHECK(graph_connectivity(g).components == 1);
    CHECK_NOTHROW(require_connected(g, "pose k-NN graph"));
  }
}
