#include <mocap/sim/pose_set.h>

#include <mocap/sim/error.h>
#include <mocap/sim/retarget.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <limits>
#include <random>

#include <Eigen/Eigenvalues>

namespace mocap::sim {
namespace {

constexpr double k_pi = 3.14159265358979323846;
constexpr double k_arm_axis_start_m = 0.12;   // from the shoulder: closer in, the arm meets the torso anyway
constexpr double k_arm_axis_end_m = 0.64;     // shoulder to fingertips, elbow straight
constexpr double k_arm_clearance_m = 0.045;
constexpr double k_axis_step_m = 0.01;
constexpr double k_twist_limit_rad = 60.0 * k_pi / 180.0;
// The left upper arm's twist range; the right arm's is its mirror image, [-hi, -lo].
struct TwistRange {
  double lo_rad, hi_rad;
};
constexpr TwistRange k_twist_range{-k_twist_limit_rad, k_twist_limit_rad};
// upper-body-elbow's (protocol B's) range: -60..90° on the left, -90..60° on the right. The clips
// twist up to 90° (cmu_02_10: 42 % of its right arm's frames beyond 60°), mostly the way their
// mean leans (left +18..+39°, right -11..-49° in seven of the eight). Chosen by leaving one train
// clip out of training at a time, over ±60°, ±90° and this (docs/protocol_b.md, session 6).
constexpr TwistRange k_clip_twist_range{-60.0 * k_pi / 180.0, 90.0 * k_pi / 180.0};
constexpr double k_elbow_flexion_max_rad = 145.0 * k_pi / 180.0;
// Shoulder swing cone for upper-body: around the horizontal lateral-forward axis, wide enough for
// arms up, down, forward and across the chest, excluding directions straight behind the back.
constexpr double k_swing_cone_half_angle_rad = 120.0 * k_pi / 180.0;
constexpr int32_t k_max_set_size = 10'000'000;
// How near the arm axes may come to the rest of the body (non-arm vertices) and to each other.
struct ArmContact {
  // false: every axis point keeps the grid's clearance (k_arm_clearance_m) from every non-arm
  // vertex. true: an axis point may come as near as it likes but lie at most depth_m below the
  // skin (signed along the normal of the nearest vertex within that clearance).
  bool signed_depth;
  double depth_m;
  // Two arm axes closer than this would put one limb inside the other.
  double arm_arm_clearance_m;
};
// The sampled sets' rule: arms clear of the body by about an arm's radius, axes two forearm radii
// apart.
constexpr ArmContact k_arm_contact{false, 0.0, 0.08};
// upper-body-elbow's (protocol B's) rule, from the train clips (docs/protocol_b.md, session 7):
// their arms rest on the body, so 52 % of their frames failed the rule above (cmu_13_29 0.7 %,
// cmu_02_10 91 %, cmu_12_03 100 %). Their upper-arm axes stay outside the skin, their forearm
// and hand axes lie at most 2.1 cm below it in 99 % of arm frames (4.1 cm at most), and in 99 %
// of frames the two arms stay 3.5 cm apart. 2.5 and 3 cm keep 97.5 % of the frames (all of seven
// clips; cmu_02_10 loses 12 %: elbows bent past 145°, forearms deeper than 2.5 cm, hands that
// meet). Chosen over the rule above by leaving one train clip out at a time.
constexpr ArmContact k_clip_arm_contact{true, 0.025, 0.03};

struct Segment {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
};

// Closest distance between two segments (Ericson, Real-Time Collision Detection, 5.1.9).
double segment_distance_m(const Segment& p, const Segment& q) {
  const Eigen::Vector3d d1 = p.b - p.a, d2 = q.b - q.a, r = p.a - q.a;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= 1e-18 && e <= 1e-18) return r.norm();
  if (a <= 1e-18) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-18) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-18 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p.a + s * d1) - (q.a + t * d2)).norm();
}

