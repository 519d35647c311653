// mocap-eval: renders a test pose set with the rig the blob was trained for (unless --rig is given)
// and estimates it through the firmware Estimator (the blob's default method, as mocapd runs it,
// unless --method names others) or the equation-7 re-solve, then reports the bone-direction and
// geodesic errors (mean / p95 / max, degrees) per method, as text and optionally as JSON. The
// estimator's settings are mocapd's unless a flag sets one; those flags are tuning and refuse a
// held-out test set.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "mocap/blob.h"
#include "mocap/estimator.h"
#include "mocap/method.h"
#include "mocap/knn.h"
#include "mocap/offline/align.h"
#include "mocap/offline/error_breakdown.h"
#include "mocap/offline/evaluate.h"
#include "mocap/offline/heldout.h"
#include "mocap/offline/noise_sweep.h"
#include "mocap/offline/model_blob.h"
#include "mocap/offline/temporal.h"
#include "mocap/offline/report_file.h"
#include "mocap/offline/root_fit.h"
#include "mocap/pose.h"
#include "mocap/sim/error.h"
#include "mocap/sim/noise.h"
#include "mocap/sim/placement.h"
#include "mocap/sim/body_shape.h"
#include "mocap/sim/pose_set.h"

using namespace mocap;
using namespace mocap::offline;

namespace {

// Unit direction of the first active joint's bone for a 6-D pose row (R · rest bone direction).
std::array<double, 3> arm_direction(const BlobView& blob, const float* rot6d) {
  int32_t j = 0;
  while (j < blob.joint_count && !blob.joints[j].active) ++j;
  float r[9];
  if (j == blob.joint_count || !rotation_from_rot6d(rot6d, r)) throw sim::Error("plots: no active joint or bad rotation");
  const float* rest = blob.joints[j].rest_bone_direction;
  std::array<double, 3> d{};
  for (int row = 0; row < 3; ++row) d[static_cast<size_t>(row)] = r[3 * row] * rest[0] + r[3 * row + 1] * rest[1] + r[3 * row + 2] * rest[2];
  return d;
}

std::ofstream open_csv(const std::string& path, const char* header) {
  std::ofstream out(path);
  if (!out) throw sim::error_at(path, 0, "cannot write");
  out << header << "\n";
  return out;
}

// The CSV files of offline/plots/plot_eval.py (see its docstring), then the script itself.
void write_plots(const std::string& dir, const BlobView& blob, const TrainingSet& test,
                 const std::vector<EvaluationResult>& results, const std::string& label) {
  const ModelView& mv = blob.model;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw sim::error_at(dir, 0, "cannot create the plots directory: " + ec.message());
  std::vector<std::array<double, 3>> dirs(static_cast<size_t>(mv.n));
  for (int32_t i = 0; i < mv.n; ++i) dirs[static_cast<size_t>(i)] = arm_direction(blob, mv.training_poses + static_cast<size_t>(i) * mv.pose_dim);
  auto manifold_csv = [&](const std::string& name, const Eigen::MatrixXd& y) {
    std::ofstream out = open_csv(dir + "/" + name, "y0,y1,y2,dx,dy,dz");
    for (int32_t i = 0; i < mv.n; ++i) {
      for (int32_t c = 0; c < 3; ++c) out << (c < y.cols() ? y(i, c) : 0.0) << ",";
      out << dirs[static_cast<size_t>(i)][0] << "," << dirs[static_cast<size_t>(i)][1] << "," << dirs[static_cast<size_t>(i)][2] << "\n";
    }
  };
  // Figure 5: plain image LLE (mu = 0) of the blob's own training images, same k, reg, d.
  LleProblem problem = lle_problem_from_model(mv);
  problem.dim = std::max<int32_t>(3, mv.d);
  manifold_csv("manifold_before.csv", train_manifold(problem, 0.0, EigenSolverOptions{}).kernel_weights);
  manifold_csv("manifold_after.csv", Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
                                         mv.training_embedding, mv.n, mv.d).cast<double>());
  // Figures 8, 9: one training point (the first; a fixed, documented choice) and its 150 nearest.
  const int32_t query = 0, found = std::min(150, mv.n - 1);
  std::vector<EuclideanNeighbour> on_manifold(static_cast<size_t>(found));
  std::vector<HammingNeighbour> in_image(static_cast<size_t>(found));
  knn_euclidean(mv.training_embedding + static_cast<size_t>(query) * mv.d, mv.training_embedding, mv.n, mv.d, found,
                query, on_manifold.data());
  knn_hamming(mv.packed_images + static_cast<size_t>(query) * mv.words_per_image, mv.packed_images, mv.n,
              mv.words_per_image, found, query, in_image.data());
  {
    std::ofstream out = open_csv(dir + "/neighbours.csv", "kind,dx,dy,dz");
    auto row = [&](const char* kind, int32_t i) {
      out << kind << "," << dirs[static_cast<size_t>(i)][0] << "," << dirs[static_cast<size_t>(i)][1] << ","
          << dirs[static_cast<size_t>(i)][2] << "\n";
    };
    row("query", query);
    for (const EuclideanNeighbour& e : on_manifold) row("manifold", e.index);
    for (const HammingNeighbour& e : in_image) row("image", e.index);
  }
  {
    std::string header = "index,dx,dy,dz";
    for (const EvaluationResult& r : results) header += std::string(",") + eval_method_name(r.method) + "_deg";
    std::ofstream out = open_csv(dir + "/test_errors.csv", header.c_str());
    const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> truth = test.poses.cast<float>();
    for (int32_t q = 0; q < test.n; ++q) {
      const std::array<double, 3> d = arm_direction(blob, truth.row(q).data());
      out << q << "," << d[0] << "," << d[1] << "," << d[2];
      for (const EvaluationResult& r : results) out << "," << r.direction_error_deg[static_cast<size_t>(q)];
      out << "\n";
    }
  }
  {
    std::ofstream out(dir + "/label.txt");
    out << label << "\n";
  }
  const std::string command = "/usr/bin/python3 '" MOCAP_SOURCE_DIR "/offline/plots/plot_eval.py' '" + dir + "'";
  if (std::system(command.c_str()) != 0) throw sim::Error("--plots: " + command + " failed");
}

