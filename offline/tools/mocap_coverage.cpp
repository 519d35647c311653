// mocap-coverage: how densely a part-knn blob's training poses cover a pose set, limb by limb
// (the nearest training pose's distance; nothing rendered).
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "mocap/blob.h"
#include "mocap/offline/coverage.h"
#include "mocap/offline/model_blob.h"
#include "mocap/offline/report_file.h"
#include "mocap/sim/body.h"
#include "mocap/sim/error.h"
#include "mocap/sim/pose_set.h"

using namespace mocap;
using namespace mocap::offline;

int main(int argc, char** argv) {
  CLI::App app{"mocap-coverage: the distance from each pose's limbs to the nearest training pose of a part-knn blob"};
  std::string blob_path, train_spec, poses_spec, body_path = sim::default_body_path(), csv_path, json_path;
  app.add_option("--blob", blob_path, "model blob from mocap-train (with parts)");
  app.add_option("--train-poses", train_spec, "instead of --blob: a training pose set (mocap-train --poses), before "
                 "anything is rendered, with the side parts");
  app.add_option("--poses", poses_spec, "pose set, e.g. upper-body-elbow:20000:77:data/bvh/train/*.bvh:4 (uniform over "
                 "the reachable space, a seed of its own)")->required();
  app.add_option("--body", body_path, "skinned glTF 2.0 body")->capture_default_str();
  app.add_option("--csv", csv_path, "one row per pose and limb: the nearest distance and where the limb is");
  app.add_option("--json", json_path, "the summary as JSON");
  CLI11_PARSE(app, argc, argv);
  try {
    if (!csv_path.empty()) require_writable_report(csv_path, "the coverage CSV");
    if (!json_path.empty()) require_writable_report(json_path, "the coverage JSON");
    if (blob_path.empty() == train_spec.empty()) throw sim::Error("give one of --blob and --train-poses");
    const sim::Body body = sim::load_body(body_path);
    CoverageTraining training;
    if (!blob_path.empty()) {
      MappedFile file;
      const BlobView blob = open_blob_file(blob_path, file);
      if (blob.model.part_count == 0) throw sim::error_at(blob_path, 0, "the blob has no parts (train with --parts sides)");
      training = coverage_training(blob);
    } else {
      training = coverage_training(body, sim::make_pose_set(train_spec, body));
    }
    const sim::PoseSet poses = sim::make_pose_set(poses_spec, body);
    const CoverageReport report = limb_coverage(training, body, poses);
    std::printf("mocap-coverage: %s, n_train %d, %zu poses of %s\n%s", blob_path.empty() ? train_spec.c_str() : blob_path.c_str(),
                training.n, poses.poses.size(), poses_spec.c_str(), coverage_table(report).c_str());
    if (!csv_path.empty()) write_coverage_csv(report, csv_path);
    if (!json_path.empty()) write_report_file(json_path, coverage_json(report));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap-coverage: %s\n", e.what());
    return 1;
  }
  return 0;
}
