// Where the actor stands in the capture area and which way they face: a translation on the floor
// and a turn about the up axis (+Y) through the root's head, applied to a pose set's poses.
//
// The rig's centre spot is the actor frame's origin (DESIGN §3): the pose sets put the root there,
// facing +Z. A placement moves every pose to (x, z) on the floor and turns it by yaw (positive
// turns +Z towards +X), composed with the pose's own root rotation; the root's height stays.
#pragma once
#include <mocap/sim/body.h>
#include <mocap/sim/pose_set.h>

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace mocap::sim {

struct PlacementSpec {
  enum class Kind { kNone, kFixed, kRandom };
  Kind kind = Kind::kNone;
  double x_m = 0, z_m = 0, yaw_deg = 0;  ///< kFixed: the offset and turn of every pose
  double area_m = 0;                     ///< kRandom: x and z uniform in ±area_m / 2
  double yaw_range_deg = 0;              ///< kRandom: yaw uniform in ±yaw_range_deg
  uint64_t seed = 1;                     ///< kRandom
  std::string text;                      ///< the spec as given
};

/// Parses "none" (or ""), "x=0.2,z=-0.1,yaw=15" (any subset; metres, metres, degrees) or
/// "area=1,yaw=30[,seed=3]" (random per pose). Throws Error "placement 'TEXT': what" naming the key
/// or value (unknown key, not a number, area with x or z, area or yaw range out of range).
PlacementSpec parse_placement(const std::string& text);

/// One pose's placement and where it puts the pelvis (the skeleton's root head).
struct PlacementTruth {
  double x_m = 0, z_m = 0, yaw_rad = 0;      ///< the applied offset and turn
  Eigen::Vector3d root_position_m = Eigen::Vector3d::Zero();  ///< the placed root head, world metres
  double root_yaw_rad = 0;  ///< yaw of the placed root's facing (its +Z made horizontal), about +Y
};

/// The placement of pose `index` of a set (random ones drawn per (seed, index), so a prefix of a
/// set gets the same placements as the whole set).
void placement_of(const PlacementSpec& spec, uint64_t index, double& x_m, double& z_m, double& yaw_rad);

/// Places every pose of `set` by `spec` and returns each pose's truth (also for "none": the
/// centre spot). The yaw turns the pose about +Y through its root head, then the root moves by
/// (x, 0, z).
std::vector<PlacementTruth> apply_placement(const PlacementSpec& spec, const Body& body, PoseSet& set);

/// The truth of an already placed pose: its root head in the world and its facing yaw.
PlacementTruth placement_truth(const Body& body, const Pose& pose);

}  // namespace mocap::sim