// Uniform doubles from the raw 64-bit engine output (not std::uniform_real_distribution, whose
// algorithm the standard leaves open), so a seed gives the same set with any standard library.
class Random {
 public:
  explicit Random(uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  Eigen::Vector3d direction() {
    const double z = uniform(-1.0, 1.0);
    const double phi = uniform(0.0, 2.0 * k_pi);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    return {r * std::cos(phi), r * std::sin(phi), z};
  }

 private:
  std::mt19937_64 engine_;
};

// Non-arm vertices at rest (with their normals) in a uniform grid with cells of the clearance
// size, so a point's test looks at 27 cells.
class ClearanceGrid {
 public:
  ClearanceGrid(const ArmObstacles& obstacles, double clearance_m, const ArmContact& contact)
      : cell_m_(clearance_m), clearance_m_(clearance_m), contact_(contact) {
    const std::vector<Eigen::Vector3d>& points = obstacles.points;
    lo_ = Eigen::Vector3d::Constant(std::numeric_limits<double>::max());
    Eigen::Vector3d hi = -lo_;
    for (const auto& p : points) {
      lo_ = lo_.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    for (int a = 0; a < 3; ++a) size_[a] = std::max(1, static_cast<int>(std::ceil((hi[a] - lo_[a]) / cell_m_)) + 1);
    cells_.resize(static_cast<size_t>(size_[0]) * static_cast<size_t>(size_[1]) * static_cast<size_t>(size_[2]));
    for (size_t i = 0; i < points.size(); ++i) cells_[cell_index(cell_of(points[i]))].push_back({points[i], obstacles.normals[i]});
  }
  // Whether an axis point keeps the rule (ArmContact).
  bool clear(const Eigen::Vector3d& q) const {
    const Vertex* nearest = nullptr;
    double best = clearance_m_ * clearance_m_;
    const Eigen::Vector3i c = cell_of(q);
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const Eigen::Vector3i n = c + Eigen::Vector3i(dx, dy, dz);
          if ((n.array() < 0).any() || n[0] >= size_[0] || n[1] >= size_[1] || n[2] >= size_[2]) continue;
          for (const Vertex& v : cells_[cell_index(n)]) {
            const double d = (v.point - q).squaredNorm();
            if (d >= best) continue;
            if (!contact_.signed_depth) return false;
            best = d;
            nearest = &v;
          }
        }
      }
    }
    // Farther than the clearance from every vertex: outside, or (for a segment that starts
    // outside) never reached without passing nearer first.
    return nearest == nullptr || (q - nearest->point).dot(nearest->normal) >= -contact_.depth_m;
  }
  // Whether the segment a -> b (sampled every k_axis_step_m) keeps its clearance.
  bool clear_segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    const double length = (b - a).norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(length / k_axis_step_m)));
    for (int i = 0; i <= steps; ++i) {
      if (!clear(a + (b - a) * (static_cast<double>(i) / steps))) return false;
    }
    return true;
  }

 private:
  Eigen::Vector3i cell_of(const Eigen::Vector3d& p) const {
    return ((p - lo_) / cell_m_).array().floor().cast<int>();
  }
  size_t cell_index(const Eigen::Vector3i& c) const {
    return (static_cast<size_t>(c[2]) * static_cast<size_t>(size_[1]) + static_cast<size_t>(c[1])) * static_cast<size_t>(size_[0]) +
           static_cast<size_t>(c[0]);
  }
  struct Vertex {
    Eigen::Vector3d point, normal;
  };
  double cell_m_;
  double clearance_m_;
  ArmContact contact_;
  Eigen::Vector3d lo_;
  int size_[3] = {1, 1, 1};
  std::vector<std::vector<Vertex>> cells_;
};

// One arm's rest geometry.
struct Arm {
  int32_t shoulder = -1;   // upperarm01.X
  int32_t elbow = -1;      // lowerarm01.X
  Eigen::Vector3d shoulder_m, elbow_m;
  Eigen::Vector3d upper_direction;   // rest, unit
  Eigen::Vector3d fore_direction;    // rest, unit (bent by rest_flexion_rad)
  Eigen::Vector3d hinge_axis;        // unit, upper × forearm at rest: +angle flexes the elbow
  double rest_flexion_rad = 0;
  double upper_length_m = 0;
};

Arm rest_arm(const Body& body, const std::vector<Eigen::Vector3d>& heads, const std::string& side, const std::string& context) {
  Arm arm;
  arm.shoulder = body.skeleton.require("upperarm01." + side, context);
  arm.elbow = body.skeleton.require("lowerarm01." + side, context);
  const int32_t wrist = body.skeleton.require("wrist." + side, context);
  arm.shoulder_m = heads[static_cast<size_t>(arm.shoulder)];
  arm.elbow_m = heads[static_cast<size_t>(arm.elbow)];
  const Eigen::Vector3d upper = arm.elbow_m - arm.shoulder_m;
  const Eigen::Vector3d fore = heads[static_cast<size_t>(wrist)] - arm.elbow_m;
  arm.upper_length_m = upper.norm();
  arm.upper_direction = upper.normalized();
  arm.fore_direction = fore.normalized();
  arm.hinge_axis = upper.cross(fore).normalized();
  arm.rest_flexion_rad = std::atan2(upper.cross(fore).norm(), upper.dot(fore));
  return arm;
}

// Elbow local rotation for a flexion angle (0 = straight). The rest pose is flexed by
// rest_flexion_rad, and at rest the joint frames are world-aligned, so the hinge axis is the same
// in the upper arm's frame.
Eigen::Quaterniond elbow_rotation(const Arm& arm, double flexion_rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(flexion_rad - arm.rest_flexion_rad, arm.hinge_axis));
}

// An elbow's bend from straight: the angle between the upper arm and the forearm that the elbow's
// local rotation turns (in the upper arm's frame), the sampler's flexion.
double elbow_bend_rad(const Arm& arm, const Eigen::Quaterniond& elbow) {
  return std::acos(std::clamp((elbow * arm.fore_direction).dot(arm.upper_direction), -1.0, 1.0));
}

