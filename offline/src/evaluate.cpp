#include "mocap/offline/evaluate.h"

#include <algorithm>
#include <array>
#include <memory>
#include <chrono>
#include <cmath>
#include <numeric>

#include <random>
#include <unordered_set>

#include <Eigen/Geometry>

#include "mocap/estimator.h"
#include "mocap/knn.h"
#include "mocap/offline/align.h"
#include "mocap/offline/kernel_weights.h"
#include "mocap/offline/resolve.h"
#include "mocap/pose.h"
#include "mocap/root.h"
#include "mocap/sim/error.h"
#include "mocap/statistics.h"

namespace mocap::offline {
namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

// The nearest-rank percentile: the smallest value with at least a share p of the values at or
// below it (p in (0, 1]; score_live.py uses the same definition).
// mocap::percentile (nearest rank) on a copy: the error vectors keep their test order.
double percentile_of_copy(std::vector<double> v, double p) {
  return percentile(v.data(), static_cast<int32_t>(v.size()), p);
}

[[noreturn]] void fail(const char* what, int32_t q, const Status& status) {
  char message[160];
  throw sim::Error(std::string("evaluate: ") + what + " failed for test pose " + std::to_string(q) + ": " +
                   status.format(message, sizeof message));
}

}  // namespace

double twist_error_deg(const float* r_true, const float* r_est, const float* axis) {
  const Eigen::Matrix3d t = Eigen::Map<const Eigen::Matrix<float, 3, 3, Eigen::RowMajor>>(r_true).cast<double>();
  const Eigen::Matrix3d e = Eigen::Map<const Eigen::Matrix<float, 3, 3, Eigen::RowMajor>>(r_est).cast<double>();
  const Eigen::Vector3d b = Eigen::Vector3f(axis[0], axis[1], axis[2]).cast<double>().normalized();
  return std::abs(sim::twist_about(Eigen::Quaterniond(t.transpose() * e), b)) * kDegPerRad;
}

EvalMethod parse_eval_method(const std::string& text) {
  if (text == "resolve") return EvalMethod::kResolve;
  EstimateMethod method = EstimateMethod::kOutOfSample;
  if (!parse_estimate_method(text.c_str(), method))
    throw sim::Error("--method: unknown method '" + text + "' (" + estimate_method_names() + ", or resolve offline)");
  switch (method) {
    case EstimateMethod::kOutOfSample: return EvalMethod::kOutOfSample;
    case EstimateMethod::kImageKnn: return EvalMethod::kImageKnn;
    case EstimateMethod::kPartKnn: return EvalMethod::kPartKnn;
  }
  return EvalMethod::kOutOfSample;
}

EstimateMethod estimate_method(EvalMethod method) {
  switch (method) {
    case EvalMethod::kImageKnn: return EstimateMethod::kImageKnn;
    case EvalMethod::kPartKnn: return EstimateMethod::kPartKnn;
    case EvalMethod::kOutOfSample:
    case EvalMethod::kResolve: break;
  }
  return EstimateMethod::kOutOfSample;
}

const char* eval_method_name(EvalMethod method) {
  return method == EvalMethod::kResolve ? "resolve" : estimate_method_name(estimate_method(method));
}

LleProblem lle_problem_from_model(const ModelView& mv) {
  LleProblem problem;
  problem.images = mv.packed_images;
  problem.n = mv.n;
  problem.words_per_image = mv.words_per_image;
  problem.cameras = mv.m;
  problem.poses = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
                      mv.training_poses, mv.n, mv.pose_dim).cast<double>();
  problem.k = mv.k;
  problem.k_pose = mv.k;
  problem.dim = mv.d;
  problem.reg = mv.reg;
  return problem;
}

