// The sampled upper-body sets: both arms drawn at random, kept if they clear the body and each
// other, and a motion of both arms through the same poses.
#include "arm_geometry.h"
#include "elbow_prior.h"
#include "pose_set_kinds.h"

#include <mocap/sim/error.h>
#include <mocap/sim/self_contact.h>
#include <mocap/sim/skeleton.h>

#include <optional>

namespace mocap::sim {
namespace {

constexpr double k_twist_limit_rad = 60.0 * k_pi / 180.0;
// The left upper arm's twist range; the right arm's is its mirror image, [-hi, -lo].
struct TwistRange {
  double lo_rad, hi_rad;
};
constexpr TwistRange k_twist_range{-k_twist_limit_rad, k_twist_limit_rad};
// upper-body-elbow's (protocol B's) range: -60..90° on the left, -90..60° on the right, as the
// clips twist up to 90°, mostly one way. Chosen on the folds that leave one train clip out
// (docs/protocol_b.md).
constexpr TwistRange k_clip_twist_range{-60.0 * k_pi / 180.0, 90.0 * k_pi / 180.0};
constexpr double k_elbow_flexion_max_rad = 145.0 * k_pi / 180.0;
// Shoulder swing cone for upper-body: around the horizontal lateral-forward axis, wide enough for
// arms up, down, forward and across the chest, excluding directions straight behind the back.
constexpr double k_swing_cone_half_angle_rad = 120.0 * k_pi / 180.0;
// upper-body-elbow's (protocol B's) rule: people's arms rest on the body, which the sampled sets'
// clearance (k_arm_contact) forbids. An arm axis may touch the body and lie at most 2.5 cm below
// its skin, and the two arms' axes keep 3 cm apart: that keeps nearly every frame of the train
// clips. Chosen on the folds that leave one train clip out (docs/protocol_b.md).
constexpr ArmContact k_clip_arm_contact{true, 0.025, 0.03};

// One arm as the sampler draws it: the upper arm's direction, its twist about the rest upper-arm
// direction, and the elbow's flexion from straight.
struct ArmDraw {
  Eigen::Vector3d direction;
  double twist_rad = 0;
  double flexion_rad = 0;
};

// upper-body-elbow-near's source: per side, the clips' arms as draws, each sampled arm one of them
// (picked at random) moved by up to jitter_rad in direction, twist and flexion.
struct NearClips {
  std::vector<ArmDraw> arms[2];
  double jitter_rad = 0;
};

// A clip arm picked at random, its direction moved uniformly within a cap of jitter_rad, its twist
// and flexion by up to ±jitter_rad (the flexion reflected into 0..145°, the sampler's range).
ArmDraw draw_near(Random& random, const std::vector<ArmDraw>& from, double jitter_rad) {
  const ArmDraw& clip = from[std::min(from.size() - 1, static_cast<size_t>(random.uniform() * static_cast<double>(from.size())))];
  const double angle = std::acos(1.0 - random.uniform() * (1.0 - std::cos(jitter_rad)));
  const double phi = random.uniform(0.0, 2.0 * k_pi);
  const double twist_step = random.uniform(-jitter_rad, jitter_rad);
  const double flexion_step = random.uniform(-jitter_rad, jitter_rad);
  const Eigen::Vector3d e1 = clip.direction.unitOrthogonal(), e2 = clip.direction.cross(e1);
  const Eigen::Vector3d axis = std::cos(phi) * e1 + std::sin(phi) * e2;
  double flexion = std::abs(clip.flexion_rad + flexion_step);
  if (flexion > k_elbow_flexion_max_rad) flexion = std::max(0.0, 2.0 * k_elbow_flexion_max_rad - flexion);
  return {Eigen::AngleAxisd(angle, axis) * clip.direction, clip.twist_rad + twist_step, flexion};
}

// One arm built from a draw: its shoulder's and elbow's local rotations and its axis (upper arm,
// forearm + hand), which the other arm must keep clear of.
struct BuiltArm {
  Eigen::Quaterniond shoulder, elbow;
  Segment axes[2];
};

// What the upper-body samplers share: both arms' rest geometry with the elbow to build, and the
// rules every sampled arm keeps (the swing cone, the body's clearance, the other arm's).
class ArmSampler {
 public:
  ArmSampler(const std::string& spec, const Body& body, const ElbowPrior& prior, const TwistRange& twist_range,
             const ArmContact& contact)
      : body_(body),
        prior_(prior),
        twist_range_(twist_range),
        contact_(contact),
        arms_{rest_side(spec, body, "L"), rest_side(spec, body, "R")},
        grid_(arm_obstacles(body, {arms_[0].shoulder, arms_[1].shoulder}), k_arm_clearance_m, contact) {
    if (prior.has_hinge)
      for (int side = 0; side < 2; ++side) arms_[side].hinge_axis = prior.hinge_axis[side];
  }

