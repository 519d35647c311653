#include <doctest/doctest.h>
#include <mocap/sim/error.h>
#include <mocap/sim/rig.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

using namespace mocap::sim;

namespace {

const std::string kDataDir = MOCAP_DATA_DIR;

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/mocap_test_rig_" + name;
  std::ofstream(path) << text;
  return path;
}

// aniposelib's writer: cam_N tables, five distortions, millimetres, trailing commas.
const char* kAniposeFile = R"([cam_0]
name = "A"
size = [ 1280, 1024,]
matrix = [ [ 1000.0, 0.0, 640.0,], [ 0.0, 1000.0, 512.0,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.1, 0.01, 0.0, 0.0, 0.0,]
rotation = [ 0.0, 0.0, 0.0,]
translation = [ 100.0, -200.0, 3000.0,]

[cam_1]
name = "B"
size = [ 1280, 1024,]
matrix = [ [ 1000.0, 0.0, 640.0,], [ 0.0, 1000.0, 512.0,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.1, 0.01, 0.001, 0.002, 0.003,]
rotation = [ 0.0, 1.5707963267948966, 0.0,]
translation = [ 0.0, 0.0, 2500.0,]

[metadata]
adjusted = false
error = 0.5
)";

}  // namespace

TEST_SUITE("rig") {
  TEST_CASE("the paper rig has two level cameras at plus and minus 45 degrees looking at the chest") {
    const Rig rig = load_rig(kDataDir + "/rigs/paper_2cam.toml");
    REQUIRE(rig.cameras.size() == 2);
    const Eigen::Vector3d chest(0, 0.30, 0.03);
    const double yaw_deg[2] = {45, -45};
    for (size_t c = 0; c < 2; ++c) {
      const Camera& camera = rig.cameras[c];
      CHECK(camera.width_px == 640);
      CHECK(camera.height_px == 480);
      CHECK(camera.intrinsics(0, 0) == 600);
      CHECK(camera.intrinsics(1, 1) == 600);
      const Eigen::Vector3d offset = camera.centre_world() - chest;
      CHECK(offset.norm() == doctest::Approx(3.2).epsilon(1e-12));
      CHECK(std::atan2(offset.x(), offset.z()) * 180 / M_PI == doctest::Approx(yaw_deg[c]).epsilon(1e-9));
      const Eigen::Vector2d pixel = camera.project(chest);
      CHECK(pixel.x() == doctest::Approx(319.5).epsilon(1e-9));
      CHECK(pixel.y() == doctest::Approx(239.5).epsilon(1e-9));
      // Level: the world's up is the image's up (camera -y).
      CHECK((camera.camera_from_world.linear() * Eigen::Vector3d::UnitY()).y() == doctest::Approx(-1).epsilon(1e-12));
    }
  }

  TEST_CASE("the four-camera ring loads with the paper's pair first") {
    const Rig rig = load_rig(kDataDir + "/rigs/ring_4cam.toml");
    REQUIRE(rig.cameras.size() == 4);
    const Rig paper = load_rig(kDataDir + "/rigs/paper_2cam.toml");
    for (size_t c = 0; c < 2; ++c) {
      CHECK((rig.cameras[c].camera_from_world.matrix() - paper.cameras[c].camera_from_world.matrix()).norm() < 1e-12);
    }
    CHECK(rig.cameras[2].centre_world().z() < 0);
    CHECK(rig.cameras[3].centre_world().z() < 0);
  }

  TEST_CASE("the Pose2Sim calibration loads unchanged in metres in file order") {
    RigPlacement identity;
    identity.facing_world = Eigen::Vector3d::UnitZ();
    const Rig rig = load_rig(kDataDir + "/rigs/pose2sim_demo_calib_scene.toml", identity);
    REQUIRE(rig.cameras.size() == 4);
    CHECK(rig.file_unit_m == 1.0);
    CHECK(rig.cameras[0].name == "int_cam01_img");
    CHECK(rig.cameras[3].name == "int_cam04_img");
    CHECK(rig.cameras[0].width_px == 1088);
    CHECK(rig.cameras[0].height_px == 1920);
    CHECK(rig.cameras[0].intrinsics(0, 2) == doctest::Approx(564.6403499852015).epsilon(1e-15));
    CHECK(rig.cameras[0].distortion[3] == doctest::Approx(0.0006503403122568441).epsilon(1e-15));
    CHECK(rig.cameras[0].distortion[4] == 0.0);
    const Eigen::Matrix3d r = rotation_from_rodrigues({1.678784562972848, 1.031972654261743, -0.3910235872501538});
    CHECK((rig.cameras[0].camera_from_world.linear() - r).norm() < 1e-12);
    CHECK((rig.cameras[0].camera_from_world.translation() -
           Eigen::Vector3d(0.2609476905995074, 0.9641586618892432, 2.932963441842366)).norm() < 1e-12);
  }

  TEST_CASE("a placement in the Pose2Sim world puts the actor at the origin with up along +Y") {
    const std::string path = kDataDir + "/rigs/pose2sim_demo_calib_scene.toml";
    RigPlacement identity;
    identity.facing_world = Eigen::Vector3d::UnitZ();
    const Rig raw = load_rig(path, identity);
    // The point nearest to all four optical axes: where the demo's person stands.
    Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> centres;
    for (const Camera& camera : raw.cameras) {
      const Eigen::Vector3d axis = camera.camera_from_world.linear().row(2).transpose();
      const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - axis * axis.transpose();
      a += p;
      b += p * camera.centre_world();
      centres.push_back(camera.centre_world());
    }
    RigPlacement placement;
    placement.actor_position_world = a.ldlt().solve(b);
    placement.up_world = Eigen::Vector3d(0, 0, 2);  // the board's +Z, any length
    const Rig rig = load_rig(path, placement);
    const Eigen::Isometry3d actor_from = actor_from_world(placement, centres);
    CHECK((actor_from * placement.actor_position_world).norm() < 1e-12);
    CHECK((actor_from.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitY()).norm() < 1e-12);
    for (size_t c = 0; c < rig.cameras.size(); ++c) {
      const Camera& camera = rig.cameras[c];
      CHECK((camera.centre_world() - actor_from * centres[c]).norm() < 1e-9);
      // The actor (now the origin) is where every camera looks.
      const Eigen::Vector2d pixel = camera.project(Eigen::Vector3d::Zero());
      CHECK(pixel.x() > 0);
      CHECK(pixel.x() < camera.width_px);
      CHECK(pixel.y() > 0);
      CHECK(pixel.y() < camera.height_px);
    }
    // Default facing: towards the cameras' centroid, horizontally.
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const Camera& camera : rig.cameras) centroid += camera.centre_world();
    CHECK(std::abs(centroid.x()) < 1e-9);
    CHECK(centroid.z() > 0);
  }

  TEST_CASE("an aniposelib file in millimetres loads in metres unless the unit is overridden") {
    const std::string path = write_temp("anipose.toml", kAniposeFile);
    RigPlacement identity;
    identity.facing_world = Eigen::Vector3d::UnitZ();
    const Rig rig = load_rig(path, identity);
    REQUIRE(rig.cameras.size() == 2);
    CHECK(rig.file_unit_m == 1e-3);
    CHECK(rig.cameras[0].name == "A");
    CHECK((rig.cameras[0].camera_from_world.translation() - Eigen::Vector3d(0.1, -0.2, 3.0)).norm() < 1e-12);
    CHECK(rig.cameras[1].distortion[4] == 0.003);
    const Rig metres = load_rig(path, identity, RigUnit::kMetre);
    CHECK(metres.cameras[0].camera_from_world.translation().z() == 3000.0);
    // The default placement keeps heights (up is +Y) and turns the actor to face the cameras:
    // their centroid lands on the actor's +Z axis.
    const Rig placed = load_rig(path);
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (size_t c = 0; c < 2; ++c) {
      CHECK(placed.cameras[c].centre_world().y() == doctest::Approx(rig.cameras[c].centre_world().y()).epsilon(1e-12));
      centroid += placed.cameras[c].centre_world();
    }
    CHECK(std::abs(centroid.x()) < 1e-9);
    CHECK(centroid.z() > 0);
    std::remove(path.c_str());
  }

  TEST_CASE("the metadata unit key decides the unit of our own files") {
    std::string text = kAniposeFile;
    text += "unit = \"m\"\n";
    const std::string path = write_temp("unit_m.toml", text);
    CHECK(load_rig(path).file_unit_m == 1.0);
    std::remove(path.c_str());
    std::string bad = kAniposeFile;
    bad += "unit = \"furlong\"\n";
    const std::string bad_path = write_temp("unit_bad.toml", bad);
    CHECK_THROWS_WITH_AS(load_rig(bad_path), doctest::Contains((bad_path + ":20: metadata.unit").c_str()), Error);
    std::remove(bad_path.c_str());
  }

  TEST_CASE("malformed TOML is rejected with the file and the line") {
    const std::string path = write_temp("broken.toml", "[cam_0]\nname = \"A\"\nsize = [640 480]\nmatrix = 3\n");
    CHECK_THROWS_WITH_AS(load_rig(path), doctest::Contains((path + ":3:").c_str()), Error);
    std::remove(path.c_str());
  }

  TEST_CASE("a missing or bad field is named with its section and line") {
    std::string text = kAniposeFile;
    text.replace(text.find("matrix"), 6, "matrox");
    const std::string path = write_temp("missing.toml", text);
    CHECK_THROWS_WITH_AS(load_rig(path), doctest::Contains((path + ":1: cam_0.matrix: missing").c_str()), Error);
    std::remove(path.c_str());
    std::string three = kAniposeFile;
    three.replace(three.find("-0.1, 0.01, 0.0, 0.0, 0.0,"), 26, "-0.1, 0.01, 0.0,");
    const std::string three_path = write_temp("three.toml", three);
    CHECK_THROWS_WITH_AS(load_rig(three_path), doctest::Contains((three_path + ":5: cam_0.distortions: expected 4 or 5").c_str()), Error);
    std::remove(three_path.c_str());
  }

  TEST_CASE("a missing rig file and a fisheye camera are refused") {
    CHECK_THROWS_WITH_AS(load_rig("/nonexistent/rig.toml"), doctest::Contains("/nonexistent/rig.toml: cannot open"), Error);
    std::string text = kAniposeFile;
    text.insert(text.find("[cam_1]"), "fisheye = true\n");
    const std::string path = write_temp("fisheye.toml", text);
    CHECK_THROWS_WITH_AS(load_rig(path), doctest::Contains("cam_0.fisheye"), Error);
    std::remove(path.c_str());
  }

  TEST_CASE("a rig written as TOML loads back identically") {
    const Rig rig = load_rig(kDataDir + "/rigs/ring_4cam.toml");
    const std::string path = write_temp("roundtrip.toml", rig_to_toml(rig));
    const Rig again = load_rig(path);
    REQUIRE(again.cameras.size() == rig.cameras.size());
    for (size_t c = 0; c < rig.cameras.size(); ++c) {
      CHECK((again.cameras[c].camera_from_world.matrix() - rig.cameras[c].camera_from_world.matrix()).norm() < 1e-12);
      CHECK(again.cameras[c].intrinsics == rig.cameras[c].intrinsics);
    }
    std::remove(path.c_str());
  }

  TEST_CASE("new camera poses are written back in the file's world and unit, every other line kept") {
    const std::string path = write_temp("rewrite.toml", kAniposeFile);
    RigPlacement placement;
    placement.actor_position_world = Eigen::Vector3d(0.2, -0.1, 1.0);
    placement.up_world = Eigen::Vector3d(0, -1, 0.2);
    const Rig rig = load_rig(path, placement);
    std::vector<Camera> moved = rig.cameras;
    for (size_t c = 0; c < moved.size(); ++c) {
      Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
      delta.linear() = Eigen::AngleAxisd(0.01 * double(c + 1), Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
      delta.translation() = Eigen::Vector3d(0.004, -0.002, 0.010 * double(c + 1));
      moved[c].camera_from_world = delta * rig.cameras[c].camera_from_world;
    }
    const std::string text = rig_file_with_poses(rig, moved);
    const std::string again_path = write_temp("rewritten.toml", text);
    const Rig again = load_rig(again_path, placement);
    CHECK(again.file_unit_m == 1e-3);
    REQUIRE(again.cameras.size() == moved.size());
    for (size_t c = 0; c < moved.size(); ++c) {
      CHECK((again.cameras[c].camera_from_world.matrix() - moved[c].camera_from_world.matrix()).norm() < 1e-12);
      CHECK(again.cameras[c].name == rig.cameras[c].name);
      CHECK(again.cameras[c].intrinsics == rig.cameras[c].intrinsics);
      CHECK(again.cameras[c].distortion == rig.cameras[c].distortion);
    }
    // Only the values of rotation and translation changed.
    const auto lines_without_poses = [](const std::string& t) {
      std::istringstream in(t);
      std::string line, kept;
      while (std::getline(in, line))
        if (line.rfind("rotation", 0) != 0 && line.rfind("translation", 0) != 0 && line.rfind("facing", 0) != 0)
          kept += line + "\n";
      return kept;
    };
    CHECK(lines_without_poses(text) == lines_without_poses(kAniposeFile));
    CHECK(text != kAniposeFile);
    // The facing came from the cameras, which moved: the file keeps the one the rig was loaded with.
    CHECK(text.find("[metadata]\nfacing = [") != std::string::npos);
    // The unchanged poses give the file's numbers back.
    const Rig same = load_rig(write_temp("same.toml", rig_file_with_poses(rig, rig.cameras)), placement);
    for (size_t c = 0; c < rig.cameras.size(); ++c)
      CHECK((same.cameras[c].camera_from_world.matrix() - rig.cameras[c].camera_from_world.matrix()).norm() < 1e-12);
    std::remove(path.c_str());
    std::remove(again_path.c_str());
  }

  TEST_CASE("writing poses for another number of cameras is refused") {
    const Rig rig = load_rig(kDataDir + "/rigs/paper_2cam.toml");
    std::vector<Camera> three = rig.cameras;
    three.push_back(rig.cameras[0]);
    CHECK_THROWS_WITH_AS(rig_file_with_poses(rig, three), doctest::Contains("2 camera tables, but 3 cameras"), Error);
  }
}