struct SizeAndSeed {
  int32_t count = 0;
  uint64_t seed = 1;
};

bool parse_unsigned(const std::string& s, uint64_t& out) {
  if (s.empty() || s.size() > 19) return false;
  out = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    out = out * 10 + static_cast<uint64_t>(c - '0');
  }
  return true;
}

SizeAndSeed parse_size_and_seed(const std::string& spec, const std::string& rest) {
  const size_t colon = rest.find(':');
  const std::string n_text = rest.substr(0, colon);
  uint64_t n = 0;
  if (!parse_unsigned(n_text, n) || n == 0 || n > static_cast<uint64_t>(k_max_set_size)) {
    throw Error("spec '" + spec + "': N must be an integer in 1.." + std::to_string(k_max_set_size) + ", got '" + n_text + "'");
  }
  SizeAndSeed out;
  out.count = static_cast<int32_t>(n);
  if (colon != std::string::npos) {
    const std::string seed_text = rest.substr(colon + 1);
    if (!parse_unsigned(seed_text, out.seed)) {
      throw Error("spec '" + spec + "': seed must be a non-negative integer, got '" + seed_text + "'");
    }
  }
  return out;
}

// "N:seed[:JITTER_DEG]:FILE[:stride]" (kind names the spec in errors; with_jitter, the field is
// there): the sets drawn around clips.
struct SizedClipSpec {
  SizeAndSeed size;
  double jitter_deg = 0;
  std::string file;  // FILE[:stride], for bvh_set
};

SizedClipSpec parse_sized_clip_spec(const std::string& spec, const std::string& rest, const std::string& kind,
                                    bool with_jitter) {
  const std::string expected = "expected " + kind + ":N:seed:" + (with_jitter ? "JITTER_DEG:" : "") + "FILE[:stride]";
  // Each field ends at a ':'; a missing one names the field that should follow.
  size_t begin = 0;
  const auto field = [&](const char* next) {
    const size_t colon = rest.find(':', begin);
    if (colon == std::string::npos) throw Error("spec '" + spec + "': " + expected + ", no " + next);
    const std::string text = rest.substr(begin, colon - begin);
    begin = colon + 1;
    return text;
  };
  const std::string n_text = field("seed");
  const std::string seed_text = field(with_jitter ? "JITTER_DEG" : "FILE");
  SizedClipSpec out;
  out.size = parse_size_and_seed(spec, n_text + ":" + seed_text);
  if (with_jitter) {
    const std::string jitter_text = field("FILE");
    char* end = nullptr;
    out.jitter_deg = std::strtod(jitter_text.c_str(), &end);
    if (jitter_text.empty() || end != jitter_text.c_str() + jitter_text.size() || !(out.jitter_deg >= 0) || out.jitter_deg > 90)
      throw Error("spec '" + spec + "': JITTER_DEG must be a number in 0..90, got '" + jitter_text + "'");
  }
  out.file = rest.substr(begin);
  return out;
}

int64_t attempt_limit(int32_t count) { return 1000 * static_cast<int64_t>(count) + 10000; }

PoseSet left_arm_set(const std::string& spec, const SizeAndSeed& size, const Body& body) {
  const std::vector<Eigen::Vector3d> heads = rest_heads_m(body.skeleton);
  const std::string context = "spec '" + spec + "': body " + body.source_path;
  const Arm arm = rest_arm(body, heads, "L", context);
  const ClearanceGrid grid(arm_obstacles(body, {arm.shoulder}), k_arm_clearance_m, k_arm_contact);
  Pose base = rest_pose(body.skeleton);
  base.local_rotation[static_cast<size_t>(arm.elbow)] = elbow_rotation(arm, 0.0);

  PoseSet set;
  set.spec = spec;
  set.active_joints = {body.skeleton.names[static_cast<size_t>(arm.shoulder)]};
  Random random(size.seed);
  for (int64_t attempt = 0; static_cast<int32_t>(set.poses.size()) < size.count; ++attempt) {
    if (attempt >= attempt_limit(size.count)) throw Error("spec '" + spec + "': too few collision-free arm directions");
    const Eigen::Vector3d d = random.direction();
    if (!grid.clear_segment(arm.shoulder_m + k_arm_axis_start_m * d, arm.shoulder_m + k_arm_axis_end_m * d)) continue;
    Pose pose = base;
    pose.local_rotation[static_cast<size_t>(arm.shoulder)] = Eigen::Quaterniond::FromTwoVectors(arm.upper_direction, d);
    set.poses.push_back(std::move(pose));
    set.kept_fraction = static_cast<double>(set.poses.size()) / static_cast<double>(attempt + 1);
  }
  return set;
}

