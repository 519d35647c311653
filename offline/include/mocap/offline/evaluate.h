// Evaluation of a trained blob on a rendered test set (the offline half of mocap-eval): every test
// image is estimated through the firmware Estimator (oos, image-knn, part-knn) or the paper's
// equation-7 re-solve (resolve.h), and compared with the true pose.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mocap/blob.h"
#include "mocap/estimator.h"
#include "mocap/offline/align.h"
#include "mocap/offline/training_set.h"
#include "mocap/sim/body.h"
#include "mocap/sim/skeleton.h"

namespace mocap::offline {

/// A test pose counts as failed when any joint's geodesic error is above this.
constexpr double kJointErrorThresholdDeg = 15.0;

enum class EvalMethod { kOutOfSample, kResolve, kImageKnn, kPartKnn };

/// "oos", "resolve", "image-knn", "part-knn"; throws mocap::sim::Error for anything else.
EvalMethod parse_eval_method(const std::string& text);
const char* eval_method_name(EvalMethod method);
/// The firmware method behind an evaluated one (resolve: out-of-sample, whose manifold it re-solves).
EstimateMethod estimate_method(EvalMethod method);

struct EvaluationResult {
  EvalMethod method = EvalMethod::kOutOfSample;
  int32_t n_train = 0, n_test = 0;
  std::vector<double> direction_error_deg;  ///< per test pose: mean over active joints of the angle
                                            ///< between R·rest_bone_direction and the truth (eq. 9 × 90)
  std::vector<double> geodesic_error_deg;   ///< per test pose: mean per-joint geodesic rotation error
  std::vector<double> confidence;           ///< per test pose: Estimate::confidence (NaN for resolve)
  double mean_deg = 0, p95_deg = 0, max_deg = 0;   ///< of direction_error_deg (p95: nearest rank)
  double mean_geodesic_deg = 0, p95_geodesic_deg = 0, max_geodesic_deg = 0;  ///< of geodesic_error_deg
  int32_t joints = 0;                       ///< active joints (pose_dim / 6)
  std::vector<double> joint_geodesic_error_deg;  ///< n_test × joints, row-major: each joint's geodesic error
  std::vector<double> mean_joint_geodesic_deg;   ///< per joint (pose-vector order): mean over test poses
  /// The geodesic error split the way a silhouette sees it: the error rotation R_true⁻¹·R_est
  /// = swing · twist about the joint's rest bone direction. The swing moves the bone (its angle is the
  /// bone direction error); the twist turns the bone about itself, which a silhouette shows only
  /// through the child segment (a bent elbow) and the hand. n_test × joints, row-major, deg.
  std::vector<double> joint_direction_error_deg, joint_twist_error_deg;
  std::vector<double> mean_joint_direction_deg, mean_joint_twist_deg;  ///< per joint: mean over test poses
  /// The true pose's bend between a limb's two segments (Estimator::limb_parts; an elbow's
  /// flexion, 0 = straight), in the limb's upper joint's column; NaN for the other joints.
  /// n_test × joints, row-major, deg: how well the silhouette can show that joint's twist.
  std::vector<double> limb_bend_deg;
  double frac_over_threshold = 0;           ///< share of test poses with any joint's geodesic error
                                            ///< above kJointErrorThresholdDeg
  double seconds_per_query = 0;
  std::vector<float> estimates;             ///< n_test × pose_dim: the shipped pose vectors
  /// part-knn: each part's chosen neighbours (Estimate::part_neighbours, nearest first) and their
  /// H_M bits, n_test × part_count × part_k; empty for the other methods.
  int32_t part_count = 0, part_k = 0;
  std::vector<int32_t> part_neighbours;
  std::vector<uint32_t> part_neighbour_bits;
  /// The root (a blob with a root section and a test set measured with it): per test pose whose
  /// root the firmware gives, the distance of the estimated pelvis from the true one (3-D, mm)
  /// and the yaw's error (deg); root_drops counts the poses it refuses (a status: the band not
  /// seen, outside the trained area), which mocapd drops.
  bool root_measured = false;
  int32_t root_drops = 0;
  std::vector<double> root_position_error_mm, root_yaw_error_deg;
  double root_position_mean_mm = 0, root_position_p95_mm = 0, root_position_max_mm = 0;
  double root_yaw_mean_deg = 0, root_yaw_p95_deg = 0, root_yaw_max_deg = 0;
};

/// |twist| (deg, [0, 180]) of the error rotation R_true⁻¹·R_est about the rest bone direction
/// `axis` (any length): the angle of its swing-twist split's twist (sim::twist_about). Row-major
/// 3×3 rotations.
double twist_error_deg(const float* r_true, const float* r_est, const float* axis);

/// MPJPE (mm): for every test pose, the true pose with each active joint's local rotation replaced
/// by the estimate's, forward kinematics on the body's skeleton, and the distance of each active
/// joint's bone end (its rest tail carried by the joint: the elbow for an upper arm, the wrist for a
/// forearm) from where the true pose puts it; the mean over joints and poses. `active_joints` are
/// skeleton indices in pose-vector order (TrainingSet::active_joints). If `end_error_mm` is given
/// it receives every distance (mm), n_test × joints row-major, for per-joint and per-pose tables.
double mpjpe_mm(const sim::Body& body, const std::vector<sim::Pose>& truth, const std::vector<int32_t>& active_joints,
                const EvaluationResult& result, std::vector<double>* end_error_mm = nullptr);

/// The LLE problem a blob was trained from (its images, poses, k, reg, d; k_pose = k), for
/// retraining from a blob (the eq. 7 re-solve, the unaligned manifold of the figures). The images
/// point into the blob, which must outlive the problem.
LleProblem lle_problem_from_model(const ModelView& mv);

/// How the test poses follow one another, for the continuity prior (EstimatorConfig::continuity_bits).
enum class TestOrder {
  kUnrelated,  ///< every test pose is a track of its own: no previous pose
  kClip,       ///< a clip in frame order: each estimate takes the previous test pose's unfiltered
               ///< estimate as its previous pose, as mocapd does on a running track
};

/// Estimates every test image of `test` with `method` through an Estimator configured by `config`
/// (its defaults are mocapd's; config.method and config.filter are not read: `method` says which,
/// and the estimates are unfiltered), and measures them against the true poses. `body` (the blob's
/// body) is needed by resolve only: resolve retrains the manifold from the blob's images and
/// poses with its mu, k, reg (the n×n eigenproblem per query: slow), its pose graph on the
/// segment-end positions of the blob's poses (segment_end_features), as mocap-train does; resolve
/// without it throws.
EvaluationResult evaluate_blob(const BlobView& blob, const TrainingSet& test, EvalMethod method,
                               const EstimatorConfig& config = {}, const sim::Body* body = nullptr,
                               TestOrder order = TestOrder::kUnrelated);

/// How well the training poses cover a test set: per test pose, the mean per-joint geodesic error
/// (deg) of the training pose nearest to it in the 6-D pose space. No method that returns a
/// training pose does better than this on average (blends of poses can); it separates missing
/// training poses from ambiguous silhouettes.
std::vector<double> nearest_training_pose_error_deg(const ModelView& model, const TrainingSet& test);
/// The same per part (part-knn's bound): per test pose and active joint (q · joints + joint), the
/// geodesic error (deg) of the training pose nearest on the joints of the joint's part, each part
/// on its own (a joint outside every part is a part of its own). No method that returns each
/// part's joints from one training pose does better; the gap to part-knn's error is what the
/// images leave ambiguous or the blend misses.
std::vector<double> nearest_training_part_pose_error_deg(const ModelView& model, const TrainingSet& test);
/// Which training pose that is: per test pose and part of the model (q · part_count + p), the index
/// of the training pose nearest on the part's joints (6-D pose space, as above).
std::vector<int32_t> nearest_training_part_index(const ModelView& model, const TrainingSet& test);

/// Neighbour precision: for `queries` random training points (seeded), the
/// fraction of their `found` nearest neighbours on the manifold (the blob's training embedding), and
/// in image space (Hamming), that are among their `truth` nearest in pose space (Euclidean on the
/// pose vectors); self excluded everywhere. Chance is truth / (n − 1).
struct NeighbourPrecision {
  double manifold = 0, image = 0, chance = 0;
  int32_t queries = 0, found = 0, truth = 0;
  bool has_manifold = true;  ///< false for a blob without the aligned manifold: `manifold` is not measured
};
NeighbourPrecision neighbour_precision(const ModelView& model, int32_t queries, int32_t found = 150,
                                       int32_t truth = 300, uint64_t seed = 1);

}  // namespace mocap::offline
