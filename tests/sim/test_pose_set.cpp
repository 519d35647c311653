// Pose sets: the paper's left-arm set, the upper-body set and clip sets.
#include <mocap/sim/bvh.h>
#include <mocap/sim/error.h>
#include <mocap/sim/pose_set.h>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "sim_test_support.h"

namespace mocap::sim {
namespace {

using test::default_body;
using test::angle_deg;
using test::error_message;

bool same_poses(const PoseSet& a, const PoseSet& b) {
  if (a.poses.size() != b.poses.size()) return false;
  for (size_t i = 0; i < a.poses.size(); ++i) {
    if (a.poses[i].root_translation_m != b.poses[i].root_translation_m) return false;
    for (size_t j = 0; j < a.poses[i].local_rotation.size(); ++j) {
      if (!(a.poses[i].local_rotation[j].coeffs() == b.poses[i].local_rotation[j].coeffs())) return false;
    }
  }
  return true;
}

Eigen::Vector3d head(const Body& body, const std::vector<Eigen::Isometry3d>& world, const char* joint) {
  return world[static_cast<size_t>(body.skeleton.find(joint))].translation();
}

// Elbow flexion (0 = straight) of one side in a posed body.
double elbow_flexion_deg(const Body& body, const Pose& pose, const std::string& side) {
  const std::vector<Eigen::Isometry3d> world = world_from_joint(body.skeleton, pose);
  const std::string s = "upperarm01." + side, e = "lowerarm01." + side, w = "wrist." + side;
  return angle_deg(head(body, world, e.c_str()) - head(body, world, s.c_str()), head(body, world, w.c_str()) - head(body, world, e.c_str()));
}

// Closest approach (m) of one arm's axis, 0.12–0.64 m along shoulder -> elbow -> forearm, to the obstacles.
double arm_clearance_m(const Body& body, const Pose& pose, const std::string& side, const ArmObstacles& obstacles) {
  double closest = 1e9;
  for (const Eigen::Vector3d& q : test::arm_axis_points(body, pose, side, 0.12, 0.01))
    for (const auto& p : obstacles.points) closest = std::min(closest, (p - q).norm());
  return closest;
}

TEST_SUITE("pose_set") {
  TEST_CASE("sampled arms keep 4.5 cm from the rest of the body along their whole axis") {
    const Body& body = default_body();
    const ArmObstacles obstacles = test::body_without_arms(body);
    // The left-arm set also avoids the resting right arm; the body-without-arms check is a
    // necessary condition for both sets. The sets sample their axes every 1 cm, this test at other
    // points: between two samples the distance can dip by at most 0.3 mm, hence 1 mm of slack.
    const PoseSet left = make_pose_set("left-arm:40:9", body);
    for (const Pose& pose : left.poses) CHECK(arm_clearance_m(body, pose, "L", obstacles) >= 0.045 - 0.001);
    const PoseSet upper = make_pose_set("upper-body:40:9", body);
    for (const Pose& pose : upper.poses) {
      CHECK(arm_clearance_m(body, pose, "L", obstacles) >= 0.045 - 0.001);
      CHECK(arm_clearance_m(body, pose, "R", obstacles) >= 0.045 - 0.001);
    }
  }

  TEST_CASE("the same spec gives identical poses and another seed gives other poses") {
    const Body& body = default_body();
    for (const char* kind : {"left-arm", "upper-body"}) {
      CAPTURE(std::string(kind));
      const PoseSet a = make_pose_set(std::string(kind) + ":300:7", body);
      const PoseSet b = make_pose_set(std::string(kind) + ":300:7", body);
      const PoseSet c = make_pose_set(std::string(kind) + ":300:8", body);
      CHECK(a.poses.size() == 300);
      CHECK(same_poses(a, b));
      CHECK(!same_poses(a, c));
      CHECK(a.spec == std::string(kind) + ":300:7");
      // A shorter set with the same seed is the start of the longer one.
      const PoseSet prefix = make_pose_set(std::string(kind) + ":100:7", body);
      CHECK(same_poses(prefix, PoseSet{"", {a.poses.begin(), a.poses.begin() + 100}, {}, 0, 1}));
    }
    CHECK(same_poses(make_pose_set("left-arm:50", default_body()), make_pose_set("left-arm:50:1", default_body())));
  }

  TEST_CASE("the left-arm set moves only the left shoulder, with the elbow straight and no twist") {
    const Body& body = default_body();
    const PoseSet set = make_pose_set("left-arm:500:3", body);
    CHECK(set.active_joints == std::vector<std::string>{"upperarm01.L"});
    CHECK(set.frame_time_s == 0);
    const int32_t shoulder = body.skeleton.find("upperarm01.L");
    const int32_t elbow = body.skeleton.find("lowerarm01.L");
    const Eigen::Quaterniond straighten = set.poses[0].local_rotation[static_cast<size_t>(elbow)];
    // The rest elbow is bent by about 47°; straightening it is a rotation of that size.
    CHECK(straighten.angularDistance(Eigen::Quaterniond::Identity()) * 180 / M_PI == doctest::Approx(47).epsilon(0.05));
    const std::vector<Eigen::Vector3d> rest = rest_heads_m(body.skeleton);
    const Eigen::Vector3d rest_direction = (rest[static_cast<size_t>(elbow)] - rest[static_cast<size_t>(shoulder)]).normalized();
    for (const Pose& pose : set.poses) {
      CHECK(pose.root_translation_m.isZero());
      for (int32_t j = 0; j < body.skeleton.joint_count(); ++j) {
        if (j == shoulder) continue;
        const Eigen::Quaterniond expected = j == elbow ? straighten : Eigen::Quaterniond::Identity();
        CHECK(pose.local_rotation[static_cast<size_t>(j)].angularDistance(expected) < 1e-12);
      }
      CHECK(elbow_flexion_deg(body, pose, "L") < 0.1);
      // A swing: the rotation axis is perpendicular to the rest arm direction (no twist).
      const Eigen::AngleAxisd swing(pose.local_rotation[static_cast<size_t>(shoulder)]);
      if (swing.angle() > 1e-6) CHECK(std::abs(swing.axis().dot(rest_direction)) < 1e-9);
    }
  }

  TEST_CASE("the left-arm motion moves the arm smoothly, clear of the body, at 30 Hz") {
    const Body& body = default_body();
    const PoseSet motion = make_pose_set("left-arm-motion:600:4", body);
    REQUIRE(motion.poses.size() == 600);
    CHECK(motion.frame_time_s == doctest::Approx(1.0 / 30.0));
    CHECK(motion.active_joints == std::vector<std::string>{"upperarm01.L"});
    CHECK(same_poses(motion, make_pose_set("left-arm-motion:600:4", body)));
    // Every frame is a pose of the left-arm kind (only the shoulder differs from a left-arm set's
    // pose), and consecutive frames are the fixed 1.5° apart.
    const int32_t shoulder = body.skeleton.find("upperarm01.L");
    const PoseSet reference = make_pose_set("left-arm:1:1", body);
    double covered_deg = 0;
    for (size_t f = 0; f < motion.poses.size(); ++f) {
      for (int32_t j = 0; j < body.skeleton.joint_count(); ++j) {
        if (j == shoulder) continue;
        CHECK(motion.poses[f].local_rotation[static_cast<size_t>(j)].angularDistance(reference.poses[0].local_rotation[static_cast<size_t>(j)]) < 1e-12);
      }
      if (f == 0) continue;
      const double step_deg = std::acos(std::clamp(left_upper_arm_direction(body, motion.poses[f]).dot(left_upper_arm_direction(body, motion.poses[f - 1])), -1.0, 1.0)) * 180 / M_PI;
      CHECK(step_deg == doctest::Approx(1.5).epsilon(0.01));
      covered_deg += step_deg;
    }
    // 20 s of motion travels about 900° of arc: a real sweep, not a jitter in place.
    CHECK(covered_deg > 850);
  }

  TEST_CASE("the left-arm set covers the sphere except where the arm would enter the body") {
    const Body& body = default_body();
    const PoseSet set = make_pose_set("left-arm:4000:11", body);
    MESSAGE("left-arm kept fraction: " << set.kept_fraction);
    // About two thirds of the sphere is clear of the body (pose_set.h: about 68 %).
    CHECK(set.kept_fraction > 0.6);
    CHECK(set.kept_fraction < 0.8);
    // Directions binned by octant: the four octants on the arm's side (+X) are each well filled,
    // in proportion to a uniform density (each octant is 1/8 of the sphere).
    int octant[8] = {};
    double nearest_into_chest_deg = 180;
    for (const Pose& pose : set.poses) {
      const Eigen::Vector3d d = left_upper_arm_direction(body, pose);
      CHECK(d.norm() == doctest::Approx(1.0));
      ++octant[(d.x() > 0) | ((d.y() > 0) << 1) | ((d.z() > 0) << 2)];
      nearest_into_chest_deg = std::min(nearest_into_chest_deg, angle_deg(d, Eigen::Vector3d(-1, 0, -0.2)));
    }
    const double uniform_share = 4000.0 / 8 / set.kept_fraction;
    for (int o : {1, 3, 5, 7}) {
      CAPTURE(o);
      CHECK(octant[o] > 0.5 * uniform_share);
      CHECK(octant[o] < 1.2 * uniform_share);
    }
    // Reaching across the chest in front or over the head is possible, straight into the torso is not.
    CHECK(octant[6] + octant[2] > 0.1 * uniform_share);
    CHECK(nearest_into_chest_deg > 20);
  }

  TEST_CASE("the upper-body set keeps both shoulders and elbows within their limits and the rest at rest") {
    const Body& body = default_body();
    const PoseSet set = make_pose_set("upper-body:400:5", body);
    MESSAGE("upper-body kept fraction: " << set.kept_fraction);
    CHECK(set.active_joints == std::vector<std::string>{"upperarm01.L", "lowerarm01.L", "upperarm01.R", "lowerarm01.R"});
    std::vector<int32_t> active;
    for (const auto& name : set.active_joints) active.push_back(body.skeleton.find(name));
    double max_flexion_deg = 0;
    double min_flexion_deg = 180;
    double max_twist_deg = 0;
    for (const Pose& pose : set.poses) {
      for (int32_t j = 0; j < body.skeleton.joint_count(); ++j) {
        if (std::find(active.begin(), active.end(), j) != active.end()) continue;
        CHECK(pose.local_rotation[static_cast<size_t>(j)].angularDistance(Eigen::Quaterniond::Identity()) < 1e-12);
      }
      for (const char* side : {"L", "R"}) {
        const double flexion = elbow_flexion_deg(body, pose, side);
        CHECK(flexion <= 145.0 + 1e-6);
        max_flexion_deg = std::max(max_flexion_deg, flexion);
        min_flexion_deg = std::min(min_flexion_deg, flexion);
      }
      // Twist about the upper arm: the part of the shoulder rotation about the rest arm axis.
      const std::vector<Eigen::Vector3d> rest = rest_heads_m(body.skeleton);
      const Eigen::Vector3d axis = (rest[static_cast<size_t>(active[1])] - rest[static_cast<size_t>(active[0])]).normalized();
      const Eigen::Quaterniond q = pose.local_rotation[static_cast<size_t>(active[0])];
      const Eigen::Quaterniond swing = Eigen::Quaterniond::FromTwoVectors(axis, q * axis);
      const Eigen::AngleAxisd twist(swing.conjugate() * q);
      max_twist_deg = std::max(max_twist_deg, twist.angle() * 180 / M_PI);
      CHECK(twist.angle() * 180 / M_PI <= 60.0 + 1e-6);
      if (twist.angle() > 1e-6) CHECK(std::abs(twist.axis().dot(axis)) == doctest::Approx(1.0));
    }
    // The arms do not pass through each other: the arm axes (shoulder, elbow, then along the
    // forearm to 0.64 m of arm length, the hand included) stay 8 cm apart (sampled, which can only
    // overestimate the true distance).
    double closest_arms_m = 1e9;
    for (const Pose& pose : set.poses) {
      const std::vector<Eigen::Isometry3d> world = world_from_joint(body.skeleton, pose);
      std::vector<Eigen::Vector3d> points[2];
      for (int side = 0; side < 2; ++side) {
        const std::string x = side == 0 ? "L" : "R";
        const Eigen::Vector3d s = head(body, world, ("upperarm01." + x).c_str());
        const Eigen::Vector3d e = head(body, world, ("lowerarm01." + x).c_str());
        const Eigen::Vector3d w = e + (head(body, world, ("wrist." + x).c_str()) - e).normalized() * (0.64 - (e - s).norm());
        for (int i = 0; i <= 60; ++i) points[side].push_back(i <= 30 ? s + (e - s) * (i / 30.0) : e + (w - e) * ((i - 30) / 30.0));
      }
      for (const auto& p : points[0]) {
        for (const auto& q : points[1]) closest_arms_m = std::min(closest_arms_m, (p - q).norm());
      }
    }
    CHECK(closest_arms_m >= 0.08);
    // The limits are used, not just respected.
    CHECK(max_flexion_deg > 130);
    CHECK(min_flexion_deg < 15);
    CHECK(max_twist_deg > 50);
  }

  TEST_CASE("a clip set takes every stride-th frame of the retargeted clip, held-out clips included") {
    const Body& body = default_body();
    const std::string path = MOCAP_DATA_DIR "/bvh/heldout/cmu_09_06_from_amc.bvh";
    const BvhClip clip = read_bvh(path);
    const PoseSet set = make_pose_set("bvh:" + path + ":4", body);
    CHECK(set.poses.size() == static_cast<size_t>((clip.frame_count() + 3) / 4));
    CHECK(set.frame_time_s == doctest::Approx(4 * clip.frame_time_s));
    CHECK(std::find(set.active_joints.begin(), set.active_joints.end(), "upperarm01.L") != set.active_joints.end());
    CHECK(std::find(set.active_joints.begin(), set.active_joints.end(), "root") == set.active_joints.end());
    for (const Pose& pose : set.poses) {
      CHECK(pose.root_translation_m.isZero());
      CHECK(pose.local_rotation[0].angularDistance(Eigen::Quaterniond::Identity()) < 1e-12);
    }
    const PoseSet all = make_pose_set("bvh:" + path, body);
    CHECK(all.poses.size() == static_cast<size_t>(clip.frame_count()));
    PoseSet every_fourth;
    for (size_t f = 0; f < all.poses.size(); f += 4) every_fourth.poses.push_back(all.poses[f]);
    CHECK(same_poses(set, every_fourth));
  }

  TEST_CASE("bad specs are rejected with a message that names the spec and the problem") {
    const Body& body = default_body();
    CHECK(error_message([&] { make_pose_set("full-body:10", body); }) ==
          "spec 'full-body:10': unknown kind 'full-body' (expected left-arm:N[:seed], left-arm-motion:N[:seed], "
          "upper-body:N[:seed], bvh:FILE[:stride], bvh-upper-body:FILE[:stride], bvh-upper-body-mirrored:FILE[:stride], "
          "upper-body-elbow:N:seed:FILE[:stride], upper-body-elbow-near:N:seed:JITTER_DEG:FILE[:stride], "
          "upper-body-sweep:N:seed:FILE[:stride], reference[:N[:seed]], or SPEC+SPEC+...)");
    CHECK(error_message([&] { make_pose_set("left-arm:abc", body); }) ==
          "spec 'left-arm:abc': N must be an integer in 1..10000000, got 'abc'");
    CHECK(error_message([&] { make_pose_set("left-arm:0", body); }) == "spec 'left-arm:0': N must be an integer in 1..10000000, got '0'");
    CHECK(error_message([&] { make_pose_set("upper-body:10:-1", body); }) ==
          "spec 'upper-body:10:-1': seed must be a non-negative integer, got '-1'");
    CHECK(error_message([&] { make_pose_set("left-arm", body); }) == "spec 'left-arm': expected left-arm:N[:seed]");
    CHECK(error_message([&] { make_pose_set("bvh:/no/such/clip.bvh", body); }) == "/no/such/clip.bvh: cannot open file");
    CHECK(error_message([&] { make_pose_set("bvh:" MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh:x", body); }) ==
          "spec 'bvh:" MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh:x': stride must be a positive integer, got 'x'");
    CHECK(error_message([&] { make_pose_set("bvh:" MOCAP_TEST_CORPUS_DIR "/truncated.bvh", body); }) ==
          MOCAP_TEST_CORPUS_DIR "/truncated.bvh:21: 8 values, expected 9 (one per channel)");
  }
}

}  // namespace
}  // namespace mocap::sim