// A smooth left-arm motion for live runs (30 Hz): the arm direction walks over the same
// collision-free part of the sphere as left_arm_set at about 45 deg/s, turning gently; where the
// next step would enter the body it turns away. The seed makes the path reproducible.
PoseSet left_arm_motion_set(const std::string& spec, const SizeAndSeed& size, const Body& body) {
  constexpr double k_step_rad = 1.5 * k_pi / 180.0;       // per frame at 30 Hz
  constexpr double k_turn_rad = 12.0 * k_pi / 180.0;      // largest heading change per frame
  constexpr int k_turn_attempts = 64;
  const std::vector<Eigen::Vector3d> heads = rest_heads_m(body.skeleton);
  const std::string context = "spec '" + spec + "': body " + body.source_path;
  const Arm arm = rest_arm(body, heads, "L", context);
  const ClearanceGrid grid(arm_obstacles(body, {arm.shoulder}), k_arm_clearance_m, k_arm_contact);
  const auto clear = [&](const Eigen::Vector3d& d) {
    return grid.clear_segment(arm.shoulder_m + k_arm_axis_start_m * d, arm.shoulder_m + k_arm_axis_end_m * d);
  };
  Pose base = rest_pose(body.skeleton);
  base.local_rotation[static_cast<size_t>(arm.elbow)] = elbow_rotation(arm, 0.0);

  PoseSet set;
  set.spec = spec;
  set.frame_time_s = 1.0 / 30.0;
  set.active_joints = {body.skeleton.names[static_cast<size_t>(arm.shoulder)]};
  Random random(size.seed);
  Eigen::Vector3d d = random.direction();
  for (int64_t attempt = 0; !clear(d); ++attempt) {
    if (attempt >= attempt_limit(1)) throw Error("spec '" + spec + "': no collision-free arm direction");
    d = random.direction();
  }
  Eigen::Vector3d heading = d.unitOrthogonal();
  for (int32_t frame = 0; frame < size.count; ++frame) {
    Pose pose = base;
    pose.local_rotation[static_cast<size_t>(arm.shoulder)] = Eigen::Quaterniond::FromTwoVectors(arm.upper_direction, d);
    set.poses.push_back(std::move(pose));
    bool moved = false;
    for (int t = 0; t < k_turn_attempts && !moved; ++t) {
      // Gentle turns first; after a few failures any heading, so a corner never traps the path.
      const double limit = t < 8 ? k_turn_rad : k_pi;
      const Eigen::Vector3d turned = Eigen::AngleAxisd(random.uniform(-limit, limit), d) * heading;
      const Eigen::Vector3d next = Eigen::AngleAxisd(k_step_rad, d.cross(turned).normalized()) * d;
      if (!clear(next)) continue;
      heading = (turned - turned.dot(next) * next).normalized();
      d = next.normalized();
      moved = true;
    }
    if (!moved) throw Error("spec '" + spec + "': the arm path is trapped at frame " + std::to_string(frame));
  }
  set.kept_fraction = 1.0;
  return set;
}

// Per side (0 = L, 1 = R), what the clips say about the elbow (upper-body-elbow): the forearm's
// roll about its own axis and, with has_hinge, the hinge axis. The roll is a line in the flexion,
// forearm_rad + roll_per_flexion · flexion: the clips' elbows turn about an axis oblique to the
// rest forearm, so the twist their turn carries about it grows with the bend (the train clips: a
// line to 0.4–0.6° rms, r = 1.00, about 0.15° per degree of bend).
struct ElbowPrior {
  double forearm_rad[2] = {0, 0};
  double roll_per_flexion[2] = {0, 0};
  bool has_hinge = false;
  Eigen::Vector3d hinge_axis[2];  // per side, replaces Arm::hinge_axis when has_hinge
};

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

