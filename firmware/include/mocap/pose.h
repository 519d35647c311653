// Pose vectors and rotations (DESIGN §4.8): the 6-D rotation form (first two columns of R,
// column-major: r00 r10 r20 r01 r11 r21), Gram–Schmidt back onto SO(3), quaternions (w, x, y, z),
// and the error metrics of §4.9. Float, fixed-size, never allocates.
#pragma once

#include <cstdint>

#include "mocap/capacity.h"

namespace mocap {

/// Most joints a pose vector can hold (3 floats per joint for unit directions).
inline constexpr int32_t kMaxActiveJoints = kMaxPoseDim / 3;
/// Degrees per radian, for every reading of an angle a person sees.
inline constexpr double kDegreesPerRadian = 57.295779513082320876798154814105;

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

/// A two-joint limb's segment directions in the parent's frame: r_upper·rest_upper and
/// r_upper·r_lower·rest_lower (row-major rotations; see align_limb_twist).
void limb_directions(const float* r_upper, const float* r_lower, const float* rest_upper, const float* rest_lower,
                     float* upper_out, float* lower_out);

/// A two-joint limb: `r_upper` (row-major, in/out) is the first joint's local rotation and `r_lower`
/// its child's, with only joints at rest between them, and rest_upper / rest_lower their rest bone
/// directions. Turns r_upper so that its bone points along `upper` and then twists it about that
/// bone by `share` (in [0, 1], e.g. fused_twist_share's) of the twist that points the child's bone,
/// r_upper·r_lower·rest_lower, as nearly as it can towards `lower`: share 0 only swings the bone,
/// share 1 takes all of that twist. `upper` and `lower` are the limb's segment directions in the
/// parent's frame (need not be unit). False (r_upper untouched) when either is degenerate or share
/// is outside [0, 1].
[[nodiscard]] bool align_limb_twist(float* r_upper, const float* r_lower, const float* rest_upper,
                                    const float* rest_lower, const float* upper, const float* lower, float share);

/// The turn about the bone of `r_upper` (r_upper·rest_upper, row-major rotations) that takes it to
/// `r_reference` once the reference is swung onto the same bone, radians in (−π, π]. False
/// (angle_out untouched) when either bone is degenerate.
[[nodiscard]] bool twist_between(const float* r_upper, const float* r_reference, const float* rest_upper,
                                 float* angle_out);

/// A share for align_limb_twist from the limb's k neighbours, whose blend is the upper rotation
/// `r_blend` with segment directions `upper` / `lower` (weights[j]; valid[j]: neighbour j's upper
/// rotation and forearm direction are set). Two estimates of the upper bone's twist: the
/// neighbours' blended twist, and the one that points the forearm along `lower`. Their spreads
/// over the neighbours (weighted by |w|): the twists about r_blend's bone, and the forearms'
/// azimuths about `upper` over the bend's sine (the twist each forearm implies), times
/// `forearm_scale`. Returns the inverse-variance share of the forearm's estimate, in [0, 1]: 0
/// for a straight or degenerate limb, 1 when the neighbours agree on both.
float fused_twist_share(const float* r_blend, const float* upper, const float* lower, const float* weights,
                        const float (*neighbour_upper)[9], const float (*neighbour_child)[3], const bool* valid,
                        int32_t k, const float* rest_upper, float forearm_scale);

/// Projects a pose vector of `pose_dim` floats onto valid rotations in place: Gram–Schmidt per
/// joint for kPoseEncodingRot6d, normalisation for kPoseEncodingUnitDirection. False (the vector
/// is then unspecified) when a joint is degenerate or the encoding/pose_dim do not match.
[[nodiscard]] bool project_pose(uint32_t pose_encoding, int32_t pose_dim, float* pose);

}  // namespace mocap
