// mocap-eval: renders a test pose set with the rig the blob was trained for (unless --rig is given)
// and estimates it through the firmware Estimator (oos, image-knn) or the equation-7 re-solve, then
// reports mean / p95 / max error (degrees) per method, as text and optionally as JSON.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "mocap/blob.h"
#include "mocap/offline/evaluate.h"
#include "mocap/sim/error.h"

using namespace mocap;
using namespace mocap::offline;

namespace {

// The cameras stored in the blob, as a simulator rig.
sim::Rig rig_from_blob(const BlobView& blob, const std::string& path) {
  sim::Rig rig;
  rig.source_path = path;
  for (int32_t c = 0; c < blob.model.m; ++c) {
    const BlobCamera& b = blob.cameras[c];
    sim::Camera cam;
    cam.name = b.name;
    cam.width_px = static_cast<int32_t>(b.width_px);
    cam.height_px = static_cast<int32_t>(b.height_px);
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) cam.intrinsics(r, col) = b.matrix[r * 3 + col];
    for (int i = 0; i < 5; ++i) cam.distortion[static_cast<size_t>(i)] = b.distortions[i];
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 4; ++col) t(r, col) = b.camera_from_world[r * 4 + col];
    cam.camera_from_world = Eigen::Isometry3d(t);
    rig.cameras.push_back(cam);
  }
  return rig;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mocap-eval: estimate a rendered test set with a trained blob and report the pose error"};
  std::string blob_path, test_spec, rig_path, body_path = sim::default_body_path(), json_path;
  std::vector<std::string> methods{"oos"};
  int32_t k_out = 0, threads = 0;
  bool quiet = false;
  app.add_option("--blob", blob_path, "model blob from mocap-train")->required();
  app.add_option("--test", test_spec, "test pose set, e.g. left-arm:200:99 (disjoint seed from training)")->required();
  app.add_option("--rig", rig_path, "calibration.toml (default: the cameras stored in the blob)");
  app.add_option("--body", body_path, "skinned glTF 2.0 body")->capture_default_str();
  app.add_option("--method", methods, "oos, resolve, image-knn (repeatable)")->capture_default_str();
  app.add_option("--k-out", k_out, "manifold neighbours (0 = the blob's)")->capture_default_str();
  app.add_option("--json", json_path, "write the summary as JSON to FILE");
  app.add_option("--threads", threads, "render threads (0 = all cores)")->capture_default_str();
  app.add_flag("--quiet", quiet, "no progress lines");
  CLI11_PARSE(app, argc, argv);
  try {
    MappedFile file;
    if (const Status s = file.open(blob_path.c_str()); !s.ok()) {
      char m[160];
      throw sim::error_at(blob_path, 0, s.format(m, sizeof m));
    }
    BlobView blob;
    if (const Status s = open_blob(file.data(), file.size(), blob); !s.ok()) {
      char m[160];
      throw sim::error_at(blob_path, 0, s.format(m, sizeof m));
    }
    const sim::Rig rig = rig_path.empty() ? rig_from_blob(blob, blob_path) : sim::load_rig(rig_path);
    const sim::Body body = sim::load_body(body_path);
    const sim::PoseSet pose_set = sim::make_pose_set(test_spec, body);
    const TrainingSet test = render_training_set(rig, body, pose_set, threads, !quiet);
    const NeighbourPrecision precision = neighbour_precision(blob.model, std::min(200, blob.model.n - 1), 150,
                                                             std::min(300, blob.model.n - 1));
    std::string json = "[";
    std::printf("mocap-eval: %s on %d test poses (%s), n_train %d, protocol %s, mu %g\n", blob_path.c_str(), test.n,
                test_spec.c_str(), blob.model.n, blob.metadata->protocol, blob.metadata->mu);
    std::printf("  %-10s %9s %9s %9s %12s %12s\n", "method", "mean_deg", "p95_deg", "max_deg", "geodesic_deg", "ms/query");
    for (size_t i = 0; i < methods.size(); ++i) {
      const EvaluationResult r = evaluate_blob(blob, test, parse_eval_method(methods[i]), k_out);
      std::printf("  %-10s %9.3f %9.3f %9.3f %12.3f %12.3f\n", eval_method_name(r.method), r.mean_deg, r.p95_deg,
                  r.max_deg, r.mean_geodesic_deg, 1e3 * r.seconds_per_query);
      char buf[512];
      std::snprintf(buf, sizeof buf,
                    "%s{\"protocol\": \"%s\", \"method\": \"%s\", \"n_train\": %d, \"n_test\": %d, \"mean_deg\": %.6g, "
                    "\"p95_deg\": %.6g, \"max_deg\": %.6g, \"mean_geodesic_deg\": %.6g, \"seconds_per_query\": %.6g, "
                    "\"precision150_manifold\": %.4f, \"precision150_image\": %.4f, \"precision150_chance\": %.4f}",
                    i ? ", " : "", blob.metadata->protocol, eval_method_name(r.method), r.n_train, r.n_test, r.mean_deg,
                    r.p95_deg, r.max_deg, r.mean_geodesic_deg, r.seconds_per_query, precision.manifold, precision.image,
                    precision.chance);
      json += buf;
    }
    json += "]\n";
    std::printf("  precision@%d (among the %d nearest poses, %d training queries): manifold %.3f, image %.3f, "
                "chance %.3f\n", precision.found, precision.truth, precision.queries, precision.manifold, precision.image,
                precision.chance);
    if (!json_path.empty()) {
      std::ofstream out(json_path);
      out << json;
      if (!out) throw sim::error_at(json_path, 0, "write failed");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap-eval: %s\n", e.what());
    return 1;
  }
  return 0;
}
