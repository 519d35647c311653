// mocap-peer-export: the C++ half of the scikit-learn peer check (offline/peer/sklearn_peer.py).
// Makes a synthetic arm set (until rendered sets are exported by mocap-train), runs our image k-NN
// and image LLE (timed, the figure compared with sklearn's fit time) and our plain pose LLE, and
// writes inputs and results as .npy plus a JSON summary into --out.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "mocap/capacity.h"
#include "mocap/offline/eigensolver.h"
#include "mocap/offline/knn_graph.h"
#include "mocap/offline/lle.h"
#include "mocap/offline/npy.h"
#include "mocap/offline/synthetic.h"
#include "mocap/sim/error.h"

using namespace mocap::offline;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void write_matrix(const std::string& path, const Eigen::MatrixXd& m) {
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = m;
  write_npy(path, NpyType::kFloat64, r.data(), r.rows(), r.cols());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Export synthetic images, poses and our k-NN/LLE results for the scikit-learn peer check"};
  int32_t n = 300, cameras = 2, k = 12, dim = 3, threads = 0;
  uint64_t seed = 1;
  double reg = 1e-3;
  std::string out;
  app.add_option("--n", n, "training samples")->check(CLI::Range(20, mocap::kMaxN));
  app.add_option("--cameras", cameras, "cameras m")->check(CLI::Range(1, mocap::kMaxCameras));
  app.add_option("--k", k, "neighbours (images and poses)")->check(CLI::Range(2, mocap::kMaxK));
  app.add_option("--dim", dim, "embedding dimension d")->check(CLI::Range(1, mocap::kMaxDim));
  app.add_option("--reg", reg, "reconstruction weight regularisation (times the Gram trace)");
  app.add_option("--seed", seed, "random seed of the synthetic set");
  app.add_option("--threads", threads, "threads (0 = every core)");
  app.add_option("--out", out, "output directory (must exist)")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    const SyntheticArmSet set = make_synthetic_arm_set(n, cameras, seed);
    const int32_t bits = cameras * mocap::kTileBits;
    std::vector<uint8_t> unpacked(static_cast<size_t>(n) * bits);
    for (int32_t i = 0; i < n; ++i)
      for (int32_t b = 0; b < bits; ++b)
        unpacked[static_cast<size_t>(i) * bits + b] =
            static_cast<uint8_t>((set.images[static_cast<size_t>(i) * set.words_per_image + b / 64] >> (b % 64)) & 1u);
    write_npy(out + "/images.npy", NpyType::kUint8, unpacked.data(), n, bits);
    write_npy(out + "/poses.npy", NpyType::kFloat64, set.poses.data(), n, kSyntheticPoseDim);

    // Image LLE, timed stage by stage: what LocallyLinearEmbedding.fit does on the same images.
    auto t0 = std::chrono::steady_clock::now();
    const auto t_all = t0;
    const KnnGraph image_graph = knn_graph_binary(set.images.data(), n, set.words_per_image, k, threads);
    const double image_knn_s = seconds_since(t0);
    require_connected(image_graph, "image k-NN graph");
    t0 = std::chrono::steady_clock::now();
    const SparseMatrix m_image =
        lle_matrix(reconstruction_weight_matrix_binary(set.images.data(), set.words_per_image, image_graph, reg));
    const double image_weights_s = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    const Spectrum image = smallest_eigenvectors(m_image, EigenSolverOptions{dim});
    const double image_eigen_s = seconds_since(t0);
    const double image_total_s = seconds_since(t_all);
    write_npy(out + "/image_knn_distance.npy", image_graph.distance_sq, n, k);
    write_matrix(out + "/image_values.npy", image.values);
    write_matrix(out + "/image_vectors.npy", image.vectors);

    // Plain pose LLE (continuous data, no ties): compared with sklearn's dense solver.
    const KnnGraph pose_graph = knn_graph_euclidean(set.poses.data(), n, kSyntheticPoseDim, k, threads);
    require_connected(pose_graph, "pose k-NN graph");
    const SparseMatrix w_pose = reconstruction_weight_matrix(set.poses.data(), kSyntheticPoseDim, pose_graph, reg);
    const Spectrum pose = smallest_eigenvectors(lle_matrix(w_pose), EigenSolverOptions{dim});
    write_npy(out + "/pose_knn_index.npy", NpyType::kInt32, pose_graph.index.data(), n, k);
    write_matrix(out + "/pose_weights.npy", Eigen::MatrixXd(w_pose));
    write_matrix(out + "/pose_values.npy", pose.values);
    write_matrix(out + "/pose_vectors.npy", pose.vectors);

    std::ofstream json(out + "/ours.json");
    json << "{\"n\": " << n << ", \"cameras\": " << cameras << ", \"bits\": " << bits << ", \"k\": " << k
         << ", \"dim\": " << dim << ", \"reg\": " << reg << ", \"seed\": " << seed
         << ", \"image_knn_s\": " << image_knn_s << ", \"image_weights_s\": " << image_weights_s
         << ", \"image_eigen_s\": " << image_eigen_s << ", \"image_total_s\": " << image_total_s
         << ", \"image_eigen_shift\": " << image.shift << ", \"image_eigen_operations\": " << image.operations
         << ", \"image_next_value\": " << image.next_value << ", \"pose_next_value\": " << pose.next_value << "}\n";
    if (!json) throw mocap::sim::error_at(out + "/ours.json", 0, "write failed");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap-peer-export: %s\n", e.what());
    return 1;
  }
  return 0;
}
