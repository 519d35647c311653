// Synthetic arm silhouettes: a stand-in for the renderer in tests and in the scikit-learn peer
// check. A torso ellipse and an arm (a thick segment from the shoulder along a unit direction u)
// drawn by m orthographic cameras at yaws spread over ±45°, directly as S×S tiles packed as in
// DESIGN §4.1. The arm gets thicker when it points towards the camera (a weak depth cue), so with
// one camera u and its mirror image through the image plane look almost alike: an ambiguous case.
#pragma once

#include <cstdint>
#include <vector>

namespace mocap::offline {

struct SyntheticArmSet {
  int32_t n = 0;
  int32_t cameras = 0;
  int32_t words_per_image = 0;
  std::vector<uint64_t> images;     ///< n × words_per_image
  std::vector<double> directions;   ///< n × 3, unit arm directions
  std::vector<double> poses;        ///< n × 6, the swing rotation from the rest direction (0, −1, 0)
                                    ///< in the 6-D form (its first two columns), DESIGN §4.8
};

/// Pose dimension of SyntheticArmSet::poses.
inline constexpr int32_t kSyntheticPoseDim = 6;

/// n directions drawn uniformly (seeded, portable) from the part of the sphere that keeps the arm
/// out of the torso and away from straight up; 1 <= cameras <= kMaxCameras.
SyntheticArmSet make_synthetic_arm_set(int32_t n, int32_t cameras, uint64_t seed);

/// The arm direction encoded by a (possibly non-orthonormal, e.g. averaged) 6-D pose: Gram–Schmidt
/// on the two columns, then the rotated rest direction.
void arm_direction_from_pose(const double* pose6, double* direction_out);

/// Angle between two directions in degrees (inputs need not be unit length).
double angle_between_deg(const double* a, const double* b);

}  // namespace mocap::offline