PoseSet upper_body_set(const std::string& spec, const SizeAndSeed& size, const Body& body,
                       const ElbowPrior& prior = ElbowPrior{}, const TwistRange& twist_range = k_twist_range,
                       const ArmContact& contact = k_arm_contact, const NearClips* near = nullptr) {
  const std::vector<Eigen::Vector3d> heads = rest_heads_m(body.skeleton);
  const std::string context = "spec '" + spec + "': body " + body.source_path;
  Arm arms[2] = {rest_arm(body, heads, "L", context), rest_arm(body, heads, "R", context)};
  if (prior.has_hinge)
    for (int side = 0; side < 2; ++side) arms[side].hinge_axis = prior.hinge_axis[side];
  const ClearanceGrid grid(arm_obstacles(body, {arms[0].shoulder, arms[1].shoulder}), k_arm_clearance_m, contact);

  PoseSet set;
  set.spec = spec;
  for (const Arm& arm : arms) {
    set.active_joints.push_back(body.skeleton.names[static_cast<size_t>(arm.shoulder)]);
    set.active_joints.push_back(body.skeleton.names[static_cast<size_t>(arm.elbow)]);
  }
  Random random(size.seed);
  for (int64_t attempt = 0; static_cast<int32_t>(set.poses.size()) < size.count; ++attempt) {
    if (attempt >= attempt_limit(size.count)) throw Error("spec '" + spec + "': too few collision-free arm poses");
    Pose pose = rest_pose(body.skeleton);
    bool ok = true;
    Segment axes[2][2];  // per arm: upper arm, forearm + hand
    for (int side = 0; side < 2; ++side) {
      const Arm& arm = arms[side];
      // The same number of draws per arm whatever is rejected, so poses depend only on the seed.
      const ArmDraw draw = near != nullptr ? draw_near(random, near->arms[side], near->jitter_rad)
                                           : ArmDraw{random.direction(),
                                                     side == 0 ? random.uniform(twist_range.lo_rad, twist_range.hi_rad)
                                                               : random.uniform(-twist_range.hi_rad, -twist_range.lo_rad),
                                                     random.uniform(0.0, k_elbow_flexion_max_rad)};
      const Eigen::Vector3d& d = draw.direction;
      const double twist = draw.twist_rad, flexion = draw.flexion_rad;
      if (!ok) continue;
      const Eigen::Vector3d lateral = Eigen::Vector3d(arm.upper_direction.x() > 0 ? 1.0 : -1.0, 0.0, 1.0).normalized();
      if (std::acos(std::clamp(d.dot(lateral), -1.0, 1.0)) > k_swing_cone_half_angle_rad) {
        ok = false;
        continue;
      }
      const Eigen::Quaterniond shoulder = Eigen::Quaterniond::FromTwoVectors(arm.upper_direction, d) *
                                          Eigen::Quaterniond(Eigen::AngleAxisd(twist, arm.upper_direction));
      // The forearm's twist turns it about itself: its direction, and so the collision test, stay.
      // With the clips' hinge the forearm bends from straight about it (the rest forearm is off
      // that plane); otherwise about the rest geometry's axis, from the rest bend.
      const Eigen::Quaterniond bend =
          prior.has_hinge ? Eigen::Quaterniond::FromTwoVectors(arm.fore_direction,
                                                               Eigen::AngleAxisd(flexion, arm.hinge_axis) * arm.upper_direction)
                          : elbow_rotation(arm, flexion);
      const double roll = prior.forearm_rad[side] + prior.roll_per_flexion[side] * flexion;
      const Eigen::Quaterniond elbow = bend * Eigen::Quaterniond(Eigen::AngleAxisd(roll, arm.fore_direction));
      const Eigen::Vector3d elbow_m = arm.shoulder_m + arm.upper_length_m * d;
      const Eigen::Vector3d fore_direction = shoulder * (elbow * arm.fore_direction);
      const Eigen::Vector3d hand_end_m = elbow_m + (k_arm_axis_end_m - arm.upper_length_m) * fore_direction;
      if (!grid.clear_segment(arm.shoulder_m + k_arm_axis_start_m * d, elbow_m) || !grid.clear_segment(elbow_m, hand_end_m)) {
        ok = false;
        continue;
      }
      pose.local_rotation[static_cast<size_t>(arm.shoulder)] = shoulder;
      pose.local_rotation[static_cast<size_t>(arm.elbow)] = elbow;
      axes[side][0] = {arm.shoulder_m, elbow_m};
      axes[side][1] = {elbow_m, hand_end_m};
    }
    // The arms must not pass through each other (hands may meet: clearance between axes only).
    for (int a = 0; a < 2 && ok; ++a) {
      for (int b = 0; b < 2 && ok; ++b) ok = segment_distance_m(axes[0][a], axes[1][b]) >= contact.arm_arm_clearance_m;
    }
    if (ok) {
      set.poses.push_back(std::move(pose));
      set.kept_fraction = static_cast<double>(set.poses.size()) / static_cast<double>(attempt + 1);
    }
  }
  return set;
}

// FILE, or every file matching a '*' pattern in its last path component, in name order.
std::vector<std::string> clip_files(const std::string& spec, const std::string& file) {
  const std::filesystem::path path(file);
  const std::string pattern = path.filename().string();
  if (file.find('*') < file.size() - pattern.size()) throw Error("spec '" + spec + "': '*' only in the last path component");
  const size_t star = pattern.find('*');
  if (star == std::string::npos) return {file};
  if (pattern.find('*', star + 1) != std::string::npos) throw Error("spec '" + spec + "': at most one '*' in a file name");
  const std::string prefix = pattern.substr(0, star), suffix = pattern.substr(star + 1);
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  std::vector<std::string> files;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() >= prefix.size() + suffix.size() && name.compare(0, prefix.size(), prefix) == 0 &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0 && it->is_regular_file())
      files.push_back((dir / name).string());
  }
  if (ec) throw Error("spec '" + spec + "': cannot list " + dir.string() + ": " + ec.message());
  if (files.empty()) throw Error("spec '" + spec + "': no file matches '" + file + "'");
  std::sort(files.begin(), files.end());
  return files;
}

