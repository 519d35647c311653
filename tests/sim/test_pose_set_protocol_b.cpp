// Pose sets for protocol B: the upper-body poses of clips (also mirrored), clip patterns, joined
// specs, the joint selection that evaluates any clip on a model's joints, and the sampled arms
// (drawn, and swept as a motion).
#include <mocap/sim/bvh.h>
#include <mocap/sim/error.h>
#include <mocap/sim/pose_set.h>

#include <doctest/doctest.h>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

#include <mocap/sim/skeleton.h>

#include "sim_test_support.h"

namespace mocap::sim {
namespace {

using test::default_body;
using test::error_message;

const std::string k_clip_02_01 = MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh";
const std::string k_clip_02_04 = MOCAP_DATA_DIR "/bvh/train/cmu_02_04_from_amc.bvh";

bool same_pose(const Pose& a, const Pose& b) {
  if (a.root_translation_m != b.root_translation_m || a.local_rotation.size() != b.local_rotation.size()) return false;
  for (size_t j = 0; j < a.local_rotation.size(); ++j)
    if (!(a.local_rotation[j].coeffs() == b.local_rotation[j].coeffs())) return false;
  return true;
}

bool is_upper_body_joint(const std::string& name) {
  const std::vector<std::string>& joints = upper_body_joints();
  return std::find(joints.begin(), joints.end(), name) != joints.end();
}

// Signed twist (rad) of q about the unit axis (q = swing · twist): the test's own, independent of
// sim::twist_about that the sampler uses.
double reference_twist(const Eigen::Quaterniond& q, const Eigen::Vector3d& axis) {
  const Eigen::Quaterniond swing = Eigen::Quaterniond::FromTwoVectors(axis, q * axis);
  const Eigen::Quaterniond t = swing.inverse() * q;
  double a = 2.0 * std::atan2(Eigen::Vector3d(t.x(), t.y(), t.z()).dot(axis), t.w());
  if (a > M_PI) a -= 2 * M_PI;
  if (a < -M_PI) a += 2 * M_PI;
  return a;
}

// One side's shoulder and elbow joints and rest upper-arm and forearm directions (from the rest
// joint heads; the test's own).
struct RestArm {
  int32_t shoulder, elbow;
  Eigen::Vector3d upper, fore;
};
RestArm rest_arm_of(const Body& body, const std::string& side) {
  const std::vector<Eigen::Vector3d> heads = rest_heads_m(body.skeleton);
  const int32_t shoulder = body.skeleton.find("upperarm01." + side);
  const int32_t elbow = body.skeleton.find("lowerarm01." + side);
  const int32_t wrist = body.skeleton.find("wrist." + side);
  return {shoulder, elbow, (heads[elbow] - heads[shoulder]).normalized(), (heads[wrist] - heads[elbow]).normalized()};
}

TEST_SUITE("pose_set") {
  TEST_CASE("an upper-body clip set keeps the clip's shoulder and elbow rotations and puts every other joint at rest") {
    const Body& body = default_body();
    const PoseSet full = make_pose_set("bvh:" + k_clip_02_01 + ":20", body);
    const PoseSet upper = make_pose_set("bvh-upper-body:" + k_clip_02_01 + ":20", body);
    CHECK(upper.active_joints == upper_body_joints());
    REQUIRE(upper.poses.size() == full.poses.size());
    CHECK(upper.frame_time_s == doctest::Approx(full.frame_time_s));
    int32_t moved_elsewhere_in_clip = 0;
    for (size_t f = 0; f < upper.poses.size(); ++f) {
      CHECK(upper.poses[f].root_translation_m.isZero());
      for (int32_t j = 0; j < body.skeleton.joint_count(); ++j) {
        const Eigen::Quaterniond& kept = upper.poses[f].local_rotation[static_cast<size_t>(j)];
        const Eigen::Quaterniond& clip = full.poses[f].local_rotation[static_cast<size_t>(j)];
        if (is_upper_body_joint(body.skeleton.names[static_cast<size_t>(j)])) {
          CHECK(kept.coeffs() == clip.coeffs());
        } else {
          CHECK(kept.angularDistance(Eigen::Quaterniond::Identity()) < 1e-12);
          moved_elsewhere_in_clip += clip.angularDistance(Eigen::Quaterniond::Identity()) > 1e-3 ? 1 : 0;
        }
      }
    }
    // The clip itself moves the spine, clavicles and legs: the selection really removed something.
    CHECK(moved_elsewhere_in_clip > 0);
  }

  TEST_CASE("a '*' in the file name reads every matching clip in name order") {
    const Body& body = default_body();
    const PoseSet a = make_pose_set("bvh-upper-body:" + k_clip_02_01 + ":50", body);
    const PoseSet b = make_pose_set("bvh-upper-body:" + k_clip_02_04 + ":50", body);
    const PoseSet both = make_pose_set("bvh-upper-body:" MOCAP_DATA_DIR "/bvh/train/cmu_02_0*_from_amc.bvh:50", body);
    // cmu_02_01, 02_04, 02_05, 02_06 match; 02_10 does not.
    REQUIRE(both.poses.size() > a.poses.size() + b.poses.size());
    CHECK(same_pose(both.poses.front(), a.poses.front()));
    CHECK(same_pose(both.poses[a.poses.size()], b.poses.front()));
    CHECK(both.active_joints == upper_body_joints());
    CHECK(error_message([&] { make_pose_set("bvh:" MOCAP_DATA_DIR "/bvh/train/nothing*.bvh", body); }) ==
          "spec 'bvh:" MOCAP_DATA_DIR "/bvh/train/nothing*.bvh': no file matches '" MOCAP_DATA_DIR "/bvh/train/nothing*.bvh'");
    CHECK(error_message([&] { make_pose_set("bvh:" MOCAP_DATA_DIR "/bvh/*/cmu_02_01_from_amc.bvh", body); }) ==
          "spec 'bvh:" MOCAP_DATA_DIR "/bvh/*/cmu_02_01_from_amc.bvh': '*' only in the last path component");
  }

  TEST_CASE("joined specs give the parts' poses one after another and must move the same joints") {
    const Body& body = default_body();
    const PoseSet sampled = make_pose_set("upper-body:7:3", body);
    const PoseSet clip = make_pose_set("bvh-upper-body:" + k_clip_02_01 + ":40", body);
    const PoseSet joined = make_pose_set("upper-body:7:3+bvh-upper-body:" + k_clip_02_01 + ":40", body);
    REQUIRE(joined.poses.size() == sampled.poses.size() + clip.poses.size());
    for (size_t i = 0; i < sampled.poses.size(); ++i) CHECK(same_pose(joined.poses[i], sampled.poses[i]));
    for (size_t i = 0; i < clip.poses.size(); ++i) CHECK(same_pose(joined.poses[sampled.poses.size() + i], clip.poses[i]));
    CHECK(joined.active_joints == upper_body_joints());
    CHECK(joined.frame_time_s == 0);  // a sampled set and a clip: no common frame time
    CHECK(error_message([&] { make_pose_set("upper-body:5+left-arm:5", body); }) ==
          "spec 'upper-body:5+left-arm:5': part 'left-arm:5' moves other joints than the first part");
    CHECK(error_message([&] { make_pose_set("upper-body:5++upper-body:5:2", body); }) ==
          "spec 'upper-body:5++upper-body:5:2': empty part between '+'");
    CHECK(error_message([&] { make_pose_set("upper-body:5+", body); }) == "spec 'upper-body:5+': empty part between '+'");
  }

  TEST_CASE("selecting joints of a clip gives the upper-body clip set, and a joint the set does not move is refused") {
    const Body& body = default_body();
    const PoseSet full = make_pose_set("bvh:" + k_clip_02_01 + ":30", body);
    const PoseSet selected = select_joints(full, upper_body_joints(), body);
    const PoseSet upper = make_pose_set("bvh-upper-body:" + k_clip_02_01 + ":30", body);
    REQUIRE(selected.poses.size() == upper.poses.size());
    for (size_t i = 0; i < upper.poses.size(); ++i) CHECK(same_pose(selected.poses[i], upper.poses[i]));
    const PoseSet arm = make_pose_set("left-arm:3", body);
    CHECK(error_message([&] { select_joints(arm, upper_body_joints(), body); }) ==
          "spec 'left-arm:3': joint 'lowerarm01.L' is not active in the set");
  }

  TEST_CASE("upper-body-elbow samples like upper-body but builds each elbow like the clips': their hinge, their roll") {
    // Given the plain sampler, the clip-elbow one, and a train clip's upper body
    const Body& body = default_body();
    const PoseSet plain = make_pose_set("upper-body:200:4", body);
    const PoseSet sampled = make_pose_set("upper-body-elbow:200:4:" + k_clip_02_01 + ":4", body);
    const PoseSet clip = make_pose_set("bvh-upper-body:" + k_clip_02_01 + ":4", body);
    REQUIRE(sampled.poses.size() == plain.poses.size());
    CHECK(sampled.active_joints == plain.active_joints);
    const std::vector<Eigen::Vector3d> heads = rest_heads_m(body.skeleton);
    for (const char* side : {"L", "R"}) {
      CAPTURE(side);
      const auto [shoulder, elbow, upper, fore] = rest_arm_of(body, side);
      // The clip's forearm directions (upper arm's frame) span a plane through the elbow that holds
      // the upper arm: its normal n is the clip's hinge.
      // Their roll about the forearm is a line in the bend (least squares, the test's own).
      Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
      Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
      Eigen::Vector2d moment = Eigen::Vector2d::Zero();
      double clip_roll = 0;
      for (const Pose& p : clip.poses) {
        const Eigen::Vector3d v = p.local_rotation[elbow] * fore;
        scatter += v * v.transpose();
        const double roll = reference_twist(p.local_rotation[elbow], fore);
        const Eigen::Vector2d row(1.0, std::acos(std::clamp(v.dot(upper), -1.0, 1.0)));
        normal += row * row.transpose();
        moment += row * roll;
        clip_roll += roll;
      }
      clip_roll /= static_cast<double>(clip.poses.size());
      const Eigen::Vector2d line = normal.ldlt().solve(moment);
      double misfit = 0;
      for (const Pose& p : clip.poses) {
        const Eigen::Vector3d v = p.local_rotation[elbow] * fore;
        const double bend = std::acos(std::clamp(v.dot(upper), -1.0, 1.0));
        misfit = std::max(misfit, std::abs(reference_twist(p.local_rotation[elbow], fore) - line(0) - line(1) * bend));
      }
      // (the line holds to well under a degree, and its slope is not small: the roll changes by
      // more than 10° over the bends)
      CHECK(misfit < 1.0 * M_PI / 180);
      CHECK(std::abs(line(1)) * 120.0 * M_PI / 180 > 10.0 * M_PI / 180);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
      REQUIRE(eigen.eigenvalues()(0) < 1e-9 * eigen.eigenvalues()(2));
      const Eigen::Vector3d n = eigen.eigenvectors().col(0);
      CHECK(std::abs(n.dot(upper)) < 1e-3);
      // (the retargeted CMU clip carries a clear forearm roll, and its hinge is not the rest one:
      // the body's rest forearm is off the clip's plane)
      CHECK(std::abs(clip_roll) > 5 * M_PI / 180);
      CHECK(std::abs(fore.dot(n)) > std::sin(10 * M_PI / 180));
      double max_flexion = 0;
      for (size_t i = 0; i < sampled.poses.size(); ++i) {
        CAPTURE(i);
        const Pose& b = sampled.poses[i];
        const Eigen::Vector3d vb = b.local_rotation[elbow] * fore;
        // Then every sampled elbow bends in the clip's hinge plane, from straight up to the
        // sampler's limit, ...
        CHECK(std::abs(vb.dot(n)) < 1e-6);
        const double flexion = std::acos(std::clamp(vb.dot(upper), -1.0, 1.0));
        CHECK(flexion <= 145.0 * M_PI / 180 + 1e-9);
        max_flexion = std::max(max_flexion, flexion);
        // ... and its forearm roll is the clip's line at that bend (the plain sampler's is none)
        CHECK(reference_twist(b.local_rotation[elbow], fore) == doctest::Approx(line(0) + line(1) * flexion).epsilon(1e-6));
        CHECK(reference_twist(plain.poses[i].local_rotation[elbow], fore) == doctest::Approx(0.0).epsilon(1e-9));
      }
      CHECK(max_flexion > 120.0 * M_PI / 180);
    }
    // The upper arms twist (about their rest direction, signed) over -60..90° on the left and its
    // mirror image, -90..60°, on the right, and use the range; the plain sampler keeps ±60°
    const PoseSet wide = make_pose_set("upper-body-elbow:2000:4:" + k_clip_02_01 + ":4", body);
    for (int side = 0; side < 2; ++side) {
      CAPTURE(side);
      const int32_t shoulder = body.skeleton.find(side == 0 ? "upperarm01.L" : "upperarm01.R");
      const int32_t elbow = body.skeleton.find(side == 0 ? "lowerarm01.L" : "lowerarm01.R");
      const Eigen::Vector3d upper = (heads[elbow] - heads[shoulder]).normalized();
      const double sign = side == 0 ? 1.0 : -1.0;  // the right arm's twist, mirrored onto the left's
      double lowest = 1e9, highest = -1e9, plain_largest = 0;
      for (const Pose& p : wide.poses) {
        const double t = sign * reference_twist(p.local_rotation[shoulder], upper) * 180 / M_PI;
        lowest = std::min(lowest, t);
        highest = std::max(highest, t);
      }
      for (const Pose& p : plain.poses)
        plain_largest = std::max(plain_largest, std::abs(reference_twist(p.local_rotation[shoulder], upper)) * 180 / M_PI);
      CHECK(lowest >= -60.0 - 1e-6);
      CHECK(highest <= 90.0 + 1e-6);
      CHECK(lowest < -55.0);
      CHECK(highest > 85.0);
      CHECK(plain_largest <= 60.0 + 1e-6);
    }
    // A single clip frame (a stride past the clip's end) spans no plane: the error names the joint
    CHECK(error_message([&] { (void)make_pose_set("upper-body-elbow:20:4:" + k_clip_02_01 + ":100000", body); })
              .find("lowerarm01.L hardly bends") != std::string::npos);
    // And a malformed spec names what is missing
    CHECK(error_message([&] { (void)make_pose_set("upper-body-elbow:200:4", body); }).find("upper-body-elbow:N:seed:FILE") != std::string::npos);
  }

  TEST_CASE("upper-body-elbow-near draws each arm within the jitter of one of the clips' arms, with the clips' elbow") {
    // Given a train clip's upper body and the near sampler around it, without and with jitter
    const Body& body = default_body();
    const PoseSet clip = make_pose_set("bvh-upper-body:" + k_clip_02_01 + ":4", body);
    const PoseSet exact = make_pose_set("upper-body-elbow-near:300:5:0:" + k_clip_02_01 + ":4", body);
    const PoseSet jittered = make_pose_set("upper-body-elbow-near:300:5:20:" + k_clip_02_01 + ":4", body);
    const PoseSet uniform = make_pose_set("upper-body-elbow:300:5:" + k_clip_02_01 + ":4", body);
    REQUIRE(exact.poses.size() == 300);
    CHECK(exact.active_joints == uniform.active_joints);
    for (const char* side : {"L", "R"}) {
      CAPTURE(side);
      const auto [shoulder, elbow, upper, fore] = rest_arm_of(body, side);
      // (an arm in the sampler's terms: direction, twist about the rest upper arm, bend from straight)
      struct Terms {
        Eigen::Vector3d direction;
        double twist, bend;
      };
      const auto terms = [&](const Pose& p) {
        const Eigen::Vector3d v = p.local_rotation[elbow] * fore;
        return Terms{p.local_rotation[shoulder] * upper, reference_twist(p.local_rotation[shoulder], upper),
                     std::acos(std::clamp(v.dot(upper), -1.0, 1.0))};
      };
      // The largest of the three differences (rad) to the nearest clip arm
      const auto nearest_clip = [&](const Pose& p) {
        const Terms a = terms(p);
        double best = 1e9;
        for (const Pose& c : clip.poses) {
          const Terms b = terms(c);
          const double direction = std::acos(std::clamp(a.direction.dot(b.direction), -1.0, 1.0));
          best = std::min(best, std::max({direction, std::abs(a.twist - b.twist), std::abs(a.bend - b.bend)}));
        }
        return best;
      };
      // Then without jitter every sampled arm is a clip arm, ...
      double worst_exact = 0;
      for (const Pose& p : exact.poses) worst_exact = std::max(worst_exact, nearest_clip(p));
      CHECK(worst_exact < 1e-6);
      // ... with 20° each lies within 20° of one in all three (and they spread out to it), ...
      double worst = 0, widest_uniform = 0;
      for (const Pose& p : jittered.poses) worst = std::max(worst, nearest_clip(p));
      CHECK(worst <= 20.0 * M_PI / 180 + 1e-9);
      CHECK(worst > 10.0 * M_PI / 180);
      // (where the uniform sampler strays far from the clip)
      for (const Pose& p : uniform.poses) widest_uniform = std::max(widest_uniform, nearest_clip(p));
      CHECK(widest_uniform > 45.0 * M_PI / 180);
      // ... and the elbows are upper-body-elbow's: the same hinge plane and roll line at each bend
      Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
      for (const Pose& p : uniform.poses) {
        const Eigen::Vector3d v = p.local_rotation[elbow] * fore;
        scatter += v * v.transpose();
      }
      const Eigen::Vector3d n = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors().col(0);
      double slope = 0, offset = 0;  // the uniform set's roll line, from its two most distant bends
      {
        const Pose* lo = &uniform.poses[0];
        const Pose* hi = &uniform.poses[0];
        for (const Pose& p : uniform.poses) {
          if (terms(p).bend < terms(*lo).bend) lo = &p;
          if (terms(p).bend > terms(*hi).bend) hi = &p;
        }
        slope = (reference_twist(hi->local_rotation[elbow], fore) - reference_twist(lo->local_rotation[elbow], fore)) /
                (terms(*hi).bend - terms(*lo).bend);
        offset = reference_twist(lo->local_rotation[elbow], fore) - slope * terms(*lo).bend;
      }
      for (const Pose& p : jittered.poses) {
        const Eigen::Vector3d v = p.local_rotation[elbow] * fore;
        CHECK(std::abs(v.dot(n)) < 1e-6);
        CHECK(terms(p).bend <= 145.0 * M_PI / 180 + 1e-9);
        CHECK(reference_twist(p.local_rotation[elbow], fore) == doctest::Approx(offset + slope * terms(p).bend).epsilon(1e-6));
      }
    }
    // A malformed spec names what is missing or out of range
    CHECK(error_message([&] { (void)make_pose_set("upper-body-elbow-near:200:4:" + k_clip_02_01, body); })
              .find("expected upper-body-elbow-near:N:seed:JITTER_DEG:FILE[:stride]") != std::string::npos);
    CHECK(error_message([&] { (void)make_pose_set("upper-body-elbow-near:200:4:95:" + k_clip_02_01, body); })
              .find("JITTER_DEG must be a number in 0..90, got '95'") != std::string::npos);
  }

  TEST_CASE("upper-body-elbow lets the arms rest on the body as the clips' do: at most 2.5 cm below its skin, 3 cm apart") {
    // Given the clip-elbow sampler, the plain one, a train clip whose arms hang at the sides, and
    // the body without its arms
    const Body& body = default_body();
    const ArmObstacles obstacles = test::body_without_arms(body);
    const PoseSet sampled = make_pose_set("upper-body-elbow:150:4:" + k_clip_02_01 + ":4", body);
    const PoseSet plain = make_pose_set("upper-body:150:4", body);
    const PoseSet clip = make_pose_set(std::string("bvh-upper-body:") + MOCAP_DATA_DIR "/bvh/train/cmu_02_05_from_amc.bvh:8", body);
    // Per pose: the deepest axis point below the skin, the nearest approach to a non-arm vertex,
    // and the arms' nearest approach to each other (points 5 mm apart: at least the axes' distance)
    struct Contact {
      double depth_m = 0, clearance_m = 1e9, arms_m = 1e9;
    };
    const auto contact = [&](const Pose& pose) {
      Contact c;
      std::vector<Eigen::Vector3d> axis[2];
      for (int side = 0; side < 2; ++side) {
        const std::string x = side == 0 ? "L" : "R";
        for (const Eigen::Vector3d& q : test::arm_axis_points(body, pose, x, 0.12, 0.01)) {
          c.depth_m = std::max(c.depth_m, test::depth_below_skin_m(obstacles, q, 0.045));
          for (const Eigen::Vector3d& p : obstacles.points) c.clearance_m = std::min(c.clearance_m, (p - q).norm());
        }
        axis[side] = test::arm_axis_points(body, pose, x, 0.0, 0.005);
      }
      for (const Eigen::Vector3d& a : axis[0])
        for (const Eigen::Vector3d& b : axis[1]) c.arms_m = std::min(c.arms_m, (a - b).norm());
      return c;
    };
    int32_t touching = 0, near_arms = 0;
    for (size_t i = 0; i < sampled.poses.size(); ++i) {
      CAPTURE(i);
      const Contact c = contact(sampled.poses[i]);
      // Then no sampled axis goes deeper than 2.5 cm below the skin of the nearest vertex within
      // 4.5 cm (the sampler tests every 1 cm, this test at other points: 3 mm of slack) and the
      // arms keep 3 cm apart, ...
      CHECK(c.depth_m <= 0.025 + 0.003);
      CHECK(c.arms_m >= 0.03 - 1e-9);
      touching += c.clearance_m < 0.045 ? 1 : 0;
      near_arms += c.arms_m < 0.08 ? 1 : 0;
    }
    // ... many sampled arms come nearer the body than the plain sampler's 4.5 cm, some arm pairs
    // nearer each other than its 8 cm, and the plain sampler keeps its rule
    MESSAGE("upper-body-elbow: " << touching << " of " << sampled.poses.size() << " poses within 4.5 cm of the body, "
                                 << near_arms << " with the arms within 8 cm");
    CHECK(touching > static_cast<int32_t>(sampled.poses.size()) / 5);
    CHECK(near_arms > 0);
    for (const Pose& p : plain.poses) CHECK(contact(p).clearance_m >= 0.045 - 0.001);
    // And the clip's frames, most of which come nearer the body than the plain rule's 4.5 cm,
    // all keep this one
    int32_t clip_near = 0, clip_deep = 0;
    for (const Pose& p : clip.poses) {
      const Contact c = contact(p);
      clip_near += c.clearance_m < 0.045 ? 1 : 0;
      clip_deep += c.depth_m > 0.025 ? 1 : 0;
    }
    MESSAGE("cmu_02_05: " << clip_near << " of " << clip.poses.size() << " frames within 4.5 cm, " << clip_deep << " deeper than 2.5 cm");
    CHECK(clip_near > static_cast<int32_t>(clip.poses.size()) / 2);
    CHECK(clip_deep == 0);
  }

  TEST_CASE("bvh-upper-body-mirrored poses give each arm the other's clip motion, reflected in the body's x = 0 plane") {
    // Given a train clip's upper body and its mirror image
    const Body& body = default_body();
    const PoseSet clip = make_pose_set("bvh-upper-body:" + k_clip_02_01 + ":4", body);
    const PoseSet mirrored = make_pose_set("bvh-upper-body-mirrored:" + k_clip_02_01 + ":4", body);
    REQUIRE(mirrored.poses.size() == clip.poses.size());
    CHECK(mirrored.active_joints == clip.active_joints);
    CHECK(mirrored.frame_time_s == clip.frame_time_s);
    const Eigen::Vector3d reflect(-1, 1, 1);
    // (the rest skeleton's x-asymmetry: how far a left joint head is from its right one's mirror image)
    const std::vector<Eigen::Vector3d> heads = rest_heads_m(body.skeleton);
    double rest_asymmetry_m = 0;
    for (int32_t j = 0; j < body.skeleton.joint_count(); ++j) {
      const std::string& name = body.skeleton.names[static_cast<size_t>(j)];
      if (name.size() < 2 || name.compare(name.size() - 2, 2, ".L") != 0) continue;
      const int32_t r = body.skeleton.find(name.substr(0, name.size() - 2) + ".R");
      REQUIRE(r >= 0);
      rest_asymmetry_m = std::max(rest_asymmetry_m, (heads[j] - heads[r].cwiseProduct(reflect)).norm());
    }
    // Then each side's elbow and wrist lie where the clip's other side's lie, reflected, ...
    double worst_m = 0, moved_m = 0;
    for (size_t f = 0; f < clip.poses.size(); ++f) {
      const std::vector<Eigen::Isometry3d> a = world_from_joint(body.skeleton, clip.poses[f]);
      const std::vector<Eigen::Isometry3d> b = world_from_joint(body.skeleton, mirrored.poses[f]);
      for (const char* joint : {"lowerarm01", "wrist"}) {
        const int32_t left = body.skeleton.find(std::string(joint) + ".L"), right = body.skeleton.find(std::string(joint) + ".R");
        for (const auto& [mine, theirs] : {std::pair{left, right}, std::pair{right, left}}) {
          worst_m = std::max(worst_m, (b[mine].translation() - a[theirs].translation().cwiseProduct(reflect)).norm());
          moved_m = std::max(moved_m, (b[mine].translation() - a[mine].translation()).norm());
        }
      }
      // ... as the spec says: the other side's local rotation (w, x, -y, -z), every other joint as the clip's
      for (int32_t j = 0; j < body.skeleton.joint_count(); ++j) {
        const std::string& name = body.skeleton.names[static_cast<size_t>(j)];
        const Eigen::Quaterniond& q = mirrored.poses[f].local_rotation[static_cast<size_t>(j)];
        if (!is_upper_body_joint(name)) {
          CHECK(q.coeffs() == clip.poses[f].local_rotation[static_cast<size_t>(j)].coeffs());
          continue;
        }
        const std::string other = name.substr(0, name.size() - 1) + (name.back() == 'L' ? "R" : "L");
        const Eigen::Quaterniond& o = clip.poses[f].local_rotation[static_cast<size_t>(body.skeleton.find(other))];
        CHECK(q.coeffs() == Eigen::Quaterniond(o.w(), o.x(), -o.y(), -o.z()).coeffs());
      }
    }
    // (the shipped skeleton is mirror-symmetric to the bit, so the images agree to rounding; and the
    // clip is no mirror image of itself: the mirrored arms are elsewhere)
    MESSAGE("rest skeleton asymmetry " << rest_asymmetry_m << " m; mirrored elbows and wrists within " << worst_m
                                       << " m of the reflected other side; moved by up to " << moved_m << " m");
    CHECK(rest_asymmetry_m <= 1e-9);
    CHECK(worst_m <= 1e-9);
    CHECK(moved_m > 0.1);
  }

  TEST_CASE("upper-body-sweep moves both arms smoothly through upper-body-elbow's poses: overhead, across, behind the head") {
    // Given a sweep, the same again, one of another seed, and the sampler whose poses it sweeps through
    const Body& body = default_body();
    const std::string file = k_clip_02_01 + ":4";
    const PoseSet sweep = make_pose_set("upper-body-sweep:1500:1:" + file, body);
    const PoseSet again = make_pose_set("upper-body-sweep:1500:1:" + file, body);
    const PoseSet other = make_pose_set("upper-body-sweep:1500:2:" + file, body);
    const PoseSet sampled = make_pose_set("upper-body-elbow:300:1:" + file, body);
    REQUIRE(sweep.poses.size() == 1500);
    CHECK(sweep.frame_time_s == doctest::Approx(1.0 / 30.0));
    CHECK(sweep.active_joints == upper_body_joints());
    bool same = true, differs = false;
    for (size_t i = 0; i < sweep.poses.size(); ++i) {
      same = same && same_pose(sweep.poses[i], again.poses[i]);
      differs = differs || !same_pose(sweep.poses[i], other.poses[i]);
    }
    CHECK(same);
    CHECK(differs);

    // The sampler's rule, with the 3 mm of slack of the contact test above (this tests other points
    // along the axes than the sampler)
    const ClearanceGrid grid(test::body_without_arms(body), k_arm_clearance_m, ArmContact{true, 0.025 + 0.003, 0.03});
    const std::vector<Eigen::Vector3d> heads = rest_heads_m(body.skeleton);
    const Eigen::Vector3d head = heads[body.skeleton.find("head")];
    RestArm arms[2] = {rest_arm_of(body, "L"), rest_arm_of(body, "R")};
    Eigen::Vector3d hinge[2];  // the sampled set's hinge: the normal of its forearms' plane
    for (int side = 0; side < 2; ++side) {
      Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
      for (const Pose& p : sampled.poses) {
        const Eigen::Vector3d v = p.local_rotation[arms[side].elbow] * arms[side].fore;
        scatter += v * v.transpose();
      }
      hinge[side] = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors().col(0);
    }
    int32_t broken = 0, overhead = 0, across = 0, behind_head = 0, slow = 0, fast_run = 0, longest_fast_run = 0;
    double largest_step_deg = 0;
    for (size_t f = 0; f < sweep.poses.size(); ++f) {
      CAPTURE(f);
      const Pose& pose = sweep.poses[f];
      const std::vector<Eigen::Isometry3d> world = world_from_joint(body.skeleton, pose);
      bool ok = true;
      std::vector<Eigen::Vector3d> axis[2];
      for (int side = 0; side < 2; ++side) {
        const std::string x = side == 0 ? "L" : "R";
        const auto& [shoulder, elbow, upper, fore] = arms[side];
        const Eigen::Vector3d shoulder_m = world[shoulder].translation();
        const Eigen::Vector3d wrist_m = world[body.skeleton.find("wrist." + x)].translation();
        const Eigen::Vector3d direction = (world[elbow].translation() - shoulder_m).normalized();
        // Every frame keeps the sampler's rules: the swing cone, the twist range (mirrored on the
        // right), the clips' hinge, the flexion limit and the body's clearance ...
        ok = ok && test::angle_deg(direction, Eigen::Vector3d(side == 0 ? 1.0 : -1.0, 0.0, 1.0)) <= 120.0 + 1e-6;
        const double twist_deg = (side == 0 ? 1.0 : -1.0) * reference_twist(pose.local_rotation[shoulder], upper) * 180 / M_PI;
        ok = ok && twist_deg >= -60.0 - 1e-6 && twist_deg <= 90.0 + 1e-6;
        const Eigen::Vector3d v = pose.local_rotation[elbow] * fore;
        ok = ok && std::abs(v.dot(hinge[side])) < 1e-6 && std::acos(std::clamp(v.dot(upper), -1.0, 1.0)) <= 145.0 * M_PI / 180 + 1e-9;
        for (const Eigen::Vector3d& q : test::arm_axis_points(body, pose, x, 0.12, 0.01)) ok = ok && grid.clear(q);
        axis[side] = test::arm_axis_points(body, pose, x, 0.0, 0.005);
        // (where it goes: an elbow above its shoulder, the upper arm over 30° above the horizontal;
        // a wrist across the body's midline; a hand behind the head: a wrist above the shoulders,
        // behind the head joint and within 20 cm of it sideways and upwards)
        overhead += direction.y() > std::sin(30.0 * M_PI / 180) ? 1 : 0;
        across += (side == 0 ? wrist_m.x() < 0 : wrist_m.x() > 0) ? 1 : 0;
        behind_head += wrist_m.y() > shoulder_m.y() && wrist_m.z() < head.z() && std::abs(wrist_m.x() - head.x()) < 0.2 &&
                               wrist_m.y() < head.y() + 0.2
                           ? 1
                           : 0;
      }
      // ... and the arms' axes keep 3 cm apart (points 5 mm apart: at least the axes' distance)
      for (const Eigen::Vector3d& a : axis[0])
        for (const Eigen::Vector3d& b : axis[1]) ok = ok && (a - b).norm() >= 0.03 - 1e-9;
      broken += ok ? 0 : 1;
      if (f == 0) continue;
      // No joint turns more than 240°/s allows in a frame (8°, with a margin); some move fast
      // (150°/s, for a while), some slowly (under 30°/s)
      double step_deg = 0;
      for (size_t j = 0; j < pose.local_rotation.size(); ++j)
        step_deg = std::max(step_deg, pose.local_rotation[j].angularDistance(sweep.poses[f - 1].local_rotation[j]) * 180 / M_PI);
      largest_step_deg = std::max(largest_step_deg, step_deg);
      fast_run = step_deg >= 150.0 / 30 ? fast_run + 1 : 0;
      longest_fast_run = std::max(longest_fast_run, fast_run);
      slow += step_deg > 0 && step_deg < 30.0 / 30 ? 1 : 0;
    }
    MESSAGE("upper-body-sweep: of 3000 arm frames " << overhead << " overhead, " << across << " across, " << behind_head
                                                    << " behind the head; largest step " << largest_step_deg << "°, "
                                                    << longest_fast_run << " frames in a row at 150°/s or more, " << slow
                                                    << " frames under 30°/s");
    CHECK(broken == 0);
    CHECK(largest_step_deg <= 9.0);
    CHECK(overhead > 0);
    CHECK(across > 0);
    CHECK(behind_head > 0);
    CHECK(longest_fast_run >= 5);
    CHECK(slow > 30);

    // A malformed spec names the spec and what is wrong
    CHECK(error_message([&] { (void)make_pose_set("upper-body-sweep:0:1:" + file, body); }) ==
          "spec 'upper-body-sweep:0:1:" + file + "': N must be an integer in 1..10000000, got '0'");
    CHECK(error_message([&] { (void)make_pose_set("upper-body-sweep:10:1", body); }) ==
          "spec 'upper-body-sweep:10:1': expected upper-body-sweep:N:seed:FILE[:stride], no FILE");
    CHECK(error_message([&] { (void)make_pose_set("upper-body-sweep:10:1:" + k_clip_02_01 + ":0", body); }) ==
          "spec 'upper-body-sweep:10:1:" + k_clip_02_01 + ":0': stride must be a positive integer, got '0'");
  }
}

}  // namespace
}  // namespace mocap::sim