  // A set with the samplers' active joints and no poses yet.
  PoseSet empty_set(const std::string& spec) const {
    PoseSet set;
    set.spec = spec;
    for (const Arm& arm : arms_) {
      set.active_joints.push_back(body_.skeleton.names[static_cast<size_t>(arm.shoulder)]);
      set.active_joints.push_back(body_.skeleton.names[static_cast<size_t>(arm.elbow)]);
    }
    return set;
  }

  // One arm drawn uniformly: a direction on the sphere, a twist in the side's range, a flexion.
  ArmDraw draw_uniform(Random& random, int side) const {
    return {random.direction(),
            side == 0 ? random.uniform(twist_range_.lo_rad, twist_range_.hi_rad) : random.uniform(-twist_range_.hi_rad, -twist_range_.lo_rad),
            random.uniform(0.0, k_elbow_flexion_max_rad)};
  }

  // The arm of a draw, or none if its direction leaves the swing cone or its axis enters the body.
  std::optional<BuiltArm> build(int side, const ArmDraw& draw) const {
    const Arm& arm = arms_[side];
    const Eigen::Vector3d& d = draw.direction;
    const double twist = draw.twist_rad, flexion = draw.flexion_rad;
    const Eigen::Vector3d lateral = Eigen::Vector3d(arm.upper_direction.x() > 0 ? 1.0 : -1.0, 0.0, 1.0).normalized();
    if (std::acos(std::clamp(d.dot(lateral), -1.0, 1.0)) > k_swing_cone_half_angle_rad) return std::nullopt;
    const Eigen::Quaterniond shoulder = Eigen::Quaterniond::FromTwoVectors(arm.upper_direction, d) *
                                        Eigen::Quaterniond(Eigen::AngleAxisd(twist, arm.upper_direction));
    // The forearm's twist turns it about itself: its direction, and so the collision test, stay.
    // With the clips' hinge the forearm bends from straight about it (the rest forearm is off
    // that plane); otherwise about the rest geometry's axis, from the rest bend.
    const Eigen::Quaterniond bend =
        prior_.has_hinge ? Eigen::Quaterniond::FromTwoVectors(arm.fore_direction,
                                                              Eigen::AngleAxisd(flexion, arm.hinge_axis) * arm.upper_direction)
                         : elbow_rotation(arm, flexion);
    const double roll = prior_.forearm_rad[side] + prior_.roll_per_flexion[side] * flexion;
    const Eigen::Quaterniond elbow = bend * Eigen::Quaterniond(Eigen::AngleAxisd(roll, arm.fore_direction));
    const Eigen::Vector3d elbow_m = arm.shoulder_m + arm.upper_length_m * d;
    const Eigen::Vector3d fore_direction = shoulder * (elbow * arm.fore_direction);
    const Eigen::Vector3d hand_end_m = elbow_m + (k_arm_axis_end_m - arm.upper_length_m) * fore_direction;
    if (!grid_.clear_segment(arm.shoulder_m + k_arm_axis_start_m * d, elbow_m) || !grid_.clear_segment(elbow_m, hand_end_m))
      return std::nullopt;
    return BuiltArm{shoulder, elbow, {{arm.shoulder_m, elbow_m}, {elbow_m, hand_end_m}}};
  }

  // The arms must not pass through each other (hands may meet: clearance between axes only).
  bool apart(const BuiltArm& left, const BuiltArm& right) const {
    for (const Segment& a : left.axes)
      for (const Segment& b : right.axes)
        if (segment_distance_m(a, b) < contact_.arm_arm_clearance_m) return false;
    return true;
  }

  // One candidate of both arms, each drawn uniformly or near the clips': true, with the draws and
  // their arms, if both keep the rules. The same number of draws per arm whatever is rejected, so
  // poses depend only on the seed.
  bool draw_both(Random& random, const NearClips* near, ArmDraw (&draws)[2], BuiltArm (&built)[2]) const {
    bool ok = true;
    for (int side = 0; side < 2; ++side) {
      draws[side] = near != nullptr ? draw_near(random, near->arms[side], near->jitter_rad) : draw_uniform(random, side);
      if (!ok) continue;
      const std::optional<BuiltArm> arm = build(side, draws[side]);
      ok = arm.has_value();
      if (ok) built[side] = *arm;
    }
    return ok && apart(built[0], built[1]);
  }