PoseSet bvh_set(const std::string& spec, const std::string& rest, const Body& body) {
  std::string file = rest;
  int32_t stride = 1;
  const size_t colon = rest.find_last_of(':');
  if (colon != std::string::npos) {
    uint64_t s = 0;
    const std::string stride_text = rest.substr(colon + 1);
    if (!parse_unsigned(stride_text, s) || s == 0 || s > 1'000'000) {
      throw Error("spec '" + spec + "': stride must be a positive integer, got '" + stride_text + "'");
    }
    stride = static_cast<int32_t>(s);
    file = rest.substr(0, colon);
  }
  if (file.empty()) throw Error("spec '" + spec + "': no BVH file named");
  RetargetOptions options;
  options.pin_root_translation = true;
  options.pin_root_rotation = true;
  PoseSet set;
  set.spec = spec;
  bool first = true;
  for (const std::string& path : clip_files(spec, file)) {
    const Retargeter retargeter(read_bvh(path), body, options);
    const double frame_time_s = retargeter.frame_time_s() * stride;
    set.frame_time_s = first || set.frame_time_s == frame_time_s ? frame_time_s : 0.0;
    for (int32_t f = 0; f < retargeter.frame_count(); f += stride) set.poses.push_back(retargeter.pose(f));
    if (first) {
      for (int32_t j : retargeter.mapped_body_joints()) {
        if (body.skeleton.parent[static_cast<size_t>(j)] >= 0) set.active_joints.push_back(body.skeleton.names[static_cast<size_t>(j)]);
      }
    }
    first = false;
  }
  return set;
}

// Left-right mirror image of the arms (the body is symmetric about x = 0 and its joint frames are
// world-aligned at rest, so the mirror of a local rotation R is M R M with M = diag(-1, 1, 1), in
// quaternions (w, x, -y, -z)); each side gets the other's mirrored rotation.
void mirror_upper_body(PoseSet& set, const Body& body) {
  const auto mirrored = [](const Eigen::Quaterniond& q) { return Eigen::Quaterniond(q.w(), q.x(), -q.y(), -q.z()); };
  const std::string context = "spec '" + set.spec + "': body " + body.source_path;
  const size_t pairs[2][2] = {
      {static_cast<size_t>(body.skeleton.require("upperarm01.L", context)), static_cast<size_t>(body.skeleton.require("upperarm01.R", context))},
      {static_cast<size_t>(body.skeleton.require("lowerarm01.L", context)), static_cast<size_t>(body.skeleton.require("lowerarm01.R", context))}};
  for (Pose& pose : set.poses) {
    for (const auto& pair : pairs) {
      const Eigen::Quaterniond left = pose.local_rotation[pair[0]];
      pose.local_rotation[pair[0]] = mirrored(pose.local_rotation[pair[1]]);
      pose.local_rotation[pair[1]] = mirrored(left);
    }
  }
}

// What the clips of upper-body-elbow[-near] say about each elbow: the hinge and the roll line.
ElbowPrior fit_elbow_prior(const std::string& spec, const PoseSet& clips, const Body& body, const std::string& context) {
  const std::vector<Eigen::Vector3d> heads = rest_heads_m(body.skeleton);
  ElbowPrior prior;
  prior.has_hinge = true;
  for (int side = 0; side < 2; ++side) {
    const Arm arm = rest_arm(body, heads, side == 0 ? "L" : "R", context);
    // The clips' hinge: their forearm directions v (upper arm's frame) lie in one plane through
    // the elbow, so the hinge is its normal, the direction of least Σ v vᵀ; it is kept square to
    // the upper arm (a bone's hinge) and signed so that flexing turns the arm the rest's way.
    // The roll: least squares of roll = forearm_rad + roll_per_flexion · bend over the frames,
    // bend being the angle from straight, as the sampler's flexion.
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
    Eigen::Vector2d moment = Eigen::Vector2d::Zero();
    for (const Pose& p : clips.poses) {
      const Eigen::Quaterniond e = p.local_rotation[static_cast<size_t>(arm.elbow)];
      const Eigen::Vector3d v = e * arm.fore_direction;
      scatter += v * v.transpose();
      const Eigen::Vector2d row(1.0, elbow_bend_rad(arm, e));
      normal += row * row.transpose();
      moment += row * twist_about(e, arm.fore_direction);
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
    // A plane needs two spread directions: clips whose elbow never bends fix no hinge.
    if (!(eigen.eigenvalues()(1) > 1e-6 * eigen.eigenvalues()(2)))
      throw Error("spec '" + spec + "': the clips' " + body.skeleton.names[static_cast<size_t>(arm.elbow)] +
                  " hardly bends, so it gives no hinge axis");
    Eigen::Vector3d hinge = eigen.eigenvectors().col(0);
    hinge = (hinge - hinge.dot(arm.upper_direction) * arm.upper_direction).normalized();
    if (hinge.cross(arm.upper_direction).dot(arm.fore_direction) < 0) hinge = -hinge;
    prior.hinge_axis[side] = hinge;
    // The bends spread (the hinge check above), so the 2×2 system is regular.
    const Eigen::Vector2d line = normal.ldlt().solve(moment);
    prior.forearm_rad[side] = line(0);
    prior.roll_per_flexion[side] = line(1);
  }
  return prior;
}

// "N:seed:FILE[:stride]" of upper-body-elbow and "N:seed:JITTER_DEG:FILE[:stride]" of
// upper-body-elbow-near (pose_set.h): the upper-body sampler with the clips' elbow hinge and their
// forearm roll as a line in the bend; near, its arms drawn around the clips' instead of uniformly.
PoseSet upper_body_elbow_set(const std::string& spec, const std::string& rest, const Body& body, bool near_clips) {
  const SizedClipSpec parsed = parse_sized_clip_spec(spec, rest, near_clips ? "upper-body-elbow-near" : "upper-body-elbow", near_clips);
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
        // The sampler's own terms (upper_body_set): the swing's direction, the twist about the
        // rest upper arm behind it, and the forearm's angle from straight in the upper arm's frame.
        const Eigen::Quaterniond s = p.local_rotation[static_cast<size_t>(arm.shoulder)];
        near.arms[side].push_back({s * arm.upper_direction, twist_about(s, arm.upper_direction),
                                   elbow_bend_rad(arm, p.local_rotation[static_cast<size_t>(arm.elbow)])});
      }
    }
  }
  PoseSet set = upper_body_set(spec, parsed.size, body, prior, k_clip_twist_range, k_clip_arm_contact,
                               near_clips ? &near : nullptr);
  set.spec = spec;
  return set;
}

