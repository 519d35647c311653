// The reference pose a user holds at bring-up (mocap-fit-actor fits the body to it), and the set of
// frames of it with a small natural sway.
#include "arm_geometry.h"
#include "pose_set_kinds.h"

#include <mocap/sim/skeleton.h>

#include <array>

namespace mocap::sim {
namespace {

constexpr double k_rad_per_deg = k_pi / 180.0;
constexpr double k_arm_down_deg = 45.0;        // each upper arm below the horizontal, in the frontal plane
constexpr double k_spine_sway_deg = 1.5;       // largest lean of the spine, forward and sideways
constexpr double k_arm_sway_deg = 2.0;         // largest change of each arm's elevation and of its swing
constexpr double k_frame_time_s = 1.0 / 30.0;

}  // namespace

Pose reference_pose(const Body& body, const ReferenceSway& sway) {
  const std::vector<Eigen::Vector3d> heads = rest_heads_m(body.skeleton);
  Pose pose = rest_pose(body.skeleton);
  const int32_t spine = body.skeleton.require("spine05", "spec 'reference': body " + body.source_path);
  pose.local_rotation[static_cast<size_t>(spine)] = Eigen::AngleAxisd(sway.lean_forward_deg * k_rad_per_deg, Eigen::Vector3d::UnitX()) *
                                                    Eigen::AngleAxisd(sway.lean_side_deg * k_rad_per_deg, Eigen::Vector3d::UnitZ());
  const char* sides[2] = {"L", "R"};
  for (size_t s = 0; s < 2; ++s) {
    const Arm arm = rest_arm(body, heads, sides[s], "spec 'reference': body " + body.source_path);
    const double outward = s == 0 ? 1.0 : -1.0;  // the left arm is on +X
    const double down = (k_arm_down_deg + sway.arm_down_deg[s]) * k_rad_per_deg;
    const double forward = sway.arm_forward_deg[s] * k_rad_per_deg;
    const Eigen::Vector3d target(outward * std::cos(down) * std::cos(forward), -std::sin(down), std::cos(down) * std::sin(forward));
    pose.local_rotation[static_cast<size_t>(arm.elbow)] = elbow_rotation(arm, 0.0);
    pose.local_rotation[static_cast<size_t>(arm.shoulder)] = Eigen::Quaterniond::FromTwoVectors(arm.upper_direction, target);
  }
  return pose;
}

namespace {

// A smooth seeded signal in [-amplitude, amplitude] (degrees): three sines of 0.1-0.4 Hz with random phases
// and weights that sum to 1.
struct Sway {
  std::array<double, 3> weight{}, frequency_hz{}, phase_rad{};
  double amplitude = 0;
  Sway(Random& random, double amplitude_deg) : amplitude(amplitude_deg) {
    double sum = 0;
    for (size_t i = 0; i < 3; ++i) {
      weight[i] = random.uniform(0.2, 1.0);
      frequency_hz[i] = random.uniform(0.1, 0.4);
      phase_rad[i] = random.uniform(0.0, 2.0 * k_pi);
      sum += weight[i];
    }
    for (double& w : weight) w /= sum;
  }
  double at(double t_s) const {
    double value = 0;
    for (size_t i = 0; i < 3; ++i) value += weight[i] * std::sin(2.0 * k_pi * frequency_hz[i] * t_s + phase_rad[i]);
    return amplitude * value;
  }
};

}  // namespace

PoseSet reference_set(const std::string& spec, const SizeAndSeed& size, const Body& body) {
  Random random(size.seed);
  const double spine = k_spine_sway_deg, arm = k_arm_sway_deg;
  const Sway forward(random, spine), side(random, spine);
  const std::array<Sway, 2> down{Sway(random, arm), Sway(random, arm)}, swing{Sway(random, arm), Sway(random, arm)};
  PoseSet set;
  set.spec = spec;
  set.frame_time_s = k_frame_time_s;
  set.active_joints = {"spine05", "upperarm01.L", "lowerarm01.L", "upperarm01.R", "lowerarm01.R"};
  for (int32_t frame = 0; frame < size.count; ++frame) {
    const double t = frame * k_frame_time_s;
    ReferenceSway sway;
    sway.lean_forward_deg = forward.at(t), sway.lean_side_deg = side.at(t);
    for (size_t s = 0; s < 2; ++s) sway.arm_down_deg[s] = down[s].at(t), sway.arm_forward_deg[s] = swing[s].at(t);
    set.poses.push_back(reference_pose(body, sway));
  }
  return set;
}

}  // namespace mocap::sim