  // The rest pose with both arms.
  Pose pose(const BuiltArm& left, const BuiltArm& right) const {
    Pose pose = rest_pose(body_.skeleton);
    const BuiltArm* built[2] = {&left, &right};
    for (int side = 0; side < 2; ++side) {
      pose.local_rotation[static_cast<size_t>(arms_[side].shoulder)] = built[side]->shoulder;
      pose.local_rotation[static_cast<size_t>(arms_[side].elbow)] = built[side]->elbow;
    }
    return pose;
  }

 private:
  static Arm rest_side(const std::string& spec, const Body& body, const std::string& side) {
    return rest_arm(body, rest_heads_m(body.skeleton), side, "spec '" + spec + "': body " + body.source_path);
  }

  const Body& body_;
  ElbowPrior prior_;
  TwistRange twist_range_;
  ArmContact contact_;
  Arm arms_[2];
  ClearanceGrid grid_;
};

PoseSet sample_upper_body(const std::string& spec, const SizeAndSeed& size, const ArmSampler& sampler, const NearClips* near) {
  PoseSet set = sampler.empty_set(spec);
  Random random(size.seed);
  ArmDraw draws[2];
  BuiltArm built[2];
  for (int64_t attempt = 0; static_cast<int32_t>(set.poses.size()) < size.count; ++attempt) {
    if (attempt >= attempt_limit(size.count)) throw Error("spec '" + spec + "': too few collision-free arm poses");
    if (!sampler.draw_both(random, near, draws, built)) continue;
    set.poses.push_back(sampler.pose(built[0], built[1]));
    set.kept_fraction = static_cast<double>(set.poses.size()) / static_cast<double>(attempt + 1);
  }
  return set;
}

// upper-body-sweep's timing: 30 Hz frames; each segment's speed log-uniform in 20..240°/s, so
// slow and fast; at a keypose a hold of up to 0.5 s.
constexpr double k_sweep_frame_time_s = 1.0 / 30.0;
constexpr double k_sweep_speed_lo_rad_s = 20.0 * k_pi / 180.0;
constexpr double k_sweep_speed_hi_rad_s = 240.0 * k_pi / 180.0;
constexpr double k_sweep_hold_max_s = 0.5;
// No joint turns more in a frame than the fastest speed allows: the eased peak of a fast segment
// would, and near the swing's singularity (the arm opposite its rest direction) a slow direction
// change spins the shoulder fast.
constexpr double k_sweep_max_turn_rad = k_sweep_speed_hi_rad_s * k_sweep_frame_time_s;
// How often a frame's step may be shortened to keep k_sweep_max_turn_rad before the segment is
// abandoned, and how many new segments (or keypose draws) an arm may try in one frame.
constexpr int k_sweep_slowdowns = 4;
constexpr int k_sweep_attempts = 200;
// Waypoints an arm may take around an obstacle towards one keypose.
constexpr int32_t k_sweep_detours = 3;

// One arm of upper-body-sweep: where it is, the keypose it heads for, and the segment it moves
// along, from `from` to `to` (the goal, or a detour's waypoint).
struct ArmSweep {
  ArmDraw at;
  BuiltArm built;
  ArmDraw goal, from, to;
  bool to_goal = false, blocked = false;  // blocked: the segment was abandoned
  int32_t detours_left = 0;
  double phase = 1;       // 0..1 along the segment; 1: reached or abandoned, draw the next
  double phase_step = 0;  // per frame, at the segment's speed
  int32_t hold_after = 0, hold_frames = 0;
};

// The arm a fraction s of the way from a to b: the direction along the great circle, the twist
// and the flexion linearly (each stays in its range, which is an interval).
ArmDraw between(const ArmDraw& a, const ArmDraw& b, double s) {
  const Eigen::Vector3d normal = a.direction.cross(b.direction);
  const double angle = std::atan2(normal.norm(), a.direction.dot(b.direction));
  const Eigen::Vector3d axis = normal.norm() > 1e-12 ? normal.normalized() : a.direction.unitOrthogonal();
  return {Eigen::AngleAxisd(s * angle, axis) * a.direction, a.twist_rad + s * (b.twist_rad - a.twist_rad),
          a.flexion_rad + s * (b.flexion_rad - a.flexion_rad)};
}

double smoothstep(double u) { return u * u * (3.0 - 2.0 * u); }

// A keypose drawn uniformly over the arm's reachable space (alone: the other arm moves on); false
// if no draw passes.
bool draw_keypose(const ArmSampler& sampler, Random& random, int side, ArmDraw& out) {
  for (int attempt = 0; attempt < k_sweep_attempts; ++attempt) {
    out = sampler.draw_uniform(random, side);
    if (sampler.build(side, out).has_value()) return true;
  }
  return false;
}

// A new segment from where the arm is: to a new goal, or, when the way to the goal was blocked, to
// a random waypoint and from there to the goal again (up to k_sweep_detours times), so that goals
// behind obstacles such as the head are reached too. False if no keypose can be drawn.
bool start_segment(const ArmSampler& sampler, Random& random, int side, ArmSweep& arm) {
  if ((arm.to_goal && !arm.blocked) || arm.detours_left == 0) {
    if (!draw_keypose(sampler, random, side, arm.goal)) return false;
    arm.to = arm.goal;
    arm.to_goal = true;
    arm.detours_left = k_sweep_detours;
  } else if (!arm.blocked) {
    arm.to = arm.goal;
    arm.to_goal = true;
  } else {
    if (!draw_keypose(sampler, random, side, arm.to)) return false;
    arm.to_goal = false;
    --arm.detours_left;
  }
  arm.blocked = false;
  const double speed = k_sweep_speed_lo_rad_s * std::pow(k_sweep_speed_hi_rad_s / k_sweep_speed_lo_rad_s, random.uniform());
  const double change = std::max({std::acos(std::clamp(arm.at.direction.dot(arm.to.direction), -1.0, 1.0)),
                                  std::abs(arm.to.twist_rad - arm.at.twist_rad), std::abs(arm.to.flexion_rad - arm.at.flexion_rad)});
  // The drawn speed is the mean over the segment; the smoothstep's peak, 1.5 times it, is kept to
  // k_sweep_max_turn_rad per frame (advance_arm).
  const double frames = std::max(2.0, std::ceil(change / speed / k_sweep_frame_time_s));
  arm.from = arm.at;
  arm.phase = 0;
  arm.phase_step = 1.0 / frames;
  arm.hold_after = static_cast<int32_t>(random.uniform(0.0, k_sweep_hold_max_s) / k_sweep_frame_time_s);
  return true;
}

// One frame on for one arm, the other standing at `other`: along its segment, or from where it was
// last valid along a new one when the step would break a rule. False if it cannot move.
bool advance_arm(const ArmSampler& sampler, Random& random, int side, ArmSweep& arm, const BuiltArm& other) {
  if (arm.hold_frames > 0) {
    --arm.hold_frames;
    return true;
  }
  for (int attempt = 0; attempt < k_sweep_attempts; ++attempt) {
    if (arm.phase >= 1.0 && !start_segment(sampler, random, side, arm)) return false;
    double u = std::min(1.0, arm.phase + arm.phase_step);
    for (int slowdown = 0; slowdown <= k_sweep_slowdowns; ++slowdown) {
      const ArmDraw next = between(arm.from, arm.to, smoothstep(u));
      const std::optional<BuiltArm> built = sampler.build(side, next);
      if (!built || !sampler.apart(side == 0 ? *built : other, side == 0 ? other : *built)) break;
      const double turn = std::max(built->shoulder.angularDistance(arm.built.shoulder), built->elbow.angularDistance(arm.built.elbow));
      if (turn > k_sweep_max_turn_rad) {
        u = arm.phase + (u - arm.phase) * 0.9 * k_sweep_max_turn_rad / turn;
        continue;
      }
      arm.at = next;
      arm.built = *built;
      arm.phase = u;
      if (u >= 1.0) arm.hold_frames = arm.hold_after;
      return true;
    }
    // Abandoned: the arm stays where it was valid and turns to a new keypose.
    arm.phase = 1.0;
    arm.blocked = true;
  }
  return false;
}

// upper-body-sweep (pose_set.h): each arm moves on its own from keypose to keypose through the
// sampler's reachable space; every frame keeps the sampler's rules.
PoseSet sweep_upper_body(const std::string& spec, const SizeAndSeed& size, const ArmSampler& sampler) {
  PoseSet set = sampler.empty_set(spec);
  set.frame_time_s = k_sweep_frame_time_s;
  Random random(size.seed);
  ArmSweep arms[2];
  {
    ArmDraw draws[2];
    BuiltArm built[2];
    for (int64_t attempt = 0; !sampler.draw_both(random, nullptr, draws, built); ++attempt)
      if (attempt >= attempt_limit(1)) throw Error("spec '" + spec + "': no collision-free first pose");
    for (int side = 0; side < 2; ++side) {
      arms[side].at = draws[side];
      arms[side].built = built[side];
    }
  }
  set.poses.push_back(sampler.pose(arms[0].built, arms[1].built));
  for (int32_t frame = 1; frame < size.count; ++frame) {
    // The left arm steps clear of where the right arm stands, then the right clear of the left's
    // new place: standing still always passes, so both frames' pairs keep apart.
    for (int side = 0; side < 2; ++side) {
      if (!advance_arm(sampler, random, side, arms[side], arms[1 - side].built))
        throw Error("spec '" + spec + "': the " + (side == 0 ? "left" : "right") + " arm cannot move at frame " +
                    std::to_string(frame));
    }
    set.poses.push_back(sampler.pose(arms[0].built, arms[1].built));
  }
  return set;
}

enum class ClipElbowKind { kUniform, kNear, kSweep };

// "N:seed:FILE[:stride]" of upper-body-elbow and upper-body-sweep, and "N:seed:JITTER_DEG:FILE[:stride]"
// of upper-body-elbow-near (pose_set.h): the upper-body sampler with the clips' elbow hinge and
// their forearm roll as a line in the bend; near, its arms drawn around the clips' instead of
// uniformly; sweep, a motion through the same reachable space.
PoseSet clip_elbow_set(const std::string& spec, const std::string& rest, const Body& body, ClipElbowKind kind) {
  const bool near_clips = kind == ClipElbowKind::kNear;
  const char* name = near_clips ? "upper-body-elbow-near" : kind == ClipElbowKind::kSweep ? "upper-body-sweep" : "upper-body-elbow";
  const SizedClipSpec parsed = parse_sized_clip_spec(spec, rest, name, near_clips);
  const PoseSet clips = select_joints(bvh_set(spec, parsed.file, body), upper_body_joints(), body);
  const std::string context = "spec '" + spec + "': body " + body.source_path;
  const ElbowPrior prior = fit_elbow_prior(spec, clips, body, context);
  NearClips near;
  if (near_clips) {
    const std::vector<Eigen::Vector3d> heads = rest_heads_m(body.skeleton);
    near.jitter_rad = parsed.jitter_deg * k_pi / 180.0;
    for (int side = 0; side < 2; ++side) {
      const Arm arm = rest_arm(body, heads, side == 0 ? "L" : "R", context);
      for (const Pose& p : clips.poses) {
        // The sampler's own terms (ArmSampler::build): the swing's direction, the twist about the
        // rest upper arm behind it, and the forearm's angle from straight in the upper arm's frame.
        const Eigen::Quaterniond s = p.local_rotation[static_cast<size_t>(arm.shoulder)];
        near.arms[side].push_back({s * arm.upper_direction, twist_about(s, arm.upper_direction),
                                   elbow_bend_rad(arm, p.local_rotation[static_cast<size_t>(arm.elbow)])});
      }
    }
  }
  const ArmSampler sampler(spec, body, prior, k_clip_twist_range, k_clip_arm_contact);
  if (kind == ClipElbowKind::kSweep) return sweep_upper_body(spec, parsed.size, sampler);
  return sample_upper_body(spec, parsed.size, sampler, near_clips ? &near : nullptr);
}

}  // namespace

PoseSet upper_body_set(const std::string& spec, const SizeAndSeed& size, const Body& body) {
  return sample_upper_body(spec, size, ArmSampler(spec, body, ElbowPrior{}, k_twist_range, k_arm_contact), nullptr);
}

PoseSet upper_body_elbow_set(const std::string& spec, const std::string& rest, const Body& body) {
  return clip_elbow_set(spec, rest, body, ClipElbowKind::kUniform);
}

PoseSet upper_body_elbow_near_set(const std::string& spec, const std::string& rest, const Body& body) {
  return clip_elbow_set(spec, rest, body, ClipElbowKind::kNear);
}

PoseSet upper_body_sweep_set(const std::string& spec, const std::string& rest, const Body& body) {
  return clip_elbow_set(spec, rest, body, ClipElbowKind::kSweep);
}

}  // namespace mocap::sim