EvaluationResult evaluate_blob(const BlobView& blob, const TrainingSet& test, EvalMethod method,
                               const EstimatorConfig& config, const sim::Body* body, TestOrder order) {
  const ModelView& mv = blob.model;
  if (test.words_per_image != mv.words_per_image || test.poses.cols() != mv.pose_dim)
    throw sim::Error("evaluate: the test set (" + std::to_string(test.cameras) + " cameras, pose dim " +
                     std::to_string(test.poses.cols()) + ") does not match the blob (m = " + std::to_string(mv.m) +
                     ", pose dim " + std::to_string(mv.pose_dim) + ")");
  // Rest bone directions of the active joints, in pose-vector order.
  std::vector<std::array<float, 3>> rest;
  for (int32_t j = 0; j < blob.joint_count; ++j)
    if (blob.joints[j].active) rest.push_back({blob.joints[j].rest_bone_direction[0], blob.joints[j].rest_bone_direction[1],
                                               blob.joints[j].rest_bone_direction[2]});
  const int32_t joints = mv.pose_dim / 6;
  if (static_cast<int32_t>(rest.size()) != joints) throw sim::Error("evaluate: blob active joints do not match pose_dim");

  auto estimator_storage = std::make_unique<Estimator>();  // ~63 MB: not on the stack
  Estimator& estimator = *estimator_storage;
  // Bound to the method under evaluation, so a blob without the manifold (no oos) still evaluates
  // its image methods; resolve uses the estimator's image scan only.
  EstimatorConfig bound = config;
  bound.method = method == EvalMethod::kResolve ? EstimateMethod::kOutOfSample : estimate_method(method);
  if (const Status s = estimator.init(blob, bound); !s.ok()) fail("Estimator::init", -1, s);
  const bool continuity = order == TestOrder::kClip && config.continuity_bits > 0;

  // Resolve: the manifold retrained from the blob (same images, poses, k, reg, mu).
  LleProblem problem;
  std::unique_ptr<TrainedManifold> trained;
  std::unique_ptr<ShippedModel> model;
  if (method == EvalMethod::kResolve) {
    if (body == nullptr) throw sim::Error("evaluate: resolve needs the blob's body (for the segment-end pose features)");
    problem = lle_problem_from_model(mv);
    problem.pose_features = segment_end_features(*body, test.active_joints, problem.poses);
    trained = std::make_unique<TrainedManifold>(train_manifold(problem, blob.metadata->mu, EigenSolverOptions{}));
    model = std::make_unique<ShippedModel>(problem.images, problem.n, problem.cameras, problem.words_per_image,
                                           trained->kernel_weights, problem.poses, problem.k,
                                           config.k_out > 0 ? config.k_out : mv.k_out, problem.reg, mv.pose_encoding);
  }

  EvaluationResult r;
  r.method = method;
  r.n_train = mv.n;
  r.n_test = test.n;
  r.joints = joints;
  int32_t failed = 0;
  // The root first, as the device estimates it: its turn is taken out of the pose.
  const bool has_root = mv.root != nullptr && !test.root_measurements.empty();
  std::vector<RootEstimate> roots(has_root ? static_cast<size_t>(test.n) : 0);
  std::vector<char> root_seen(roots.size(), 0);
  for (size_t q = 0; q < roots.size(); ++q)
    root_seen[q] = test.root_status[q].ok() && estimate_root(test.root_measurements[q], *mv.root, roots[q]).ok();
  Estimate est;
  std::vector<float> pose(static_cast<size_t>(mv.pose_dim));
  std::vector<float> previous_pose(static_cast<size_t>(mv.pose_dim));
  const auto t0 = std::chrono::steady_clock::now();
  for (int32_t q = 0; q < test.n; ++q) {
    const uint64_t* image = test.images.data() + static_cast<size_t>(q) * test.words_per_image;
    if (method == EvalMethod::kResolve) {
      const Eigen::VectorXf y = resolve_embedding(problem, *trained, image, EigenSolverOptions{}).cast<float>();
      if (!pose_from_manifold(model->view, y.data(), model->view.k_out, -1, pose.data()))
        throw sim::Error("evaluate: resolve pose synthesis failed for test pose " + std::to_string(q));
    } else {
      const EstimateMethod m = estimate_method(method);
      // The continuity prior follows the clip: the previous test pose's estimate, unfiltered.
      const float* previous = continuity && q > 0 ? previous_pose.data() : nullptr;
      if (const Status s = estimator.estimate_from_packed(image, test.words_per_image, m, -1, est, previous); !s.ok())
        fail("estimate", q, s);
      std::copy(est.unfiltered_pose, est.unfiltered_pose + mv.pose_dim, previous_pose.begin());
      std::copy(est.pose, est.pose + mv.pose_dim, pose.begin());
    }
    if (has_root && root_seen[static_cast<size_t>(q)]) estimator.take_out_turn(roots[static_cast<size_t>(q)], pose.data());
    r.confidence.push_back(method == EvalMethod::kResolve ? std::nan("") : static_cast<double>(est.confidence));
    double direction_sum = 0, geodesic_sum = 0;
    bool over = false;
    float truth_rotations[kMaxActiveJoints][9];
    for (int32_t j = 0; j < joints; ++j) {
      float truth6[6], r_est[9];
      float* r_true = truth_rotations[j];
      for (int32_t c = 0; c < 6; ++c) truth6[c] = static_cast<float>(test.poses(q, 6 * j + c));
      if (!rotation_from_rot6d(pose.data() + 6 * j, r_est) || !rotation_from_rot6d(truth6, r_true))
        throw sim::Error("evaluate: degenerate rotation at test pose " + std::to_string(q));
      float d_est[3], d_true[3];
      for (int32_t row = 0; row < 3; ++row) {
        d_est[row] = r_est[3 * row] * rest[j][0] + r_est[3 * row + 1] * rest[j][1] + r_est[3 * row + 2] * rest[j][2];
        d_true[row] = r_true[3 * row] * rest[j][0] + r_true[3 * row + 1] * rest[j][1] + r_true[3 * row + 2] * rest[j][2];
      }
      const double direction_deg = direction_angle_rad(d_est, d_true) * kDegPerRad;
      direction_sum += direction_deg;
      r.joint_direction_error_deg.push_back(direction_deg);
      r.joint_twist_error_deg.push_back(twist_error_deg(r_true, r_est, rest[j].data()));
      const double geodesic_deg = geodesic_angle_rad(r_est, r_true) * kDegPerRad;
      geodesic_sum += geodesic_deg;
      r.joint_geodesic_error_deg.push_back(geodesic_deg);
      over = over || geodesic_deg > kJointErrorThresholdDeg;
    }
    for (int32_t j = 0; j < joints; ++j) r.limb_bend_deg.push_back(std::nan(""));
    for (int32_t p = 0; p < mv.part_count; ++p) {
      if (!estimator.limb_parts()[p]) continue;
      const int32_t a = static_cast<int32_t>(mv.parts[p].first_joint);
      float bone[3], child[3];
      limb_directions(truth_rotations[a], truth_rotations[a + 1], rest[a].data(), rest[a + 1].data(), bone, child);
      r.limb_bend_deg[static_cast<size_t>(q * joints + a)] = direction_angle_rad(bone, child) * kDegPerRad;
    }
    if (method == EvalMethod::kPartKnn) {
      r.part_count = est.part_count;
      r.part_k = est.part_k;
      for (int32_t p = 0; p < est.part_count; ++p) {
        r.part_neighbours.insert(r.part_neighbours.end(), est.part_neighbours[p], est.part_neighbours[p] + est.part_k);
        r.part_neighbour_bits.insert(r.part_neighbour_bits.end(), est.part_neighbour_hamming[p],
                                     est.part_neighbour_hamming[p] + est.part_k);
      }
    }
    failed += over ? 1 : 0;
    r.estimates.insert(r.estimates.end(), pose.begin(), pose.end());
    r.direction_error_deg.push_back(direction_sum / joints);
    r.geodesic_error_deg.push_back(geodesic_sum / joints);
  }
  r.seconds_per_query = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / test.n;
  r.mean_deg = std::accumulate(r.direction_error_deg.begin(), r.direction_error_deg.end(), 0.0) / test.n;
  r.p95_deg = percentile_of_copy(r.direction_error_deg, 0.95);
  r.max_deg = *std::max_element(r.direction_error_deg.begin(), r.direction_error_deg.end());
  r.mean_geodesic_deg = std::accumulate(r.geodesic_error_deg.begin(), r.geodesic_error_deg.end(), 0.0) / test.n;
  r.p95_geodesic_deg = percentile_of_copy(r.geodesic_error_deg, 0.95);
  r.max_geodesic_deg = *std::max_element(r.geodesic_error_deg.begin(), r.geodesic_error_deg.end());
  r.frac_over_threshold = static_cast<double>(failed) / test.n;
  const auto per_joint_mean = [&](const std::vector<double>& values) {
    std::vector<double> mean(static_cast<size_t>(joints), 0.0);
    for (size_t i = 0; i < values.size(); ++i) mean[i % static_cast<size_t>(joints)] += values[i] / test.n;
    return mean;
  };
  if (has_root) {
    r.root_measured = true;
    for (int32_t q = 0; q < test.n; ++q) {
      if (!root_seen[static_cast<size_t>(q)]) {
        ++r.root_drops;
        continue;
      }
      const RootEstimate& root = roots[static_cast<size_t>(q)];
      const sim::PlacementTruth& truth = test.root_truth[static_cast<size_t>(q)];
      const Eigen::Vector3d position(root.position_m[0], root.position_m[1], root.position_m[2]);
      r.root_position_error_mm.push_back(1e3 * (position - truth.root_position_m).norm());
      r.root_yaw_error_deg.push_back(
          std::abs(std::remainder(static_cast<double>(root.yaw_rad) - truth.root_yaw_rad, 2 * 3.14159265358979323846)) *
          kDegPerRad);
    }
    const auto summary = [](const std::vector<double>& v, double& mean, double& p95, double& max) {
      if (v.empty()) return;
      mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
      p95 = percentile_of_copy(v, 0.95);
      max = *std::max_element(v.begin(), v.end());
    };
    summary(r.root_position_error_mm, r.root_position_mean_mm, r.root_position_p95_mm, r.root_position_max_mm);
    summary(r.root_yaw_error_deg, r.root_yaw_mean_deg, r.root_yaw_p95_deg, r.root_yaw_max_deg);
  }
  r.mean_joint_geodesic_deg = per_joint_mean(r.joint_geodesic_error_deg);
  r.mean_joint_direction_deg = per_joint_mean(r.joint_direction_error_deg);
  r.mean_joint_twist_deg = per_joint_mean(r.joint_twist_error_deg);
  return r;
}

