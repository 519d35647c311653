// How densely a blob's training poses cover a pose set, limb by limb, with no rendering: the
// distance from each pose's limb to the nearest training pose of that limb, and where the limb
// is (docs/protocol_b.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mocap/blob.h"
#include "mocap/sim/body.h"
#include "mocap/sim/pose_set.h"

namespace mocap::offline {

/// One pose's limb (a part of the blob whose two joints are an upper bone and the bone below it).
struct LimbCoverage {
  int32_t pose = 0, part = 0;
  double nearest_deg = 0;   ///< mean geodesic over the part's joints of the nearest training pose (6-D space)
  /// Where the limb is, in the body's frame (+Y up, +Z forward, +X the body's left): the upper
  /// bone's elevation above the horizontal and azimuth from +Z towards +X, its twist about its rest
  /// direction (sim::twist_about), and the bend between the two bones (0 = straight).
  double elevation_deg = 0, azimuth_deg = 0, twist_deg = 0, bend_deg = 0;
};

struct CoverageReport {
  std::vector<std::string> part_names;  ///< per part, its first joint
  std::vector<LimbCoverage> rows;       ///< per pose, per part
};

/// The training poses a coverage is measured against: 6-D pose vectors (n × pose_dim), the active
/// joints' names in pose-vector order, and the parts.
struct CoverageTraining {
  std::vector<float> poses;
  int32_t n = 0, pose_dim = 0;
  std::vector<std::string> joints;
  std::vector<BlobPart> parts;
};
/// A blob's training poses and parts. Throws sim::Error when the blob has no parts.
CoverageTraining coverage_training(const BlobView& blob);
/// A training pose set before anything is rendered, with the side parts that --parts sides gives it.
CoverageTraining coverage_training(const sim::Body& body, const sim::PoseSet& training);

/// The coverage of `poses` (restricted to the training joints, others at rest) by `training`;
/// the body gives the rest bone directions. Throws sim::Error when the body lacks a joint.
CoverageReport limb_coverage(const CoverageTraining& training, const sim::Body& body, const sim::PoseSet& poses);

/// Per part: p50, p95 and max of nearest_deg, one line each.
std::string coverage_table(const CoverageReport& report);
std::string coverage_json(const CoverageReport& report);
/// One row per pose and part (offline/plots/plot_protocol_b.py coverage).
void write_coverage_csv(const CoverageReport& report, const std::string& path);

}  // namespace mocap::offline