std::string json_number(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  return buf;
}

// "[a, b, c]" of numbers.
std::string json_array(const std::vector<double>& values) {
  std::string out = "[";
  for (size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + json_number(values[i]);
  return out + "]";
}

// The options that choose an estimator or filter setting other than the blob's and mocapd's: a
// run with one of them is tuning, which the held-out clips are never used for.
constexpr const char* kTuningOptions[] = {"--k", "--k-out", "--image-reg", "--pool2-candidates",
                                          "--pool4-candidates", "--continuity-bits", "--pooled-distance-weight",
                                          "--twist-fusion", "--filter-config"};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mocap-eval: estimate a rendered test set with a trained blob and report the pose error"};
  std::string per_pose_csv_path, breakdown_path;
  std::string blob_path, test_spec, rig_path, body_path = sim::default_body_path(), json_path, plots_dir, noise_text;
  std::string placement_text, estimator_rig_path, body_shape_text;
  std::vector<std::string> methods;
  int32_t threads = 0;
  EstimatorConfig config;  // mocapd's defaults; the flags below write into it
  bool quiet = false;
  app.add_option("--blob", blob_path, "model blob from mocap-train")->required();
  app.add_option("--test", test_spec, "test pose set, e.g. left-arm:200:99 (disjoint seed from training)")->required();
  app.add_option("--rig", rig_path, "render the test with this calibration.toml's cameras while the model keeps its "
                                    "own (how a calibration error is simulated; default: the cameras stored in the blob)");
  app.add_option("--estimator-rig", estimator_rig_path, "the calibration the estimator uses at run time for the root "
                                                        "(default: the cameras stored in the blob)");
  app.add_option("--placement", placement_text, "where the test actor stands and faces: x=0.2,z=-0.1,yaw=15 (every "
                                                "pose) or area=1,yaw=30,seed=3 (per pose, uniform in +-area/2 m and "
                                                "+-yaw deg around the centre spot); default none (the centre, facing +Z)");
  app.add_option("--body", body_path, "skinned glTF 2.0 body")->capture_default_str();
  app.add_option("--body-shape", body_shape_text, "the test actor's build: height=1.04,arms=0.97,legs=1,shoulders=1.02,"
                                                  "girth=1.1 (scale factors in 0.7..1.4, missing ones 1) or FILE.json; "
                                                  "shapes the rendered person only, the model stays the body it was "
                                                  "trained for; default the shipped body");
  app.add_option("--method", methods, std::string(estimate_method_names()) + ", or resolve (the equation-7 re-solve); "
                                      "repeatable (default: the blob's default method, as mocapd runs)");
  app.add_option("--k-out", config.k_out, "manifold neighbours (0 = the blob's)")->capture_default_str();
  app.add_option("--k", config.k, "image neighbours of image-knn, part-knn and the projection (0 = the blob's)")
      ->capture_default_str();
  app.add_option("--pool2-candidates", config.pool2_candidates,
                 "part-knn: candidates of the 2x2-pooled scan per part (0 = one exact scan)")
      ->capture_default_str();
  app.add_option("--pool4-candidates", config.pool4_candidates,
                 "part-knn: candidates of the 4x4-pooled first scan per part (0 = start at 2x2)")
      ->capture_default_str();
  app.add_option("--image-reg", config.image_reg,
                 "regulariser (x the Gram's trace) of the image neighbours' weights (0 = the blob's reg)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  CLI::Option* continuity_option =
      app.add_option("--continuity-bits", config.continuity_bits,
                     "part-knn on a clip: the continuity prior, Hamming bits per squared pose unit from the previous "
                     "frame's estimate (0 = none); a clip runs as one track, as mocapd runs it; other test sets, "
                     "whose poses are unrelated, have no previous frame")
          ->check(CLI::NonNegativeNumber)
          ->capture_default_str();
  app.add_option("--pooled-distance-weight", config.pooled_distance_weight,
                 "part-knn: bits added to a candidate's exact distance per bit of its 2x2-pooled one (0 = exact alone)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--twist-fusion", config.twist_fusion,
                 "part-knn: an upper arm's twist from the blended forearm or the neighbours' blend, weighted by their "
                 "spreads, the forearm's scaled by this (0 = the forearm's twist alone)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--json", json_path, "write the summary as JSON to FILE");
  app.add_option("--per-pose-csv", per_pose_csv_path, "multi-joint sets: write every test pose's per-joint geodesic "
                                                      "error (deg), segment-end distance (mm), bone direction error "
                                                      "and twist about the bone (deg), per method, to FILE");
  app.add_option("--breakdown", breakdown_path, "with --method part-knn: where each limb's error comes from (the nearest "
                 "training pose, the chosen neighbours, the views that show the limb's end), one CSV row per test pose "
                 "and limb to FILE, a summary on stdout and in --json");
  app.add_option("--threads", threads, "render threads (0 = all cores)")->capture_default_str();
  app.add_option("--plots", plots_dir, "write the paper's figures (PNG, with their CSV data) to DIR");
  app.add_option("--noise", noise_text, "noise on the test images/cameras, e.g. flips=0.05,seed=3 (sim/noise.h); "
                                        "image noise is applied inside the person's bounding box");
  std::string noise_on = "box";
  app.add_option("--noise-on", noise_on, "where flips go: box (frame pixels inside the person's bounding box) or "
                                         "tile (bits of the preprocessed 60x60 tiles)")->capture_default_str();
  std::string filter = "off", filter_config_path;
  app.add_option("--filter", filter, "on: clips only (bvh:..., left-arm-motion:...): also run the estimates, in clip "
                                     "order, through the firmware's temporal filter and report jitter and error with "
                                     "and without it")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_option("--filter-config", filter_config_path, "with --filter on: a file of filter settings, field=value "
                                                        "items such as measurement_std=0.05,acceleration_psd=1 "
                                                        "(default: the firmware's KalmanConfig)");
  CLI::Option* lag_option = app.add_option("--smoothing-lag", config.kalman.smoothing_lag,
                                           "with --filter on: frames of delay of the smoothed track (0 = none), "
                                           "over --filter-config's")
                                ->check(CLI::Range(0, kMaxSmoothingLag))
                                ->capture_default_str();
  std::string sweep_text, sweep_dir;
  uint64_t sweep_seed = 3;
  app.add_option("--noise-sweep", sweep_text, "also run the robustness sweep with every method but resolve: 'all' "
                                              "(flips 1/2/5/10 % in the box and on the tiles, erode and dilate 1/2/3 px, "
                                              "2 blobs of radius 10/20/40 px, camera rotation 1 and 2 deg) or "
                                              "kind:level,... (offline/noise_sweep.h); a table, and in --json a "
                                              "\"noise_sweep\" array per method with the confidence's ROC AUCs");
  app.add_option("--noise-sweep-seed", sweep_seed, "seed of every --noise-sweep level")->capture_default_str();
  app.add_option("--noise-sweep-dir", sweep_dir, "write the sweep's CSV and figures (offline/plots/plot_noise.py) "
                                                 "to DIR/<method>/");
  app.add_flag("--quiet", quiet, "no progress lines");
  CLI11_PARSE(app, argc, argv);
  try {
    // Held-out clips are evaluated with the shipped settings only (data/bvh/heldout/README.md).
    if (names_heldout_clip(test_spec))
      for (const char* option : kTuningOptions)
        if (app.get_option(option)->count() > 0)
          throw sim::Error(std::string(option) + ": test set '" + test_spec + "' names a held-out clip, which is "
                           "evaluated with the blob's and mocapd's settings only; tune on data/bvh/train/");
    const bool filter_on = filter == "on";
    if (!filter_on && !filter_config_path.empty()) throw sim::Error("--filter-config: needs --filter on");
    if (!filter_on && lag_option->count() > 0) throw sim::Error("--smoothing-lag: needs --filter on");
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
    if (methods.empty()) methods.push_back(estimate_method_name(Estimator::default_method(blob)));
    std::vector<EvalMethod> eval_methods;
    for (const std::string& m : methods) eval_methods.push_back(parse_eval_method(m));
    if (blob.model.d == 0) {
      // A blob trained without the aligned manifold (mocap-train --manifold off) has no oos, resolve or manifold figures.
      for (const EvalMethod m : eval_methods)
        if (m == EvalMethod::kOutOfSample || m == EvalMethod::kResolve)
          throw sim::error_at(blob_path, 0, std::string("--method ") + eval_method_name(m) +
                                                ": the blob was trained without the aligned manifold (--manifold off)");
      if (!plots_dir.empty())
        throw sim::error_at(blob_path, 0, "--plots: the blob was trained without the aligned manifold (--manifold off)");
    }
    if (!breakdown_path.empty()) {
      if (blob.model.part_count == 0) throw sim::error_at(blob_path, 0, "--breakdown: the blob has no parts (part-knn)");
      if (std::find(eval_methods.begin(), eval_methods.end(), EvalMethod::kPartKnn) == eval_methods.end())
        throw sim::Error("--breakdown: needs --method part-knn");
      require_writable_report(breakdown_path, "the breakdown");
    }
    if (noise_on != "box" && noise_on != "tile") throw sim::Error("--noise-on: '" + noise_on + "' (box or tile)");
    sim::Rig rig = rig_path.empty() ? rig_from_blob(blob, blob_path) : sim::load_rig(rig_path);
    const sim::NoiseSpec noise = sim::parse_noise_spec(noise_text);
    const sim::PlacementSpec placement = sim::parse_placement(placement_text);
    std::vector<BlobCamera> estimator_cameras(blob.cameras, blob.cameras + blob.model.m);
    if (!estimator_rig_path.empty()) {
      const sim::Rig estimator_rig = sim::load_rig(estimator_rig_path);
      if (estimator_rig.cameras.size() != static_cast<size_t>(blob.model.m))
        throw sim::error_at(estimator_rig_path, 0, std::to_string(estimator_rig.cameras.size()) + " cameras; the blob has " +
                                                       std::to_string(blob.model.m));
      for (int32_t c = 0; c < blob.model.m; ++c) {
        const sim::Camera& camera = estimator_rig.cameras[static_cast<size_t>(c)];
        if (camera.width_px != static_cast<int32_t>(blob.cameras[c].width_px) ||
            camera.height_px != static_cast<int32_t>(blob.cameras[c].height_px))
          throw sim::error_at(estimator_rig_path, 0, "camera " + std::to_string(c) + " is " + std::to_string(camera.width_px) +
                                                         "x" + std::to_string(camera.height_px) + "; the blob's is " +
                                                         std::to_string(blob.cameras[c].width_px) + "x" +
                                                         std::to_string(blob.cameras[c].height_px));
        estimator_cameras[static_cast<size_t>(c)] = blob_camera(camera);
      }
    }
    // The sweep's options are checked before anything is rendered.
    std::vector<EvalMethod> sweep_methods;
    std::vector<NoiseLevel> sweep_levels;
    if (!sweep_text.empty()) {
      if (!noise_text.empty()) throw sim::Error("--noise-sweep: give it without --noise (the sweep sets the noise)");
      for (EvalMethod m : eval_methods)
        if (m != EvalMethod::kResolve) sweep_methods.push_back(m);
      if (sweep_methods.empty())
        throw sim::Error(std::string("--noise-sweep: needs --method ") + estimate_method_names() +
                         " (resolve has no confidence)");
      sweep_levels = sweep_text == "all" ? default_noise_levels(sweep_seed) : parse_noise_levels(sweep_text, sweep_seed);
    }
    if (noise.jitter_rotation_deg > 0 || noise.jitter_translation_mm > 0)
      for (size_t c = 0; c < rig.cameras.size(); ++c) {
        std::mt19937_64 rng = sim::noise_rng(noise.seed, ~uint64_t{0}, c);
        rig.cameras[c] = sim::jitter_camera(rig.cameras[c], noise.jitter_rotation_deg, noise.jitter_translation_mm, rng);
      }
    const sim::BodyShape test_body_shape = sim::parse_body_shape(body_shape_text);
    const sim::Body body = sim::shape_body(sim::load_body(body_path), test_body_shape);
    sim::PoseSet pose_set = sim::make_pose_set(test_spec, body);
    // A clip moves more joints than the model knows: evaluate it on the blob's joints (pose-vector
    // order = the blob's joint order), every other joint at rest, as the model was trained.
    std::vector<std::string> model_joints;
    for (int32_t j = 0; j < blob.joint_count; ++j)
      if (blob.joints[j].active) model_joints.push_back(blob.joints[j].name);
    if (pose_set.active_joints != model_joints) {
      pose_set = sim::select_joints(pose_set, model_joints, body);
      std::string names;
      for (const std::string& n : model_joints) names += (names.empty() ? "" : ", ") + n;
      std::printf("mocap-eval: test poses restricted to the model's joints (%s), the others at rest\n", names.c_str());
    }
    sim::apply_placement(placement, body, pose_set);
    const bool clip = pose_set.frame_time_s > 0;
    if (continuity_option->count() > 0 && config.continuity_bits > 0 && !clip)
      throw sim::Error("--continuity-bits: test set '" + test_spec + "' is not a clip (no frame time); use bvh:FILE[:stride]");
    if (filter_on && !clip)
      throw sim::Error("--filter: test set '" + test_spec + "' is not a clip (no frame time); use bvh:FILE[:stride]");
    if (!filter_config_path.empty()) {
      const int32_t lag = config.kalman.smoothing_lag;
      config.kalman = read_kalman_config(filter_config_path);
      if (lag_option->count() > 0) config.kalman.smoothing_lag = lag;
    }
    const TestOrder order = clip ? TestOrder::kClip : TestOrder::kUnrelated;
    const float continuity_bits = clip ? config.continuity_bits : 0.0f;  // what the estimates ran with
    RenderSetOptions render_options = blob_preprocessing(blob.model);  // the blob's own preprocessing
    if (render_options.root) render_options.root_cameras = estimator_cameras;
    const TrainingSet test = render_training_set(rig, body, pose_set, threads, !quiet, &noise,
                                                 noise_on == "tile" ? NoiseTarget::kTile : NoiseTarget::kSilhouetteBox,
                                                 render_options);
    const NeighbourPrecision precision = neighbour_precision(blob.model, std::min(200, blob.model.n - 1), 150,
                                                             std::min(300, blob.model.n - 1));
    std::string json = "[";
    std::printf("mocap-eval: %s on %d test poses (%s), n_train %d, protocol %s, mu %g, k %d, k_out %d, noise '%s', "
                "placement '%s'\n",
                blob_path.c_str(), test.n, test_spec.c_str(), blob.model.n, blob.metadata->protocol, blob.metadata->mu,
                config.k > 0 ? config.k : blob.model.k, config.k_out > 0 ? config.k_out : blob.model.k_out,
                (noise_text + (noise_text.empty() ? "" : " on " + noise_on)).c_str(),
                placement_text.empty() ? "none" : placement_text.c_str());
    std::vector<NoiseSweep> sweeps;
    if (!sweep_text.empty()) sweeps = run_noise_sweep(blob, rig, body, pose_set, sweep_levels, sweep_methods, threads, !quiet, config);
    std::unique_ptr<std::ofstream> per_pose_csv;
    if (!per_pose_csv_path.empty()) {
      std::string header = "method,index,mean_geodesic_deg";
      for (int32_t j : test.active_joints) header += "," + body.skeleton.names[static_cast<size_t>(j)] + "_deg";
      for (int32_t j : test.active_joints) header += "," + body.skeleton.names[static_cast<size_t>(j)] + "_end_mm";
      for (int32_t j : test.active_joints) header += "," + body.skeleton.names[static_cast<size_t>(j)] + "_direction_deg";
      for (int32_t j : test.active_joints) header += "," + body.skeleton.names[static_cast<size_t>(j)] + "_twist_deg";
      for (int32_t j : test.active_joints) header += "," + body.skeleton.names[static_cast<size_t>(j)] + "_truth_bend_deg";
      if (blob.model.part_count > 0)
        for (int32_t j : test.active_joints) header += "," + body.skeleton.names[static_cast<size_t>(j)] + "_nearest_part_deg";
      per_pose_csv = std::make_unique<std::ofstream>(open_csv(per_pose_csv_path, header.c_str()));
    }
    // Coverage (multi-joint sets): how far the nearest training pose is, whatever the images say.
    const bool multi_joint = test.active_joints.size() > 1;
    double nearest_pose_deg = 0;
    std::vector<double> nearest_part;  // per pose and joint; part blobs only
    std::vector<double> nearest_part_joint_deg(test.active_joints.size(), 0.0);
    double nearest_part_deg = 0;
    if (multi_joint) {
      const std::vector<double> nearest = nearest_training_pose_error_deg(blob.model, test);
      for (double e : nearest) nearest_pose_deg += e / static_cast<double>(nearest.size());
      std::printf("  nearest training pose (pose space): mean geodesic %.3f deg\n", nearest_pose_deg);
      if (blob.model.part_count > 0) {
        nearest_part = nearest_training_part_pose_error_deg(blob.model, test);
        for (size_t e = 0; e < nearest_part.size(); ++e)
          nearest_part_joint_deg[e % nearest_part_joint_deg.size()] += nearest_part[e] / test.n;
        for (double e : nearest_part_joint_deg) nearest_part_deg += e / static_cast<double>(nearest_part_joint_deg.size());
        std::printf("  nearest training pose per part: mean geodesic %.3f deg; per joint", nearest_part_deg);
        for (size_t a = 0; a < test.active_joints.size(); ++a)
          std::printf(" %s %.2f", body.skeleton.names[static_cast<size_t>(test.active_joints[a])].c_str(),
                      nearest_part_joint_deg[a]);
        std::printf("\n");
      }
    }
    std::vector<EvaluationResult> results;
    std::printf("  %-10s %28s %28s %10s\n", "method", "bone direction error (deg)", "geodesic error (deg)", "ms/query");
    std::printf("  %-10s %9s %9s %9s %9s %9s %9s\n", "", "mean", "p95", "max", "mean", "p95", "max");
    for (size_t i = 0; i < eval_methods.size(); ++i) {
      results.push_back(evaluate_blob(blob, test, eval_methods[i], config, &body, order));
      const EvaluationResult& r = results.back();
      const char* name = eval_method_name(r.method);
      std::printf("  %-10s %9.3f %9.3f %9.3f %9.3f %9.3f %9.3f %10.3f\n", name, r.mean_deg, r.p95_deg, r.max_deg,
                  r.mean_geodesic_deg, r.p95_geodesic_deg, r.max_geodesic_deg, 1e3 * r.seconds_per_query);
      std::string root_members;
      if (r.root_measured) {
        std::printf("  %-10s root: position error %.1f / %.1f / %.1f mm (mean / p95 / max), yaw error %.2f / %.2f / "
                    "%.2f deg, %d of %d poses refused\n", name, r.root_position_mean_mm, r.root_position_p95_mm,
                    r.root_position_max_mm, r.root_yaw_mean_deg, r.root_yaw_p95_deg, r.root_yaw_max_deg, r.root_drops,
                    r.n_test);
        char root_json[400];
        std::snprintf(root_json, sizeof root_json,
                      ", \"root_position_error_mm\": {\"mean\": %.6g, \"p95\": %.6g, \"max\": %.6g}, "
                      "\"root_yaw_error_deg\": {\"mean\": %.6g, \"p95\": %.6g, \"max\": %.6g}, \"root_drops\": %d",
                      r.root_position_mean_mm, r.root_position_p95_mm, r.root_position_max_mm, r.root_yaw_mean_deg,
                      r.root_yaw_p95_deg, r.root_yaw_max_deg, r.root_drops);
        root_members = root_json;
      } else {
        std::printf("  %-10s root: not estimated (the blob has no root section)\n", name);
      }
      // MPJPE and the per-joint errors only where they say more than the angle: sets with several
      // joints (elbows, wrists). Each joint's mean geodesic error, its segment end's mean distance,
      // and the share of poses with any joint over the threshold.
      std::string direction_extra, geodesic_extra, joint_members;
      std::vector<double> end_mm;
      if (multi_joint) {
        std::vector<double> mean_end_mm(static_cast<size_t>(r.joints), 0.0);
        const double mpjpe = mpjpe_mm(body, pose_set.poses, test.active_joints, r, &end_mm);
        for (size_t e = 0; e < end_mm.size(); ++e) mean_end_mm[e % mean_end_mm.size()] += end_mm[e] / r.n_test;
        std::printf("  %-10s mpjpe %.1f mm (elbows and wrists)\n", name, mpjpe);
        std::printf("  %-10s over %.0f deg: %.1f %% of poses; per joint (geodesic (direction, twist) deg / segment "
                    "end mm):", name, kJointErrorThresholdDeg, 100.0 * r.frac_over_threshold);
        std::string names = "[";
        for (int32_t a = 0; a < r.joints; ++a) {
          const size_t at = static_cast<size_t>(a);
          const std::string& joint = body.skeleton.names[static_cast<size_t>(test.active_joints[at])];
          std::printf(" %s %.2f (%.2f, %.2f) / %.1f", joint.c_str(), r.mean_joint_geodesic_deg[at],
                      r.mean_joint_direction_deg[at], r.mean_joint_twist_deg[at], mean_end_mm[at]);
          names += (a ? ", \"" : "\"") + joint + "\"";
        }
        std::printf("\n");
        const std::string per_joint = ", \"per_joint_mean\": ";
        char frac[64];
        std::snprintf(frac, sizeof frac, ", \"frac_poses_over_%.0fdeg\": %.6g", kJointErrorThresholdDeg,
                      r.frac_over_threshold);
        direction_extra = per_joint + json_array(r.mean_joint_direction_deg);
        geodesic_extra = per_joint + json_array(r.mean_joint_geodesic_deg) + frac;
        joint_members = ", \"joints\": " + names + "], \"twist_error_deg\": {\"per_joint_mean\": " +
                        json_array(r.mean_joint_twist_deg) + "}, \"segment_end_error_mm\": {\"mean\": " +
                        json_number(mpjpe) + per_joint +
                        json_array(mean_end_mm) + "}, \"nearest_training_pose_geodesic_error_deg\": {\"mean\": " +
                        json_number(nearest_pose_deg) + "}";
        if (!nearest_part.empty())
          joint_members += ", \"nearest_training_part_pose_geodesic_error_deg\": {\"mean\": " +
                           json_number(nearest_part_deg) +
                           per_joint + json_array(nearest_part_joint_deg) + "}";
        if (r.method == EvalMethod::kPartKnn)
          joint_members += ", \"continuity_bits\": " + json_number(continuity_bits) + ", \"twist_fusion\": " +
                           json_number(config.twist_fusion) + ", \"pooled_distance_weight\": " +
                           json_number(config.pooled_distance_weight);
      }
      char buf[768];
      std::snprintf(buf, sizeof buf,
                    "%s{\"protocol\": \"%s\", \"method\": \"%s\", \"n_train\": %d, \"n_test\": %d, "
                    "\"bone_direction_error_deg\": {\"mean\": %.6g, \"p95\": %.6g, \"max\": %.6g",
                    i ? ", " : "", blob.metadata->protocol, name, r.n_train, r.n_test, r.mean_deg, r.p95_deg, r.max_deg);
      json += buf + direction_extra;
      std::snprintf(buf, sizeof buf, "}, \"geodesic_error_deg\": {\"mean\": %.6g, \"p95\": %.6g, \"max\": %.6g",
                    r.mean_geodesic_deg, r.p95_geodesic_deg, r.max_geodesic_deg);
      json += buf + geodesic_extra;
      char manifold_precision[32] = "null";  // no manifold to measure
      if (precision.has_manifold) std::snprintf(manifold_precision, sizeof manifold_precision, "%.4f", precision.manifold);
      std::snprintf(buf, sizeof buf,
                    "}, \"seconds_per_query\": %.6g, \"precision150_manifold\": %s, \"precision150_image\": %.4f, "
                    "\"precision150_chance\": %.4f, \"noise\": \"%s\"",
                    r.seconds_per_query, manifold_precision, precision.image, precision.chance,
                    (noise_text + (noise_text.empty() ? "" : " on " + noise_on)).c_str());
      json += buf;
      std::snprintf(buf, sizeof buf, ", \"placement\": \"%s\", \"body_shape\": \"%s\"",
                    placement_text.empty() ? "none" : placement_text.c_str(), test_body_shape.text().c_str());
      json += buf + joint_members + root_members;
      if (multi_joint && per_pose_csv) {
        for (int32_t q = 0; q < r.n_test; ++q) {
          *per_pose_csv << name << "," << q << "," << r.geodesic_error_deg[static_cast<size_t>(q)];
          for (int32_t a = 0; a < r.joints; ++a)
            *per_pose_csv << "," << r.joint_geodesic_error_deg[static_cast<size_t>(q * r.joints + a)];
          for (int32_t a = 0; a < r.joints; ++a) *per_pose_csv << "," << end_mm[static_cast<size_t>(q * r.joints + a)];
          for (int32_t a = 0; a < r.joints; ++a)
            *per_pose_csv << "," << r.joint_direction_error_deg[static_cast<size_t>(q * r.joints + a)];
          for (int32_t a = 0; a < r.joints; ++a)
            *per_pose_csv << "," << r.joint_twist_error_deg[static_cast<size_t>(q * r.joints + a)];
          // Empty where the joint is not a limb's upper joint (no bend to show its twist by).
          for (int32_t a = 0; a < r.joints; ++a) {
            const double bend = r.limb_bend_deg[static_cast<size_t>(q * r.joints + a)];
            *per_pose_csv << ",";
            if (!std::isnan(bend)) *per_pose_csv << bend;
          }
          if (!nearest_part.empty())
            for (int32_t a = 0; a < r.joints; ++a) *per_pose_csv << "," << nearest_part[static_cast<size_t>(q * r.joints + a)];
          *per_pose_csv << "\n";
        }
      }
      if (!breakdown_path.empty() && r.method == EvalMethod::kPartKnn) {
        const ErrorBreakdown breakdown = error_breakdown(blob, test, r, body, rig, pose_set, threads, !quiet);
        std::printf("%s", error_breakdown_table(breakdown).c_str());
        write_error_breakdown_csv(breakdown, breakdown_path);
        json += ", \"error_breakdown\": " + error_breakdown_json(breakdown);
      }
      // With --filter on: the same estimates through the temporal filter (temporal.h).
      if (filter_on) {
        const ClipFilterReport f = filter_report(blob, test, pose_set.frame_time_s, r, config.kalman);
        std::printf("  %-10s filter %s: direction %.3f -> %.3f deg, geodesic %.3f -> %.3f deg, jitter %.4g -> %.4g "
                    "deg/frame^2 (%.0f -> %.0f deg/s^2; truth %.4g deg/frame^2, %.0f deg/s^2)\n",
                    name, format_kalman_config(config.kalman).c_str(), f.unfiltered.mean_deg, f.filtered.mean_deg,
                    f.unfiltered.mean_geodesic_deg, f.filtered.mean_geodesic_deg, f.jitter_unfiltered.deg_per_frame2,
                    f.jitter_filtered.deg_per_frame2, f.jitter_unfiltered.deg_per_s2, f.jitter_filtered.deg_per_s2,
                    f.jitter_truth.deg_per_frame2, f.jitter_truth.deg_per_s2);
        if (f.smoothing_lag > 0)
          std::printf("  %-10s smoothed (%d frame%s later): direction %.3f deg, geodesic %.3f deg, jitter %.0f deg/s^2\n",
                      name, f.smoothing_lag, f.smoothing_lag == 1 ? "" : "s", f.smoothed.mean_deg,
                      f.smoothed.mean_geodesic_deg, f.jitter_smoothed.deg_per_s2);
        json += ", \"filter\": " + filter_report_json(f);
      }
      for (const NoiseSweep& sweep : sweeps)
        if (sweep.method == name) json += ", \"noise_sweep\": " + noise_sweep_json(sweep);
      json += "}";
    }
    for (const NoiseSweep& sweep : sweeps) {
      std::printf("  noise sweep, %s (error: mean over joints of the bone direction angle; ratio: mean / clean mean; "
                  "AUCs: low confidence flags the level's frames against clean ones, and error > 10 deg):\n%s",
                  sweep.method.c_str(), noise_sweep_table(sweep).c_str());
      if (!sweep_dir.empty()) {
        char label[200];
        std::snprintf(label, sizeof label, "protocol %s, n = %d, m = %d, d = %d, test %s", blob.metadata->protocol,
                      blob.model.n, blob.model.m, blob.model.d, test_spec.c_str());
        const std::string dir = sweep_dir + "/" + sweep.method;
        write_noise_sweep_csv(sweep, dir, label);
        const std::string command = "/usr/bin/python3 '" MOCAP_SOURCE_DIR "/offline/plots/plot_noise.py' '" + dir + "'";
        if (std::system(command.c_str()) != 0) throw sim::Error("--noise-sweep-dir: " + command + " failed");
        std::printf("  noise sweep figures: %s\n", dir.c_str());
      }
    }
    json += "]\n";
    if (precision.has_manifold)
      std::printf("  precision@%d (among the %d nearest poses, %d training queries): manifold %.3f, image %.3f, "
                  "chance %.3f\n", precision.found, precision.truth, precision.queries, precision.manifold, precision.image,
                  precision.chance);
    else
      std::printf("  precision@%d (among the %d nearest poses, %d training queries): image %.3f, chance %.3f (no manifold)\n",
                  precision.found, precision.truth, precision.queries, precision.image, precision.chance);
    if (!plots_dir.empty()) {
      char label[200];
      std::snprintf(label, sizeof label, "protocol %s, n = %d, mu = %g, k = %d, k_out = %d, test %s", blob.metadata->protocol,
                    blob.model.n, blob.metadata->mu, blob.model.k, blob.model.k_out, test_spec.c_str());
      write_plots(plots_dir, blob, test, results, label);
      std::printf("  plots: %s\n", plots_dir.c_str());
    }
    if (!json_path.empty()) write_report_file(json_path, json);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap-eval: %s\n", e.what());
    return 1;
  }
  return 0;
}