double mpjpe_mm(const sim::Body& body, const std::vector<sim::Pose>& truth, const std::vector<int32_t>& active_joints,
                const EvaluationResult& result, std::vector<double>* end_error_mm) {
  const size_t pose_dim = 6 * active_joints.size();
  if (truth.size() != static_cast<size_t>(result.n_test) || result.estimates.size() != truth.size() * pose_dim)
    throw sim::Error("mpjpe: " + std::to_string(truth.size()) + " true poses for " + std::to_string(result.n_test) +
                     " estimates of dimension " + std::to_string(pose_dim));
  // Each active joint's segment end (elbow, wrist) in its own frame, from the rest pose.
  const std::vector<Eigen::Vector3d> tail_in_joint = segment_ends_in_joint(body, active_joints);
  double sum_m = 0;
  if (end_error_mm) end_error_mm->clear();
  std::vector<Eigen::Isometry3d> world_true, world_est;
  for (size_t q = 0; q < truth.size(); ++q) {
    sim::Pose estimate = truth[q];
    for (size_t a = 0; a < active_joints.size(); ++a) {
      float r[9];
      if (!rotation_from_rot6d(result.estimates.data() + q * pose_dim + 6 * a, r))
        throw sim::Error("mpjpe: degenerate estimate at test pose " + std::to_string(q));
      Eigen::Matrix3d m;
      for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 3; ++col) m(row, col) = r[3 * row + col];
      estimate.local_rotation[static_cast<size_t>(active_joints[a])] = Eigen::Quaterniond(m).normalized();
    }
    sim::world_from_joint(body.skeleton, truth[q], world_true);
    sim::world_from_joint(body.skeleton, estimate, world_est);
    for (size_t a = 0; a < active_joints.size(); ++a) {
      const size_t j = static_cast<size_t>(active_joints[a]);
      const double distance_m = (world_est[j] * tail_in_joint[a] - world_true[j] * tail_in_joint[a]).norm();
      sum_m += distance_m;
      if (end_error_mm) end_error_mm->push_back(1e3 * distance_m);
    }
  }
  return 1e3 * sum_m / static_cast<double>(truth.size() * active_joints.size());
}

