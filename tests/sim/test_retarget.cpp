// Retargeting CMU clips onto the shipped body.
#include <mocap/sim/error.h>
#include <mocap/sim/retarget.h>

#include <doctest/doctest.h>

#include <cmath>
#include <functional>

#include "sim_test_support.h"

namespace mocap::sim {
namespace {

using test::default_body;
using test::angle_deg;
using test::error_message;

struct Limb {
  const char* name;
  const char* clip_from;
  const char* clip_to;
  const char* body_from;
  const char* body_to;
};
constexpr Limb k_limbs[] = {
    {"left upper arm", "LeftArm", "LeftForeArm", "upperarm01.L", "lowerarm01.L"},
    {"left forearm", "LeftForeArm", "LeftHand", "lowerarm01.L", "wrist.L"},
    {"right upper arm", "RightArm", "RightForeArm", "upperarm01.R", "lowerarm01.R"},
    {"right forearm", "RightForeArm", "RightHand", "lowerarm01.R", "wrist.R"},
    {"left thigh", "LeftUpLeg", "LeftLeg", "upperleg01.L", "lowerleg01.L"},
    {"left shin", "LeftLeg", "LeftFoot", "lowerleg01.L", "foot.L"},
    {"right thigh", "RightUpLeg", "RightLeg", "upperleg01.R", "lowerleg01.R"},
    {"right shin", "RightLeg", "RightFoot", "lowerleg01.R", "foot.R"},
};

// Worst angle between the body's limbs and the clip's bones over `frames` frames of a clip.
double worst_limb_angle_deg(const std::string& path, const RetargetOptions& options, int32_t frames) {
  const BvhClip clip = read_bvh(path);
  const Body& body = default_body();
  const Retargeter retargeter(clip, body, options);
  const int32_t first = clip.frame_count() - retargeter.frame_count();
  double worst = 0;
  for (int32_t i = 0; i < frames; ++i) {
    const int32_t f = static_cast<int32_t>((static_cast<int64_t>(i) * (retargeter.frame_count() - 1)) / std::max(1, frames - 1));
    const std::vector<Eigen::Isometry3d> body_world = world_from_joint(body.skeleton, retargeter.pose(f));
    const std::vector<Eigen::Isometry3d> clip_world = bvh_world_from_joint(clip, first + f, k_cmu_metres_per_unit);
    for (const Limb& limb : k_limbs) {
      const auto head = [](const std::vector<Eigen::Isometry3d>& w, int32_t j) { return w[static_cast<size_t>(j)].translation(); };
      const Eigen::Vector3d clip_bone = head(clip_world, clip.find(limb.clip_to)) - head(clip_world, clip.find(limb.clip_from));
      const Eigen::Vector3d body_bone = head(body_world, body.skeleton.find(limb.body_to)) - head(body_world, body.skeleton.find(limb.body_from));
      worst = std::max(worst, angle_deg(clip_bone, body_bone));
    }
  }
  return worst;
}

TEST_SUITE("retarget") {
  TEST_CASE("a retargeted CMU frame puts the body's arms and legs along the clip's bones") {
    for (const char* name : {"cmu_02_05_from_amc.bvh", "cmu_13_29_cgspeed_60fps.bvh", "cmu_01_01_cgspeed.bvh"}) {
      CAPTURE(std::string(name));
      const double worst_deg = worst_limb_angle_deg(std::string(MOCAP_DATA_DIR "/bvh/train/") + name, {}, 25);
      MESSAGE(std::string(name) << ": worst limb angle " << worst_deg << " deg");
      CHECK(worst_deg < 2.0);
    }
  }

  TEST_CASE("with the root rotation pinned the limbs still follow the clip's bones relative to the hips") {
    // Pinning the root rotation removes the same rotation from every clip bone, so compare the
    // bones in the hips' frame: the clip FK is run on a copy with the root rotation zeroed.
    BvhClip clip = read_bvh(MOCAP_DATA_DIR "/bvh/train/cmu_02_10_from_amc.bvh");
    for (auto& frame : clip.frames) frame[3] = frame[4] = frame[5] = 0;
    const Body& body = default_body();
    RetargetOptions pinned;
    pinned.pin_root_rotation = true;
    pinned.pin_root_translation = true;
    const Retargeter a(clip, body, pinned);
    const Retargeter b(read_bvh(MOCAP_DATA_DIR "/bvh/train/cmu_02_10_from_amc.bvh"), body, pinned);
    for (int32_t f = 0; f < a.frame_count(); f += 97) {
      const Pose pa = a.pose(f);
      const Pose pb = b.pose(f);
      CHECK(pb.root_translation_m.norm() == 0.0);
      CHECK(pb.local_rotation[0].angularDistance(Eigen::Quaterniond::Identity()) < 1e-12);
      for (size_t j = 0; j < pa.local_rotation.size(); ++j) CHECK(pa.local_rotation[j].angularDistance(pb.local_rotation[j]) < 1e-9);
    }
  }

  TEST_CASE("the clip's rest pose becomes a T-pose of the body with straight elbows and legs") {
    BvhClip clip = read_bvh(MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh");
    clip.frames.resize(1);
    std::fill(clip.frames[0].begin(), clip.frames[0].end(), 0.0);
    const Body& body = default_body();
    const std::vector<Eigen::Isometry3d> world = world_from_joint(body.skeleton, Retargeter(clip, body).pose(0));
    const auto bone = [&](const char* from, const char* to) {
      return Eigen::Vector3d(world[static_cast<size_t>(body.skeleton.find(to))].translation() -
                             world[static_cast<size_t>(body.skeleton.find(from))].translation());
    };
    CHECK(angle_deg(bone("upperarm01.L", "lowerarm01.L"), Eigen::Vector3d::UnitX()) < 1.0);
    CHECK(angle_deg(bone("lowerarm01.L", "wrist.L"), Eigen::Vector3d::UnitX()) < 1.0);
    CHECK(angle_deg(bone("upperarm01.R", "lowerarm01.R"), -Eigen::Vector3d::UnitX()) < 1.0);
    CHECK(angle_deg(bone("lowerarm01.R", "wrist.R"), -Eigen::Vector3d::UnitX()) < 1.0);
    // CMU's rest legs splay by about 20° (LeftLeg offset 2.6, -7.1, 0): the shin follows the thigh.
    CHECK(angle_deg(bone("upperleg01.L", "lowerleg01.L"), bone("lowerleg01.L", "foot.L")) < 1.0);
    // The torso stays as modelled.
    CHECK(angle_deg(bone("spine05", "spine01"), Eigen::Vector3d::UnitY()) < 10.0);
  }

  TEST_CASE("the synthetic T-pose frame of cgspeed files is skipped and the root moves relative to the first frame") {
    const Body& body = default_body();
    const BvhClip cgspeed = read_bvh(MOCAP_DATA_DIR "/bvh/train/cmu_12_03_cgspeed.bvh");
    const Retargeter r(cgspeed, body);
    CHECK(r.frame_count() == cgspeed.frame_count() - 1);
    CHECK(r.frame_time_s() == doctest::Approx(cgspeed.frame_time_s));
    CHECK(r.pose(0).root_translation_m.norm() == 0.0);
    const BvhClip amc = read_bvh(MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh");
    const Retargeter walk(amc, body);
    CHECK(walk.frame_count() == amc.frame_count());
    // A walk covers ground: the root travels, scaled from CMU units to the body's leg length.
    const Pose last = walk.pose(walk.frame_count() - 1);
    const Eigen::Vector3d clip_travel_units(amc.frames.back()[0] - amc.frames[0][0], amc.frames.back()[1] - amc.frames[0][1],
                                            amc.frames.back()[2] - amc.frames[0][2]);
    const double ratio = last.root_translation_m.norm() / (clip_travel_units.norm() * k_cmu_metres_per_unit);
    CHECK(clip_travel_units.norm() * k_cmu_metres_per_unit > 1.0);
    CHECK(ratio > 0.85);
    CHECK(ratio < 1.1);
    CHECK(last.root_translation_m.normalized().dot(clip_travel_units.normalized()) == doctest::Approx(1.0).epsilon(1e-9));
    CHECK_THROWS_AS(walk.pose(walk.frame_count()), Error);
  }

  TEST_CASE("a clip without a mapped joint is rejected naming the clip and the joint") {
    BvhClip clip = read_bvh(MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh");
    clip.joints[static_cast<size_t>(clip.find("LeftForeArm"))].name = "LeftElbow";
    CHECK(error_message([&] { Retargeter(clip, default_body()); }) == clip.source_path + ": unknown joint 'LeftForeArm'");
  }
}

}  // namespace
}  // namespace mocap::sim
