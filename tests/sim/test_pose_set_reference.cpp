// The reference pose set: the held bring-up pose with a small, smooth, seeded sway.
#include <mocap/sim/pose_set.h>
#include <mocap/sim/skeleton.h>

#include <doctest/doctest.h>

#include <cmath>

#include "sim_test_support.h"

namespace mocap::sim {
namespace {

using test::angle_deg;
using test::default_body;

struct ArmTruth {
  Eigen::Vector3d upper, fore;  // shoulder -> elbow, elbow -> wrist, world
};

ArmTruth arm(const Body& body, const std::vector<Eigen::Isometry3d>& world, const std::string& side) {
  const auto at = [&](const std::string& joint) {
    return world[static_cast<size_t>(body.skeleton.require(joint + "." + side, "test"))].translation();
  };
  return {at("lowerarm01") - at("upperarm01"), at("wrist") - at("lowerarm01")};
}

double below_horizontal_deg(const Eigen::Vector3d& d) {
  return std::atan2(-d.y(), std::hypot(d.x(), d.z())) * 180.0 / 3.14159265358979323846;
}

TEST_SUITE("pose set reference") {
  TEST_CASE("the reference pose holds both arms straight, 45 degrees down and out to the sides, facing +Z") {
    const Body& body = default_body();
    const Pose pose = reference_pose(body);
    const std::vector<Eigen::Isometry3d> world = world_from_joint(body.skeleton, pose);
    for (const char* side : {"L", "R"}) {
      CAPTURE(side);
      const ArmTruth a = arm(body, world, side);
      CHECK(below_horizontal_deg(a.upper) == doctest::Approx(45.0).epsilon(1e-9));
      CHECK(std::abs(a.upper.z()) < 1e-9);
      CHECK(a.upper.x() * (side[0] == 'L' ? 1 : -1) > 0);
      CHECK(angle_deg(a.upper, a.fore) < 0.01);
    }
    CHECK(pose.local_rotation[0].angularDistance(Eigen::Quaterniond::Identity()) == 0);
    CHECK(pose.root_translation_m.norm() == 0);
  }

  TEST_CASE("the reference set sways smoothly by a degree or two around the held pose, seeded, feet planted") {
    const Body& body = default_body();
    const PoseSet set = make_pose_set("reference", body);
    REQUIRE(set.poses.size() == 60);
    CHECK(set.frame_time_s == doctest::Approx(1.0 / 30.0));
    CHECK(make_pose_set("reference:90:3", body).poses.size() == 90);
    const std::vector<Eigen::Isometry3d> held = world_from_joint(body.skeleton, reference_pose(body));
    const int32_t foot = body.skeleton.require("foot.L", "test");
    const ArmTruth held_arm = arm(body, held, "L");
    double largest_deg = 0, largest_step_deg = 0;
    Eigen::Vector3d previous = held_arm.upper;
    for (size_t f = 0; f < set.poses.size(); ++f) {
      const std::vector<Eigen::Isometry3d> world = world_from_joint(body.skeleton, set.poses[f]);
      CHECK((world[static_cast<size_t>(foot)].translation() - held[static_cast<size_t>(foot)].translation()).norm() < 1e-12);
      const ArmTruth a = arm(body, world, "L");
      largest_deg = std::max(largest_deg, angle_deg(a.upper, held_arm.upper));
      if (f > 0) largest_step_deg = std::max(largest_step_deg, angle_deg(a.upper, previous));
      previous = a.upper;
      CHECK(angle_deg(a.upper, a.fore) < 0.01);
    }
    CHECK(largest_deg > 0.3);
    CHECK(largest_deg < 4.0);
    CHECK(largest_step_deg < 0.3);
    const PoseSet again = make_pose_set("reference:60:1", body);
    const PoseSet other = make_pose_set("reference:60:2", body);
    CHECK(again.poses[30].local_rotation[static_cast<size_t>(body.skeleton.require("spine05", "test"))].coeffs() ==
          set.poses[30].local_rotation[static_cast<size_t>(body.skeleton.require("spine05", "test"))].coeffs());
    CHECK(other.poses[30].local_rotation[static_cast<size_t>(body.skeleton.require("spine05", "test"))].coeffs() !=
          set.poses[30].local_rotation[static_cast<size_t>(body.skeleton.require("spine05", "test"))].coeffs());
  }
}

}  // namespace
}  // namespace mocap::sim