namespace {

// Per test pose and joint, the geodesic error (deg) of the training pose nearest on the joints of
// the group the joint is in (groups: [first joint, end joint) ranges covering every joint once);
// with `nearest`, also that pose's index per test pose and group (q · groups + g).
std::vector<double> nearest_training_group_error_deg(const ModelView& mv, const TrainingSet& test,
                                                     const std::vector<std::array<int32_t, 2>>& groups,
                                                     const char* context, std::vector<int32_t>* nearest_index = nullptr) {
  if (test.poses.cols() != mv.pose_dim) throw sim::Error(std::string(context) + ": pose dimensions differ");
  const int32_t joints = mv.pose_dim / 6;
  std::vector<double> out(static_cast<size_t>(test.n) * static_cast<size_t>(joints), 0.0);
  std::vector<float> query(static_cast<size_t>(mv.pose_dim));
  // Each group's columns of the training poses, contiguous, for knn_euclidean.
  std::vector<std::vector<float>> columns;
  for (const std::array<int32_t, 2>& g : groups) {
    const int32_t lo = 6 * g[0], dims = 6 * (g[1] - g[0]);
    std::vector<float>& c = columns.emplace_back(static_cast<size_t>(mv.n) * static_cast<size_t>(dims));
    for (int32_t i = 0; i < mv.n; ++i)
      std::copy_n(mv.training_poses + static_cast<size_t>(i) * mv.pose_dim + lo, dims, c.begin() + static_cast<ptrdiff_t>(i) * dims);
  }
  for (int32_t q = 0; q < test.n; ++q) {
    for (int32_t c = 0; c < mv.pose_dim; ++c) query[static_cast<size_t>(c)] = static_cast<float>(test.poses(q, c));
    for (size_t gi = 0; gi < groups.size(); ++gi) {
      const std::array<int32_t, 2>& g = groups[gi];
      EuclideanNeighbour nearest[1];
      if (knn_euclidean(query.data() + 6 * g[0], columns[gi].data(), mv.n, 6 * (g[1] - g[0]), 1, -1, nearest) != 1)
        throw sim::Error(std::string(context) + ": no training pose");
      if (nearest_index) nearest_index->push_back(nearest[0].index);
      const float* train = mv.training_poses + static_cast<size_t>(nearest[0].index) * mv.pose_dim;
      for (int32_t j = g[0]; j < g[1]; ++j) {
        float r_train[9], r_true[9];
        if (!rotation_from_rot6d(train + 6 * j, r_train) || !rotation_from_rot6d(query.data() + 6 * j, r_true))
          throw sim::Error(std::string(context) + ": degenerate rotation at test pose " + std::to_string(q));
        out[static_cast<size_t>(q) * joints + j] = geodesic_angle_rad(r_train, r_true) * kDegPerRad;
      }
    }
  }
  return out;
}

// The per-joint errors averaged over each pose's joints.
std::vector<double> mean_over_joints(const std::vector<double>& per_joint, int32_t joints) {
  std::vector<double> out(per_joint.size() / static_cast<size_t>(joints), 0.0);
  for (size_t e = 0; e < per_joint.size(); ++e) out[e / static_cast<size_t>(joints)] += per_joint[e] / joints;
  return out;
}

}  // namespace

