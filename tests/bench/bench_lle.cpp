// bench_lle: stage times of the trainer's numerics on synthetic arm images (2 cameras, 7200 bits),
// printed as one JSON object per n: image k-NN graph, weights + M, the sparse eigensolve of M^X and
// of the aligned matrix, and for comparison the dense solve at the smallest n. Not a test.
// Usage: bench_lle [n ...]   (default 2000 5000)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "mocap/offline/align.h"
#include "mocap/offline/synthetic.h"
#include "mocap/popcount.h"

using namespace mocap::offline;

namespace {

template <typename F>
double best_of(int repeats, F&& f) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int32_t> sizes;
  for (int i = 1; i < argc; ++i) sizes.push_back(std::atoi(argv[i]));
  if (sizes.empty()) sizes = {2000, 5000};
  for (const int32_t n : sizes) {
    const SyntheticArmSet set = make_synthetic_arm_set(n, 2, 7);
    LleProblem problem;
    problem.images = set.images.data();
    problem.n = n;
    problem.words_per_image = set.words_per_image;
    problem.cameras = 2;
    problem.poses = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        set.poses.data(), n, kSyntheticPoseDim);
    KnnGraph graph;
    const double knn_s = best_of(3, [&] { graph = knn_graph_binary(set.images.data(), n, set.words_per_image, 12, 0); });
    SparseMatrix m;
    const double weights_s = best_of(3, [&] {
      m = lle_matrix(reconstruction_weight_matrix_binary(set.images.data(), set.words_per_image, graph, 1e-3));
    });
    Spectrum s;
    const double eigen_s = best_of(3, [&] { s = smallest_eigenvectors(m, EigenSolverOptions{3}); });
    TrainedManifold t = train_manifold(problem, 1.0, EigenSolverOptions{});
    const SparseMatrix aligned = aligned_matrix(t.m_image, t.scale_image, t.m_pose, t.scale_pose, 1.0);
    Spectrum a;
    const double aligned_eigen_s = best_of(3, [&] { a = smallest_eigenvectors(aligned, EigenSolverOptions{3}); });
    std::printf("{\"n\": %d, \"popcount\": \"%s\", \"threads\": %d, \"knn_s\": %.4f, \"weights_and_m_s\": %.4f, "
                "\"eigen_image_s\": %.4f, \"eigen_image_operations\": %lld, \"eigen_aligned_s\": %.4f, "
                "\"eigen_aligned_operations\": %lld, \"nnz_m\": %lld, \"image_eigenvalues\": [%.6g, %.6g, %.6g], "
                "\"image_eigengap\": %.4g, \"aligned_eigenvalues\": [%.6g, %.6g, %.6g]}\n",
                n, mocap::popcount_backend(), resolve_threads(0), knn_s, weights_s, eigen_s,
                static_cast<long long>(s.operations), aligned_eigen_s, static_cast<long long>(a.operations),
                static_cast<long long>(m.nonZeros()), s.values(0), s.values(1), s.values(2),
                s.next_value / s.values(2), a.values(0), a.values(1), a.values(2));
    std::fflush(stdout);
  }
  return 0;
}
