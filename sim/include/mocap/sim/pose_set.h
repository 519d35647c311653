// Named, seeded, reproducible sets of body poses that the trainer, evaluator and simulator share.
#pragma once
#include <mocap/sim/body.h>

#include <string>
#include <vector>

namespace mocap::sim {

struct PoseSet {
  std::string spec;
  std::vector<Pose> poses;
  std::vector<std::string> active_joints;  ///< joints whose rotation varies over the set
  double frame_time_s = 0;                 ///< > 0 only for clips
  double kept_fraction = 1;                ///< sampled sets: share of candidates that passed rejection
};

/// Builds a pose set from a spec:
///  - "left-arm:N[:seed]": the paper's §6. Left upper-arm directions uniform on the sphere, minus
///    those whose arm axis (0.12–0.64 m from the shoulder) passes within 4.5 cm of a rest vertex that
///    has no skin weight on the arm (about 68 % of the sphere is kept for the shipped body);
///    the shoulder swings from its rest direction (no twist), the elbow is straightened, the rest of
///    the body stays at rest. Active joint: upperarm01.L.
///  - "left-arm-motion:N[:seed]": N frames at 30 Hz of a smooth left-arm motion over the same
///    collision-free directions as "left-arm" (about 45°/s, gentle random turns, turning away from
///    the body): a live-looking sequence for mocapd runs. Active joint: upperarm01.L.
///  - "upper-body:N[:seed]": both shoulders 3-DOF (swing within a reachable cone, twist ±60°) and
///    both elbows flexed 0–145° about their hinge axes, with the same collision rejection against
///    the body without arms, and the two arms' axes kept 8 cm apart (about 25 % kept). Active joints:
///    upperarm01.L, lowerarm01.L, upperarm01.R, lowerarm01.R.
///  - "upper-body-elbow:N:seed:FILE[:stride]": "upper-body:N:seed" (the same draws of arm direction,
///    twist and flexion) with each arm built like the arms of "bvh-upper-body:FILE[:stride]", per
///    side, so that sampled elbows can look like people's:
///    (1) the hinge: the clips' forearms, in the upper arm's frame, lie in one plane through the
///    elbow; the sampled forearm bends from straight about that plane's normal, not about the rest
///    geometry's upper × forearm axis that "upper-body" uses;
///    (2) the roll: each forearm is rolled about its own axis by a line in the bend fitted to the
///    clips (their elbows turn about an axis oblique to the rest forearm);
///    (3) the upper arm's twist: -60..90° on the left and -90..60° on the right (its mirror
///    image) instead of ±60°, as the clips twist up to 90°, mostly one way;
///    (4) contact: the arms may rest on the body as the clips' do: an arm axis may touch the body
///    and lie up to 2.5 cm below its skin (signed along the normal of the nearest non-arm vertex
///    within 4.5 cm), and the two arms' axes keep 3 cm apart instead of 8.
///    The twist range and the contact rule were chosen on the folds that leave one train clip out
///    (docs/protocol_b.md). The trainer refuses held-out clips here as everywhere.
///  - "upper-body-elbow-near:N:seed:JITTER_DEG:FILE[:stride]": "upper-body-elbow" with each arm
///    drawn around the clips' instead of uniformly: a clip frame picked at random per arm (so the
///    arms mix), its upper arm's direction moved uniformly within a cap of JITTER_DEG, its twist
///    and elbow flexion by up to ±JITTER_DEG (the flexion reflected into 0..145°); the elbow's
///    hinge and roll line, the swing cone and the contact rule as "upper-body-elbow". Protocol B
///    draws a quarter of its sampled arms this way: denser where people's arms go, while the rest
///    keeps the uniform coverage.
///  - "upper-body-sweep:N:seed:FILE[:stride]": N frames at 30 Hz of a smooth random motion of
///    both arms through exactly the poses of "upper-body-elbow:N:seed:FILE[:stride]" (its arm
///    terms, the clips' elbow from FILE, its twist range, swing cone and contact rule, every frame
///    tested like its poses), unlike the clips' motions: a development and test set that goes
///    overhead, across the body and the other arm, behind the head, forward and back, fast and slow.
///    Each arm moves on its own from keypose to keypose, each drawn uniformly like the sampler's
///    arms (kept if the arm alone clears the body): its direction along the great circle, twist and
///    flexion linearly, eased in and out (smoothstep), at a speed per segment log-uniform in
///    20..240°/s (the largest of the three angles' mean rate), no joint turning more than 8° a
///    frame; a hold of up to 0.5 s at a keypose. A step that would break a rule ends the segment
///    where the arm last was valid; the arm heads for its keypose again by up to three random
///    waypoints, then for a new one. The first frame is a pose drawn like the sampler's. Active
///    joints: those of "upper-body".
///  - "bvh:FILE[:stride]": every stride-th frame of a clip retargeted onto the body (Retargeter),
///    root pinned: zero translation and identity rotation, so the body faces +Z as the rigs expect.
///    Active joints: every mapped body joint but the root. Held-out clips are accepted here; the
///    trainer is the one to refuse them.
///  - "bvh-upper-body:FILE[:stride]": the upper-body poses of a clip (protocol B): as "bvh", but
///    only the shoulders and elbows keep the clip's local rotations; every other joint is at rest
///    (root fixed). Active joints: those of "upper-body", in its order.
///  - "bvh-upper-body-mirrored:FILE[:stride]": "bvh-upper-body" mirrored left to right: each
///    side's shoulder and elbow take the other side's local rotation reflected in the body's x = 0
///    plane, (w, x, y, z) -> (w, x, -y, -z) (the joint frames are world-aligned at rest, +X the
///    body's left; the shipped skeleton is mirror-symmetric, so each mirrored elbow and wrist lies
///    exactly at the reflection of the other side's). Active joints and frame time as
///    "bvh-upper-body".
///    For every clip kind, a '*' in the last path component of FILE names every matching file,
///    in name order (e.g. "bvh-upper-body:data/bvh/train/*.bvh:4"); no match is an error.
///  - "reference[:N[:seed]]": the pose a user holds at bring-up (mocap-fit-actor fits the body to
///    it): reference_pose with a small natural sway, N frames at 30 Hz (N = 60 if left out): the
///    spine leans by up to 1.5° forward and sideways, each arm's elevation and forward swing vary
///    by up to 2°, each a seeded sum of three slow sines (0.1-0.4 Hz). The legs stay at rest.
///    Active joints: spine05, upperarm01.L, lowerarm01.L, upperarm01.R, lowerarm01.R.
///  - "SPEC+SPEC+...": the sets one after another. All parts must have the same active joints
///    (as a set; the pose vectors use the first part's order). frame_time_s is kept only if every
///    part has the same one.
/// The seed defaults to 1. The same spec gives the same poses. Throws Error "spec 'S': what" on a
/// bad spec, or the file error for a bad clip.
PoseSet make_pose_set(const std::string& spec, const Body& body);

inline constexpr int32_t k_reference_default_frames = 60;

/// How a held reference pose departs from the reference (degrees): the spine's lean at spine05
/// (forward: about +X, sideways: about +Z), each upper arm's extra angle below the 45° and its
/// swing forward (towards +Z); [0] the left arm, [1] the right.
struct ReferenceSway {
  double lean_forward_deg = 0, lean_side_deg = 0;
  double arm_down_deg[2] = {0, 0}, arm_forward_deg[2] = {0, 0};
};

/// The reference pose: facing +Z, both upper arms 45° below the horizontal out to the sides in
/// the frontal plane, elbows straight, the legs at rest (the shipped body's feet are about 44 cm
/// apart at the ankles); moved by `sway`.
Pose reference_pose(const Body& body, const ReferenceSway& sway = {});

/// Every kind with its fields, for help texts and errors: "left-arm:N[:seed], ..., or SPEC+SPEC+...".
std::string pose_set_kind_names();

/// The joints of "upper-body" and "bvh-upper-body", in pose-vector order: upperarm01.L,
/// lowerarm01.L, upperarm01.R, lowerarm01.R.
const std::vector<std::string>& upper_body_joints();

/// `set` with only `joints` (body joint names) moving: every other joint's local rotation is set
/// to rest (identity) and the root translation to zero; active_joints becomes `joints`, in that
/// order. This is how a clip is evaluated on the joints a model was trained on. Throws Error
/// "spec 'S': joint 'x' is not active in the set" if a joint is not among set.active_joints, or
/// "body: unknown joint" if the body has no such joint.
PoseSet select_joints(const PoseSet& set, const std::vector<std::string>& joints, const Body& body);

/// Unit direction of the left upper arm (upperarm01.L head -> lowerarm01.L head) in a posed body.
Eigen::Vector3d left_upper_arm_direction(const Body& body, const Pose& pose);

}  // namespace mocap::sim
