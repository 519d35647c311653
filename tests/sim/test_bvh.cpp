// BVH reading (any channel order), writing, round trips and rejection of broken files.
#include <mocap/sim/body.h>
#include <mocap/sim/bvh.h>
#include <mocap/sim/error.h>

#include <doctest/doctest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <unistd.h>

#include "sim_test_support.h"

namespace mocap::sim {
namespace {

using test::error_message;

// A path in a fresh temporary directory, removed with its contents at scope exit.
struct TempDir {
  std::string path;
  TempDir() {
    char pattern[] = "/tmp/test_bvh_XXXXXX";
    REQUIRE(mkdtemp(pattern) != nullptr);
    path = pattern;
  }
  ~TempDir() { std::system(("rm -rf '" + path + "'").c_str()); }
};

double rotation_angle_rad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

TEST_SUITE("bvh") {
  TEST_CASE("a CMU clip reads with its 31 joints, 96 channels, frame count and frame time") {
    const BvhClip clip = read_bvh(MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh");
    CHECK(clip.joint_count() == 31);
    CHECK(clip.channel_count() == 96);
    CHECK(clip.joints[0].name == "Hips");
    CHECK(clip.joints[0].channels.size() == 6);
    CHECK(clip.joints[0].channels[3] == BvhChannel::z_rotation);
    CHECK(clip.joints[2].name == "LeftUpLeg");
    CHECK(clip.joints[2].parent == 1);
    CHECK(clip.joints[2].offset.isApprox(Eigen::Vector3d(1.65674, -1.80282, 0.62477)));
    CHECK(clip.joints[5].has_end_site);
    CHECK(clip.frame_time_s == doctest::Approx(1.0 / 120).epsilon(1e-4));
    CHECK(clip.frame_count() > 100);
    for (const auto& frame : clip.frames) REQUIRE(frame.size() == 96);
  }

  TEST_CASE("read, write and read again gives the same joints, channels, offsets and frames") {
    TempDir dir;
    for (const char* name : {"train/cmu_02_05_from_amc.bvh", "train/cmu_01_01_cgspeed.bvh", "heldout/cmu_09_06_from_amc.bvh"}) {
      CAPTURE(std::string(name));
      const BvhClip a = read_bvh(std::string(MOCAP_DATA_DIR "/bvh/") + name);
      const std::string path = dir.path + "/copy.bvh";
      write_bvh(path, a);
      const BvhClip b = read_bvh(path);
      REQUIRE(b.joint_count() == a.joint_count());
      for (int32_t j = 0; j < a.joint_count(); ++j) {
        const BvhJoint& ja = a.joints[static_cast<size_t>(j)];
        const BvhJoint& jb = b.joints[static_cast<size_t>(j)];
        CHECK(ja.name == jb.name);
        CHECK(ja.parent == jb.parent);
        CHECK(ja.channels == jb.channels);
        CHECK((ja.offset - jb.offset).norm() < 1e-4);
        CHECK(ja.has_end_site == jb.has_end_site);
        CHECK((ja.end_site_offset - jb.end_site_offset).norm() < 1e-4);
      }
      CHECK(b.frame_time_s == doctest::Approx(a.frame_time_s).epsilon(1e-9));
      REQUIRE(b.frame_count() == a.frame_count());
      double worst = 0;
      for (size_t f = 0; f < a.frames.size(); ++f) {
        for (size_t c = 0; c < a.frames[f].size(); ++c) worst = std::max(worst, std::abs(a.frames[f][c] - b.frames[f][c]));
      }
      CHECK(worst < 1e-4);
    }
  }

  TEST_CASE("rotation channels in any order compose in file order") {
    TempDir dir;
    const std::string path = dir.path + "/xyz.bvh";
    {
      std::ofstream out(path);
      out << "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 6 Zposition Xrotation Yposition Yrotation Xposition Zrotation\n"
             " JOINT B\n {\n  OFFSET 1 0 0\n  CHANNELS 3 Yrotation Xrotation Zrotation\n  End Site\n  {\n   OFFSET 1 0 0\n  }\n }\n}\n"
             "MOTION\nFrames: 1\nFrame Time: 0.04\n3 10 2 20 1 30 40 50 60\n";
    }
    const BvhClip clip = read_bvh(path);
    const auto deg = [](double d) { return d * M_PI / 180.0; };
    const Eigen::Quaterniond root_expected = Eigen::AngleAxisd(deg(10), Eigen::Vector3d::UnitX()) *
                                             Eigen::AngleAxisd(deg(20), Eigen::Vector3d::UnitY()) *
                                             Eigen::AngleAxisd(deg(30), Eigen::Vector3d::UnitZ());
    const Eigen::Quaterniond b_expected = Eigen::AngleAxisd(deg(40), Eigen::Vector3d::UnitY()) *
                                          Eigen::AngleAxisd(deg(50), Eigen::Vector3d::UnitX()) *
                                          Eigen::AngleAxisd(deg(60), Eigen::Vector3d::UnitZ());
    CHECK(rotation_angle_rad(bvh_local_rotation(clip, 0, 0), root_expected) < 1e-12);
    CHECK(rotation_angle_rad(bvh_local_rotation(clip, 0, 1), b_expected) < 1e-12);
    const std::vector<Eigen::Isometry3d> world = bvh_world_from_joint(clip, 0, 0.5);
    CHECK(world[0].translation().isApprox(Eigen::Vector3d(1, 2, 3) * 0.5));
    CHECK(world[1].translation().isApprox(world[0].translation() + root_expected * Eigen::Vector3d(0.5, 0, 0)));
  }

  TEST_CASE("body poses written as BVH read back to the same rotations and joint positions") {
    const Body body = load_body(default_body_path());
    std::mt19937_64 random(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Pose> poses(5, rest_pose(body.skeleton));
    for (Pose& pose : poses) {
      pose.root_translation_m = Eigen::Vector3d(u(random), u(random), u(random));
      for (auto& q : pose.local_rotation) q = Eigen::Quaterniond(u(random), u(random), u(random), u(random)).normalized();
    }
    // Gimbal lock of Z·Y·X Euler angles: a pitch of exactly 90° must survive too.
    poses[1].local_rotation[7] = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX());
    TempDir dir;
    const std::string path = dir.path + "/captured.bvh";
    write_bvh(path, bvh_from_poses(body.skeleton, poses, 1.0 / 60));
    const BvhClip clip = read_bvh(path);
    REQUIRE(clip.joint_count() == body.skeleton.joint_count());
    REQUIRE(clip.frame_count() == 5);
    CHECK(clip.frame_time_s == doctest::Approx(1.0 / 60));
    CHECK(clip.channel_count() == 3 + 3 * body.skeleton.joint_count());
    for (int32_t f = 0; f < 5; ++f) {
      const std::vector<Eigen::Isometry3d> expected = world_from_joint(body.skeleton, poses[static_cast<size_t>(f)]);
      const std::vector<Eigen::Isometry3d> got = bvh_world_from_joint(clip, f, 1.0);
      for (int32_t c = 0; c < clip.joint_count(); ++c) {
        const int32_t j = body.skeleton.find(clip.joints[static_cast<size_t>(c)].name);
        REQUIRE(j >= 0);
        CHECK((got[static_cast<size_t>(c)].translation() - expected[static_cast<size_t>(j)].translation()).norm() < 1e-6);
        CHECK(rotation_angle_rad(bvh_local_rotation(clip, f, c), poses[static_cast<size_t>(f)].local_rotation[static_cast<size_t>(j)]) < 1e-6);
      }
    }
  }

  TEST_CASE("broken BVH files are rejected with the file and the line") {
    const std::string corpus = MOCAP_TEST_CORPUS_DIR "/";
    CHECK(error_message([&] { read_bvh(corpus + "truncated.bvh"); }) ==
          corpus + "truncated.bvh:21: 8 values, expected 9 (one per channel)");
    CHECK(error_message([&] { read_bvh(corpus + "bad_channel_count.bvh"); }) ==
          corpus + "bad_channel_count.bvh:9: CHANNELS 4 but 3 channel names on the line");
    CHECK(error_message([&] { read_bvh(corpus + "cut_in_hierarchy.bvh"); }) ==
          corpus + "cut_in_hierarchy.bvh:8: unexpected end of file, expected an OFFSET value");
    CHECK(error_message([&] { read_bvh(corpus + "bad_value.bvh"); }) ==
          corpus + "bad_value.bvh:15: value 5 'zero' is not a number");
    CHECK(error_message([&] { read_bvh(corpus + "no_such.bvh"); }) == corpus + "no_such.bvh: cannot open file");
    CHECK(error_message([&] { read_bvh(corpus + "not_gltf.glb"); }) ==
          corpus + "not_gltf.glb:1: expected 'HIERARCHY', got 'this'");
  }

  TEST_CASE("a BVH with fewer frame lines than it announces is rejected as truncated") {
    TempDir dir;
    const std::string path = dir.path + "/short.bvh";
    {
      std::ofstream out(path);
      out << "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation Xrotation\n End Site\n {\n  OFFSET 0 1 0\n }\n}\n"
             "MOTION\nFrames: 3\nFrame Time: 0.04\n1 2 3\n4 5 6\n";
    }
    CHECK(error_message([&] { read_bvh(path); }) == path + ":15: truncated: 'Frames: 3' but 2 frame lines");
  }

  TEST_CASE("writing over an existing file replaces it whole and leaves no temporary file") {
    TempDir dir;
    const std::string path = dir.path + "/clip.bvh";
    { std::ofstream(path) << "old contents\n"; }
    const BvhClip clip = read_bvh(MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh");
    write_bvh(path, clip);
    CHECK(read_bvh(path).frame_count() == clip.frame_count());
    int entries = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir.path)) {
      CHECK(entry.path().filename() == "clip.bvh");
      ++entries;
    }
    CHECK(entries == 1);
    CHECK((std::filesystem::status(path).permissions() & std::filesystem::perms::others_read) != std::filesystem::perms::none);
  }

  TEST_CASE("writing into a missing directory fails naming the file and leaves nothing behind") {
    const BvhClip clip = read_bvh(MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh");
    const std::string path = "/tmp/no_such_directory_for_test_bvh/out.bvh";
    const std::string message = error_message([&] { write_bvh(path, clip); });
    CHECK(message.rfind(path + ": cannot create a temporary file", 0) == 0);
    std::ifstream in(path);
    CHECK(!in);
  }
}

}  // namespace
}  // namespace mocap::sim
