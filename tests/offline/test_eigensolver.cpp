#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "mocap/offline/eigensolver.h"
#include "mocap/offline/synthetic.h"
#include "mocap/sim/error.h"

using namespace mocap::offline;

namespace {

// Largest principal angle (radians) between the column spaces of two orthonormal bases.
double largest_principal_angle(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a.transpose() * b);
  return std::acos(std::min(1.0, svd.singularValues().minCoeff()));
}

SparseMatrix image_lle_matrix(int32_t n, int32_t cameras, uint64_t seed) {
  const SyntheticArmSet set = make_synthetic_arm_set(n, cameras, seed);
  const KnnGraph g = knn_graph_binary(set.images.data(), set.n, set.words_per_image, 12, 2);
  require_connected(g, "image k-NN graph");
  return lle_matrix(reconstruction_weight_matrix_binary(set.images.data(), set.words_per_image, g, 1e-3));
}

SparseMatrix pose_lle_matrix(int32_t n, uint64_t seed) {
  const SyntheticArmSet set = make_synthetic_arm_set(n, 1, seed);
  const KnnGraph g = knn_graph_euclidean(set.poses.data(), set.n, kSyntheticPoseDim, 12, 2);
  return lle_matrix(reconstruction_weight_matrix(set.poses.data(), kSyntheticPoseDim, g, 1e-3));
}

// The reference is Eigen's dense SelfAdjointEigenSolver in long double: in double its own absolute
// error (~eps·||M|| ≈ 3e-16 here) is already 1e-8 of the smallest eigenvalue (3e-8), so a double
// dense reference cannot check 1e-8 relative; measured at n = 500 (pose matrix), the double dense
// solver was off by 1.1e-8 relative, the sparse solver by 2e-9.
void check_against_dense(const SparseMatrix& m, int32_t dim, double eigenvalue_rel, double angle_rad) {
  const Spectrum sparse = smallest_eigenvectors(m, EigenSolverOptions{dim});
  using LongMatrix = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  const LongMatrix dense_m = Eigen::MatrixXd(m).cast<long double>();
  const Eigen::SelfAdjointEigenSolver<LongMatrix> dense(dense_m);
  REQUIRE(dense.info() == Eigen::Success);
  for (int32_t i = 0; i < dim; ++i) {
    const double reference = static_cast<double>(dense.eigenvalues()(i + 1));  // (0) is the constant one
    INFO("eigenvalue " << i << ": sparse " << sparse.values(i) << ", dense (long double) " << reference);
    CHECK(std::abs(sparse.values(i) - reference) <= eigenvalue_rel * reference);
  }
  const Eigen::MatrixXd reference_vectors = dense.eigenvectors().middleCols(1, dim).cast<double>();
  const double angle = largest_principal_angle(sparse.vectors, reference_vectors);
  INFO("largest principal angle " << angle << " rad, eigengap "
                                  << static_cast<double>(dense.eigenvalues()(dim + 1) / dense.eigenvalues()(dim)));
  CHECK(angle < angle_rad);
  CHECK(std::abs(sparse.vectors.colwise().sum().maxCoeff()) < 1e-8);
}

}  // namespace

TEST_SUITE("offline.eigensolver") {
  TEST_CASE("shift-invert eigenpairs of a pose LLE matrix match a dense solver at n = 500") {
    check_against_dense(pose_lle_matrix(500, 21), 3, 1e-8, 1e-6);
  }

  TEST_CASE("shift-invert eigenpairs of an image LLE matrix match a dense solver at n = 500") {
    check_against_dense(image_lle_matrix(500, 2, 22), 3, 1e-8, 1e-6);
  }

  TEST_CASE("a positive shift is refused") {
    CHECK_THROWS_AS((void)smallest_eigenvectors(pose_lle_matrix(100, 1), EigenSolverOptions{3, 1e-3}), mocap::sim::Error);
  }

  TEST_CASE("LLE of a helix gives a 1-D embedding monotone in the helix parameter") {
    // Given points on an open helix in R^3 at random parameters t
    const int32_t n = 400;
    std::mt19937_64 rng(8);
    std::uniform_real_distribution<double> u(0.0, 3.0 * 3.14159265358979);
    std::vector<double> t(n), p;
    for (int32_t i = 0; i < n; ++i) {
      t[i] = u(rng);
      p.insert(p.end(), {std::cos(t[i]), std::sin(t[i]), 0.3 * t[i]});
    }
    const KnnGraph g = knn_graph_euclidean(p.data(), n, 3, 8, 1);
    const SparseMatrix m = lle_matrix(reconstruction_weight_matrix(p.data(), 3, g, 1e-3));
    // When embedded in 1-D
    const Spectrum s = smallest_eigenvectors(m, EigenSolverOptions{1});
    // Then sorting by t sorts the embedding (one way or the other)
    std::vector<int32_t> order(n);
    for (int32_t i = 0; i < n; ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return t[a] < t[b]; });
    int32_t up = 0, down = 0;
    for (int32_t i = 1; i < n; ++i) (s.vectors(order[i], 0) > s.vectors(order[i - 1], 0) ? up : down)++;
    CHECK(std::max(up, down) == n - 1);
  }
}