std::vector<double> nearest_training_pose_error_deg(const ModelView& mv, const TrainingSet& test) {
  const int32_t joints = mv.pose_dim / 6;
  return mean_over_joints(nearest_training_group_error_deg(mv, test, {{0, joints}}, "nearest_training_pose_error_deg"),
                          joints);
}

namespace {

// The parts' joint ranges, then a group for each joint outside every part.
std::vector<std::array<int32_t, 2>> part_groups(const ModelView& mv) {
  const int32_t joints = mv.pose_dim / 6;
  std::vector<std::array<int32_t, 2>> groups;
  std::vector<bool> in_part(static_cast<size_t>(joints), false);
  for (int32_t p = 0; p < mv.part_count; ++p) {
    const int32_t first = static_cast<int32_t>(mv.parts[p].first_joint);
    const int32_t end = first + static_cast<int32_t>(mv.parts[p].joint_count);
    if (first < 0 || end > joints) throw sim::Error("nearest_training_part_pose_error_deg: part outside the pose");
    groups.push_back({first, end});
    for (int32_t j = first; j < end; ++j) in_part[static_cast<size_t>(j)] = true;
  }
  // Joints outside every part come from image-knn's whole-image neighbours: one group of their own.
  for (int32_t j = 0; j < joints; ++j)
    if (!in_part[static_cast<size_t>(j)]) groups.push_back({j, j + 1});
  return groups;
}

}  // namespace

