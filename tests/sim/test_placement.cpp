#include <doctest/doctest.h>
#include <mocap/sim/error.h>
#include <mocap/sim/placement.h>
#include <mocap/sim/skeleton.h>

#include <cmath>

#include "sim_test_support.h"

using namespace mocap::sim;
using mocap::sim::test::default_body;
using mocap::sim::test::error_message;

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

TEST_SUITE("placement") {
  TEST_CASE("a fixed placement moves the pelvis on the floor and turns the whole body about it") {
    const Body& body = default_body();
    PoseSet set = make_pose_set("left-arm:5:3", body);
    const PoseSet centre = set;
    const auto truths = apply_placement(parse_placement("x=0.2,z=-0.1,yaw=15"), body, set);
    REQUIRE(truths.size() == 5);
    const Eigen::Vector3d rest_root = body.skeleton.rest_offset_m[0];
    for (size_t i = 0; i < truths.size(); ++i) {
      CHECK(truths[i].root_position_m.x() == doctest::Approx(rest_root.x() + 0.2).epsilon(1e-12));
      CHECK(truths[i].root_position_m.y() == doctest::Approx(rest_root.y()).epsilon(1e-12));
      CHECK(truths[i].root_position_m.z() == doctest::Approx(rest_root.z() - 0.1).epsilon(1e-12));
      CHECK(truths[i].root_yaw_rad == doctest::Approx(15 * kPi / 180).epsilon(1e-9));
      // Every joint is the centre pose's, turned by 15° about +Y through the pelvis and moved.
      const auto placed = world_from_joint(body.skeleton, set.poses[i]);
      const auto original = world_from_joint(body.skeleton, centre.poses[i]);
      const Eigen::AngleAxisd turn(15 * kPi / 180, Eigen::Vector3d::UnitY());
      for (size_t j = 0; j < placed.size(); ++j) {
        const Eigen::Vector3d expected = rest_root + Eigen::Vector3d(0.2, 0, -0.1) +
                                         turn * (original[j].translation() - rest_root);
        CHECK((placed[j].translation() - expected).norm() < 1e-9);
      }
      // The local rotations below the root are untouched: the joints' truth does not change.
      for (size_t j = 1; j < set.poses[i].local_rotation.size(); ++j)
        CHECK(set.poses[i].local_rotation[j].angularDistance(centre.poses[i].local_rotation[j]) < 1e-12);
    }
  }

  TEST_CASE("a random placement spreads the poses over the area and the yaw range, the same for the same seed") {
    const Body& body = default_body();
    PoseSet a = make_pose_set("left-arm:300:2", body), b = a, c = a;
    const auto ta = apply_placement(parse_placement("area=1,yaw=30,seed=3"), body, a);
    const auto tb = apply_placement(parse_placement("area=1,yaw=30,seed=3"), body, b);
    const auto tc = apply_placement(parse_placement("area=1,yaw=30,seed=4"), body, c);
    double max_x = 0, max_z = 0, max_yaw = 0;
    int32_t differing = 0;
    for (size_t i = 0; i < ta.size(); ++i) {
      CHECK(ta[i].x_m == tb[i].x_m);
      CHECK(ta[i].yaw_rad == tb[i].yaw_rad);
      differing += ta[i].x_m != tc[i].x_m ? 1 : 0;
      max_x = std::max(max_x, std::abs(ta[i].x_m));
      max_z = std::max(max_z, std::abs(ta[i].z_m));
      max_yaw = std::max(max_yaw, std::abs(ta[i].yaw_rad));
      CHECK(ta[i].root_yaw_rad == doctest::Approx(ta[i].yaw_rad).epsilon(1e-9));
    }
    CHECK(differing == 300);
    CHECK(max_x <= 0.5);
    CHECK(max_x > 0.45);
    CHECK(max_z <= 0.5);
    CHECK(max_z > 0.45);
    CHECK(max_yaw <= 30 * kPi / 180);
    CHECK(max_yaw > 27 * kPi / 180);
  }

  TEST_CASE("none keeps the centre spot, facing +Z") {
    const Body& body = default_body();
    PoseSet set = make_pose_set("left-arm:3:1", body);
    const auto truths = apply_placement(parse_placement("none"), body, set);
    for (const PlacementTruth& t : truths) {
      CHECK((t.root_position_m - body.skeleton.rest_offset_m[0]).norm() < 1e-12);
      CHECK(t.root_yaw_rad == 0.0);
    }
  }

  TEST_CASE("a bad placement spec is refused with a message naming the key or the value") {
    CHECK(error_message([] { parse_placement("x=0.2,w=3"); }) ==
          "placement 'x=0.2,w=3': unknown key 'w' (x, z, yaw; or area, yaw, seed)");
    CHECK(error_message([] { parse_placement("x=abc"); }) == "placement 'x=abc': 'x' needs a number, found 'abc'");
    CHECK(error_message([] { parse_placement("area=1,x=0.1"); }) ==
          "placement 'area=1,x=0.1': 'area' (random placement) with 'x' or 'z' (fixed placement)");
    CHECK(error_message([] { parse_placement("yaw=200"); }) ==
          "placement 'yaw=200': 'yaw' is in [-180, 180] degrees, found '200'");
    CHECK(error_message([] { parse_placement("area=-1"); }) ==
          "placement 'area=-1': 'area' is the side of the square in metres, 0..10, found '-1'");
    CHECK(error_message([] { parse_placement("seed=3"); }) == "placement 'seed=3': 'seed' needs 'area' (a random placement)");
    CHECK(error_message([] { parse_placement("x0.2"); }) == "placement 'x0.2': expected key=value, found 'x0.2'");
  }
}
