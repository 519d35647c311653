#include <doctest/doctest.h>

#include <random>
#include <vector>

#include <Eigen/Eigenvalues>

#include "mocap/capacity.h"
#include "mocap/offline/lle.h"
#include "mocap/offline/synthetic.h"

using namespace mocap::offline;

namespace {

std::vector<double> random_plane_points(int32_t n, uint64_t seed) {
  // Points on the plane z = 0.3x − 0.2y + 1 in R^3.
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> p;
  for (int32_t i = 0; i < n; ++i) {
    const double x = u(rng), y = u(rng);
    p.insert(p.end(), {x, y, 0.3 * x - 0.2 * y + 1.0});
  }
  return p;
}

}  // namespace

TEST_SUITE("offline.lle") {
  TEST_CASE("barycentric weights sum to one and reconstruct each point from its neighbours") {
    // Given points on a plane (each lies in the affine hull of its neighbours) and a tiny reg
    const int32_t n = 200, k = 8;
    const std::vector<double> p = random_plane_points(n, 11);
    const KnnGraph g = knn_graph_euclidean(p.data(), n, 3, k, 1);
    const SparseMatrix w = reconstruction_weight_matrix(p.data(), 3, g, 1e-9);
    // Then every row sums to 1 and Σ w_j a_j reproduces x
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> x(p.data(), n, 3);
    const Eigen::MatrixXd rec = w * x;
    for (int32_t i = 0; i < n; ++i) {
      CHECK(w.row(i).sum() == doctest::Approx(1.0).epsilon(1e-12));
      CHECK((rec.row(i) - x.row(i)).norm() < 1e-6);
    }
  }

  TEST_CASE("weights from Hamming distances equal weights from the explicit 0/1 vectors") {
    // Given synthetic packed images and the same images unpacked to 0/1 doubles
    const SyntheticArmSet set = make_synthetic_arm_set(150, 2, 4);
    const int32_t bits = 2 * mocap::kTileBits;
    std::vector<double> dense(static_cast<size_t>(set.n) * bits);
    for (int32_t i = 0; i < set.n; ++i)
      for (int32_t b = 0; b < bits; ++b)
        dense[static_cast<size_t>(i) * bits + b] = (set.images[static_cast<size_t>(i) * set.words_per_image + b / 64] >> (b % 64)) & 1u;
    const KnnGraph g = knn_graph_binary(set.images.data(), set.n, set.words_per_image, 10, 2);
    // When the weights are computed both ways on one graph
    const SparseMatrix wb = reconstruction_weight_matrix_binary(set.images.data(), set.words_per_image, g, 1e-3);
    const SparseMatrix wd = reconstruction_weight_matrix(dense.data(), bits, g, 1e-3);
    // Then they agree to rounding
    CHECK((Eigen::MatrixXd(wb) - Eigen::MatrixXd(wd)).cwiseAbs().maxCoeff() < 1e-9);
  }

  TEST_CASE("M is exactly symmetric, positive semi-definite and has the constant vector in its null space") {
    const SyntheticArmSet set = make_synthetic_arm_set(300, 2, 9);
    const KnnGraph g = knn_graph_binary(set.images.data(), set.n, set.words_per_image, 12, 2);
    const SparseMatrix m = lle_matrix(reconstruction_weight_matrix_binary(set.images.data(), set.words_per_image, g, 1e-3));
    const Eigen::MatrixXd dense(m);
    CHECK((dense - dense.transpose()).cwiseAbs().maxCoeff() == 0.0);
    const double scale = dense.cwiseAbs().rowwise().sum().maxCoeff();
    CHECK((dense * Eigen::VectorXd::Ones(set.n)).cwiseAbs().maxCoeff() < 1e-12 * scale);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(dense, Eigen::EigenvaluesOnly);
    CHECK(es.eigenvalues()(0) > -1e-13 * scale);
    CHECK(es.eigenvalues()(1) > 0.0);
  }
}