std::vector<double> nearest_training_part_pose_error_deg(const ModelView& mv, const TrainingSet& test) {
  return nearest_training_group_error_deg(mv, test, part_groups(mv), "nearest_training_part_pose_error_deg");
}

std::vector<int32_t> nearest_training_part_index(const ModelView& mv, const TrainingSet& test) {
  const std::vector<std::array<int32_t, 2>> groups = part_groups(mv);
  std::vector<int32_t> index;
  nearest_training_group_error_deg(mv, test, groups, "nearest_training_part_index", &index);
  // The parts come first in each pose's groups: keep theirs.
  std::vector<int32_t> out;
  for (int32_t q = 0; q < test.n; ++q)
    for (int32_t p = 0; p < mv.part_count; ++p) out.push_back(index[static_cast<size_t>(q) * groups.size() + p]);
  return out;
}

NeighbourPrecision neighbour_precision(const ModelView& mv, int32_t queries, int32_t found, int32_t truth,
                                       uint64_t seed) {
  if (found < 1 || truth < found || truth >= mv.n || queries < 1)
    throw sim::Error("neighbour_precision: need 1 <= found <= truth < n and queries >= 1");
  NeighbourPrecision p;
  p.queries = queries;
  p.found = found;
  p.truth = truth;
  p.chance = static_cast<double>(truth) / (mv.n - 1);
  p.has_manifold = mv.d > 0;
  std::vector<HammingNeighbour> image_nn(static_cast<size_t>(found));
  std::vector<EuclideanNeighbour> manifold_nn(static_cast<size_t>(found)), pose_nn(static_cast<size_t>(truth));
  std::mt19937_64 rng(seed);
  for (int32_t q = 0; q < queries; ++q) {
    const int32_t i = static_cast<int32_t>(rng() % static_cast<uint64_t>(mv.n));
    knn_euclidean(mv.training_poses + static_cast<size_t>(i) * mv.pose_dim, mv.training_poses, mv.n, mv.pose_dim, truth, i,
                  pose_nn.data());
    std::unordered_set<int32_t> near;
    for (const EuclideanNeighbour& e : pose_nn) near.insert(e.index);
    if (p.has_manifold)
      knn_euclidean(mv.training_embedding + static_cast<size_t>(i) * mv.d, mv.training_embedding, mv.n, mv.d, found, i,
                    manifold_nn.data());
    knn_hamming(mv.packed_images + static_cast<size_t>(i) * mv.words_per_image, mv.packed_images, mv.n,
                mv.words_per_image, found, i, image_nn.data());
    int32_t hits_manifold = 0, hits_image = 0;
    for (int32_t j = 0; j < found; ++j) {
      if (p.has_manifold) hits_manifold += near.count(manifold_nn[static_cast<size_t>(j)].index) ? 1 : 0;
      hits_image += near.count(image_nn[static_cast<size_t>(j)].index) ? 1 : 0;
    }
    p.manifold += static_cast<double>(hits_manifold) / found;
    p.image += static_cast<double>(hits_image) / found;
  }
  p.manifold /= queries;
  p.image /= queries;
  return p;
}

}  // namespace mocap::offline