// "N:seed:JITTER_DEG:FILE[:stride]" of bvh-upper-body-mixed (pose_set.h).
PoseSet mixed_upper_body_set(const std::string& spec, const std::string& rest, const Body& body) {
  const SizedClipSpec parsed = parse_sized_clip_spec(spec, rest, "bvh-upper-body-mixed", true);
  const PoseSet clips = select_joints(bvh_set(spec, parsed.file, body), upper_body_joints(), body);
  const std::string context = "spec '" + spec + "': body " + body.source_path;
  const size_t arm[2][2] = {
      {static_cast<size_t>(body.skeleton.require("upperarm01.L", context)), static_cast<size_t>(body.skeleton.require("lowerarm01.L", context))},
      {static_cast<size_t>(body.skeleton.require("upperarm01.R", context)), static_cast<size_t>(body.skeleton.require("lowerarm01.R", context))}};
  PoseSet set;
  set.spec = spec;
  set.active_joints = clips.active_joints;
  Random random(parsed.size.seed);
  const double jitter_rad = parsed.jitter_deg * k_pi / 180.0;
  const uint64_t count = clips.poses.size();
  for (int32_t i = 0; i < parsed.size.count; ++i) {
    Pose pose = clips.poses[static_cast<size_t>(std::min<uint64_t>(count - 1, static_cast<uint64_t>(random.uniform() * count)))];
    const Pose& other = clips.poses[static_cast<size_t>(std::min<uint64_t>(count - 1, static_cast<uint64_t>(random.uniform() * count)))];
    for (size_t j : arm[1]) pose.local_rotation[j] = other.local_rotation[j];
    for (const auto& side : arm)
      for (size_t j : side) {
        const Eigen::Vector3d axis = random.direction();
        const double angle = random.uniform(0.0, jitter_rad);
        pose.local_rotation[j] = (Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis)) * pose.local_rotation[j]).normalized();
      }
    set.poses.push_back(std::move(pose));
  }
  return set;
}

PoseSet single_pose_set(const std::string& spec, const Body& body) {
  const size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string rest = colon == std::string::npos ? std::string() : spec.substr(colon + 1);
  if (kind == "left-arm" || kind == "left-arm-motion" || kind == "upper-body") {
    if (colon == std::string::npos) throw Error("spec '" + spec + "': expected " + kind + ":N[:seed]");
    const SizeAndSeed size = parse_size_and_seed(spec, rest);
    if (kind == "left-arm") return left_arm_set(spec, size, body);
    if (kind == "left-arm-motion") return left_arm_motion_set(spec, size, body);
    return upper_body_set(spec, size, body);
  }
  if (kind == "bvh") return bvh_set(spec, rest, body);
  if (kind == "bvh-upper-body-mixed") return mixed_upper_body_set(spec, rest, body);
  if (kind == "upper-body-elbow" || kind == "upper-body-elbow-near")
    return upper_body_elbow_set(spec, rest, body, kind == "upper-body-elbow-near");
  if (kind == "bvh-upper-body" || kind == "bvh-upper-body-mirrored") {
    PoseSet set = select_joints(bvh_set(spec, rest, body), upper_body_joints(), body);
    set.spec = spec;
    if (kind == "bvh-upper-body-mirrored") mirror_upper_body(set, body);
    return set;
  }
  throw Error("spec '" + spec + "': unknown kind '" + kind + "' (expected left-arm:N[:seed], left-arm-motion:N[:seed], "
              "upper-body:N[:seed], bvh:FILE[:stride], bvh-upper-body[-mirrored]:FILE[:stride], bvh-upper-body-mixed:N:seed:JITTER_DEG:FILE[:stride], upper-body-elbow:N:seed:FILE[:stride], upper-body-elbow-near:N:seed:JITTER_DEG:FILE[:stride], or SPEC+SPEC+...)");
}

}  // namespace

