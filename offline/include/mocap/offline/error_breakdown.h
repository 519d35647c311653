// Where part-knn's error comes from on a test set, per test pose and limb (docs/protocol_b.md):
// how far the nearest training pose is, whether the search found it, whether the limb's bits
// prefer other poses, and in how many views the limb's end stands out of the rest of the body.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "mocap/blob.h"
#include "mocap/capacity.h"
#include "mocap/offline/evaluate.h"
#include "mocap/offline/training_set.h"
#include "mocap/sim/body.h"
#include "mocap/sim/pose_set.h"
#include "mocap/sim/rig.h"

namespace mocap::offline {

/// A limb's estimate is within the bound when its error is at most this many times the nearest
/// training pose's distance (#20's goal), or under kBreakdownFloorDeg.
inline constexpr double kBreakdownBoundRatio = 1.5;
inline constexpr double kBreakdownFloorDeg = 2.0;
/// A view shows the limb's end when at least this share of its projected pixels lies outside the
/// silhouette of the body without that limb.
inline constexpr double kBreakdownOutsideShare = 0.5;

/// Why a limb's estimate is off, tested in this order.
enum class ErrorCause {
  kBound,   ///< within the bound: what the training set allows
  kBlend,   ///< a chosen neighbour is within the bound, but the blend of the k is not
  kSearch,  ///< the nearest training pose is no farther in bits than the farthest chosen neighbour,
            ///< yet was not chosen: the pooled levels or the ranking's other terms dropped it
  kImage,   ///< every chosen neighbour is nearer in bits than the nearest training pose: the
            ///< part's bits prefer other poses
};
inline constexpr int32_t kErrorCauses = 4;
const char* error_cause_name(ErrorCause cause);

struct LimbBreakdown {
  int32_t pose = 0, part = 0;
  double error_deg = 0;            ///< mean geodesic error over the part's joints
  double upper_direction_deg = 0, upper_twist_deg = 0;  ///< the part's first joint (shoulder)
  double end_direction_deg = 0;    ///< its last joint (elbow): the forearm's direction
  double oracle_deg = 0;           ///< mean geodesic of the training pose nearest on the part's joints
  double best_neighbour_deg = 0;   ///< of the chosen neighbours, the one nearest the truth (same measure)
  double first_neighbour_deg = 0;  ///< the first chosen neighbour's (the least ranking cost)
  uint32_t oracle_bits = 0;        ///< H_M(test image, nearest training pose's image) on the part's mask
  uint32_t farthest_chosen_bits = 0;  ///< H_M of the farthest of the k chosen neighbours
  /// Per camera, the share of the limb end's (the last joint's segment and below: forearm and
  /// hand) projected pixels outside the silhouette of the body without the limb.
  std::array<float, kMaxCameras> end_outside{};
  /// Per camera, the H_M bits of the nearest training pose, the first chosen neighbour and the
  /// chosen neighbour nearest the truth: which views hold the evidence the search missed.
  std::array<uint32_t, kMaxCameras> nearest_view_bits{}, first_view_bits{}, best_view_bits{};
  int32_t views_out = 0;           ///< cameras with end_outside >= kBreakdownOutsideShare
  ErrorCause cause = ErrorCause::kBound;
};

struct ErrorBreakdown {
  int32_t cameras = 0, n_test = 0;
  std::vector<std::string> part_names;  ///< per part, its first joint's name
  std::vector<LimbBreakdown> rows;      ///< per test pose, per part
};

/// Per test pose, part and camera (q · parts · m + p · m + c): the share of the part's end
/// segment's projected pixels (the body parts of its last joint and below; `active_joints` are the
/// skeleton indices of the pose vector) outside the silhouette of the body without the part's
/// body parts; NaN where the end projects to no pixel. Two renders per part (threads 0 = all
/// cores, progress on stderr).
std::vector<float> limb_end_outside_shares(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& poses,
                                           const std::vector<int32_t>& active_joints,
                                           const std::vector<TrainingPart>& parts, int32_t threads, bool progress);

/// The breakdown of a part-knn evaluation (`part_knn`, from evaluate_blob with kPartKnn on `test`,
/// rendered from `poses` through `rig`). Throws sim::Error if the result is not part-knn's or the
/// blob's parts are not the body's sides (side_parts).
ErrorBreakdown error_breakdown(const BlobView& blob, const TrainingSet& test, const EvaluationResult& part_knn,
                               const sim::Body& body, const sim::Rig& rig, const sim::PoseSet& poses, int32_t threads,
                               bool progress);

/// Per part: the share of limb estimates in each cause and the share of the error above the bound
/// that each cause carries; the error against the number of views that show the limb's end.
std::string error_breakdown_table(const ErrorBreakdown& breakdown);
std::string error_breakdown_json(const ErrorBreakdown& breakdown);
/// One row per test pose and part, for offline/plots/plot_protocol_b.py breakdown.
void write_error_breakdown_csv(const ErrorBreakdown& breakdown, const std::string& path);

}  // namespace mocap::offline
