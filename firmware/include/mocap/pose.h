// Pose vectors and rotations (DESIGN §4.8): the 6-D rotation form (first two columns of R,
// column-major: r00 r10 r20 r01 r11 r21), Gram–Schmidt back onto SO(3), quaternions (w, x, y, z),
// and the error metrics of §4.9. Float, fixed-size, never allocates.
#pragma once

#include <cstdint>

#include "mocap/capacity.h"

namespace mocap {

/// Most joints a pose vector can hold (3 floats per joint for unit directions).
inline constexpr int32_t kMaxActiveJoints = kMaxPoseDim / 3;

/// R (row-major 3×3) from a 6-D vector by Gram–Schmidt: b1 = a1/|a1|, b2 = a2 − (b1·a2)b1
/// normalised, b3 = b1 × b2. Returns false (r_out untouched) when a1 or the orthogonal part of a2
/// is degenerate (norm < 1e-6) or not finite.
[[nodiscard]] bool rotation_from_rot6d(const float* six, float* r_out);
/// The 6-D vector of a rotation (row-major 3×3): its first two columns.
void rot6d_from_rotation(const float* r, float* six_out);
/// Replaces `six` by the 6-D vector of its Gram–Schmidt rotation; false (untouched) if degenerate.
[[nodiscard]] bool orthonormalise_rot6d(float* six);

/// Unit quaternion (w, x, y, z), w >= 0, of a rotation matrix (row-major), by Shepperd's method.
void quaternion_from_rotation(const float* r, float* q_out);
/// Rotation matrix (row-major) of a quaternion (w, x, y, z); the quaternion is normalised first.
void rotation_from_quaternion(const float* q, float* r_out);
/// Geodesic angle between two rotations (row-major), radians in [0, π].
float geodesic_angle_rad(const float* r_a, const float* r_b);
/// Angle between two directions (need not be unit), radians in [0, π]; the paper's eq. 9 is
/// angle / (π/2).
float direction_angle_rad(const float* a, const float* b);
/// Normalises a 3-vector in place; false (untouched) when its norm is < 1e-6 or not finite.
[[nodiscard]] bool normalise3(float* v);

/// Projects a pose vector of `pose_dim` floats onto valid rotations in place: Gram–Schmidt per
/// joint for kPoseEncodingRot6d, normalisation for kPoseEncodingUnitDirection. False (the vector
/// is then unspecified) when a joint is degenerate or the encoding/pose_dim do not match.
[[nodiscard]] bool project_pose(uint32_t pose_encoding, int32_t pose_dim, float* pose);

}  // namespace mocap