const std::vector<std::string>& upper_body_joints() {
  static const std::vector<std::string> joints = {"upperarm01.L", "lowerarm01.L", "upperarm01.R", "lowerarm01.R"};
  return joints;
}

// A vertex with any skin weight on a joint of an arm moves with it, so it is no obstacle. (The
// paper-style prototype used this rule: it keeps 69 % of the sphere for the left arm.)
ArmObstacles arm_obstacles(const Body& body, const std::vector<int32_t>& arm_roots) {
  const Skeleton& sk = body.skeleton;
  std::vector<bool> on_arm(static_cast<size_t>(sk.joint_count()), false);
  for (int32_t j = 0; j < sk.joint_count(); ++j) {
    for (int32_t a = j; a >= 0 && !on_arm[static_cast<size_t>(j)]; a = sk.parent[static_cast<size_t>(a)]) {
      on_arm[static_cast<size_t>(j)] = std::find(arm_roots.begin(), arm_roots.end(), a) != arm_roots.end();
    }
  }
  const std::vector<Eigen::Vector3d> normals = body.rest_normals();
  ArmObstacles out;
  for (size_t v = 0; v < body.rest_positions_m.size(); ++v) {
    bool moves = false;
    for (size_t k = 0; k < 4; ++k) moves = moves || (body.skin_weights[v][k] > 0 && on_arm[body.skin_joints[v][k]]);
    if (moves) continue;
    out.points.push_back(body.rest_positions_m[v].cast<double>());
    // A vertex in no triangle has no side (zero): it never counts as below the skin.
    out.normals.push_back(normals[v]);
  }
  return out;
}

PoseSet select_joints(const PoseSet& set, const std::vector<std::string>& joints, const Body& body) {
  std::vector<bool> keep(static_cast<size_t>(body.skeleton.joint_count()), false);
  for (const std::string& name : joints) {
    if (std::find(set.active_joints.begin(), set.active_joints.end(), name) == set.active_joints.end())
      throw Error("spec '" + set.spec + "': joint '" + name + "' is not active in the set");
    keep[static_cast<size_t>(body.skeleton.require(name, "body " + body.source_path))] = true;
  }
  PoseSet out = set;
  out.active_joints = joints;
  const Pose rest = rest_pose(body.skeleton);
  for (Pose& pose : out.poses) {
    pose.root_translation_m = rest.root_translation_m;
    for (size_t j = 0; j < pose.local_rotation.size(); ++j)
      if (!keep[j]) pose.local_rotation[j] = rest.local_rotation[j];
  }
  return out;
}

PoseSet make_pose_set(const std::string& spec, const Body& body) {
  if (spec.find('+') == std::string::npos) return single_pose_set(spec, body);
  PoseSet set;
  set.spec = spec;
  size_t begin = 0;
  for (bool first = true; begin <= spec.size(); first = false) {
    const size_t plus = std::min(spec.find('+', begin), spec.size());
    const std::string part_spec = spec.substr(begin, plus - begin);
    if (part_spec.empty()) throw Error("spec '" + spec + "': empty part between '+'");
    PoseSet part = single_pose_set(part_spec, body);
    if (first) {
      set.active_joints = part.active_joints;
      set.frame_time_s = part.frame_time_s;
      set.kept_fraction = part.kept_fraction;
    } else {
      std::vector<std::string> a = set.active_joints, b = part.active_joints;
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      if (a != b) throw Error("spec '" + spec + "': part '" + part_spec + "' moves other joints than the first part");
      if (part.frame_time_s != set.frame_time_s) set.frame_time_s = 0;
    }
    set.poses.insert(set.poses.end(), std::make_move_iterator(part.poses.begin()), std::make_move_iterator(part.poses.end()));
    begin = plus + 1;
  }
  return set;
}

Eigen::Vector3d left_upper_arm_direction(const Body& body, const Pose& pose) {
  const int32_t shoulder = body.skeleton.require("upperarm01.L", body.source_path);
  const int32_t elbow = body.skeleton.require("lowerarm01.L", body.source_path);
  const std::vector<Eigen::Isometry3d> world = world_from_joint(body.skeleton, pose);
  return (world[static_cast<size_t>(elbow)].translation() - world[static_cast<size_t>(shoulder)].translation()).normalized();
}

}  // namespace mocap::sim
