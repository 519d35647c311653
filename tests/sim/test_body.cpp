// Body loading, forward kinematics and skinning on the shipped MakeHuman body.
#include <mocap/sim/body.h>
#include <mocap/sim/error.h>
#include <mocap/sim/skinning.h>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <new>

#include "sim_test_support.h"

// Counts heap allocations so the test can prove skin() allocates nothing once sized. It only
// counts and forwards to malloc, so it is transparent to the other suites in this executable.
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// GCC pairs its built-in knowledge of operator new with free() and warns; here both sides are ours.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace mocap::sim {
namespace {

using test::default_body;
using test::error_message;

TEST_SUITE("body") {
  TEST_CASE("the shipped body loads with its 163 joints, 13380 vertices and 26756 triangles") {
    const Body& body = default_body();
    CHECK(body.skeleton.joint_count() == 163);
    CHECK(body.vertex_count() == 13380);
    CHECK(body.triangles.size() == 26756);
    CHECK(body.skeleton.names[0] == "root");
    CHECK(body.skeleton.parent[0] == -1);
    for (int32_t j = 1; j < body.skeleton.joint_count(); ++j) {
      CHECK(body.skeleton.parent[static_cast<size_t>(j)] >= 0);
      CHECK(body.skeleton.parent[static_cast<size_t>(j)] < j);
    }
    for (const auto& w : body.skin_weights) CHECK(w[0] + w[1] + w[2] + w[3] == doctest::Approx(1.0).epsilon(1e-6));
  }

  TEST_CASE("forward kinematics of the rest pose puts every joint head where the joints file says") {
    const Body& body = default_body();
    std::ifstream in(MOCAP_DATA_DIR "/mesh/makehuman_body_default_rig_joints.json");
    REQUIRE(in);
    const nlohmann::json file = nlohmann::json::parse(in);
    const std::vector<Eigen::Isometry3d> world = world_from_joint(body.skeleton, rest_pose(body.skeleton));
    REQUIRE(file["joints"].size() == 163);
    for (const auto& joint : file["joints"]) {
      const int32_t j = body.skeleton.find(joint["name"].get<std::string>());
      REQUIRE(j >= 0);
      const Eigen::Vector3d head(joint["head"][0].get<double>(), joint["head"][1].get<double>(), joint["head"][2].get<double>());
      // The file rounds to 5 decimals.
      CHECK((world[static_cast<size_t>(j)].translation() - head).norm() < 1e-5);
      CHECK(world[static_cast<size_t>(j)].linear().isIdentity(1e-12));
      const auto parent = joint["parent"];
      if (parent.is_null()) {
        CHECK(body.skeleton.parent[static_cast<size_t>(j)] == -1);
      } else {
        CHECK(body.skeleton.names[static_cast<size_t>(body.skeleton.parent[static_cast<size_t>(j)])] == parent.get<std::string>());
      }
    }
  }

  TEST_CASE("skinning at the rest pose reproduces the bind pose") {
    const Body& body = default_body();
    std::vector<Eigen::Vector3f> positions;
    skin(body, rest_pose(body.skeleton), positions);
    REQUIRE(positions.size() == body.rest_positions_m.size());
    float worst_m = 0;
    for (size_t v = 0; v < positions.size(); ++v) worst_m = std::max(worst_m, (positions[v] - body.rest_positions_m[v]).norm());
    CHECK(worst_m < 1e-5f);
  }

  TEST_CASE("a vertex driven by one joint moves rigidly with that joint") {
    const Body& body = default_body();
    const int32_t shoulder = body.skeleton.require("upperarm01.L", "test");
    const int32_t elbow = body.skeleton.require("lowerarm01.L", "test");
    Pose pose = rest_pose(body.skeleton);
    pose.root_translation_m = Eigen::Vector3d(0.1, -0.2, 0.3);
    pose.local_rotation[0] = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0, 1, 0));
    pose.local_rotation[static_cast<size_t>(shoulder)] = Eigen::AngleAxisd(1.2, Eigen::Vector3d(0.3, 0.1, 1).normalized());
    pose.local_rotation[static_cast<size_t>(elbow)] = Eigen::AngleAxisd(-0.5, Eigen::Vector3d(1, 0, 0));
    const std::vector<Eigen::Isometry3d> world = world_from_joint(body.skeleton, pose);
    const Eigen::Vector3d head = rest_heads_m(body.skeleton)[static_cast<size_t>(elbow)];
    std::vector<Eigen::Vector3f> positions;
    skin(body, pose, positions);
    int checked = 0;
    for (size_t v = 0; v < positions.size(); ++v) {
      // MakeHuman's forearm has a few dozen vertices weighted to lowerarm01 alone.
      if (body.skin_joints[v][0] != elbow || body.skin_weights[v][0] < 0.9999f) continue;
      const Eigen::Vector3d expected = world[static_cast<size_t>(elbow)] * (body.rest_positions_m[v].cast<double>() - head);
      CHECK((positions[v].cast<double>() - expected).norm() < 1e-5);
      ++checked;
    }
    CHECK(checked > 10);
  }

  TEST_CASE("skinning allocates nothing once the output is sized") {
    const Body& body = default_body();
    Pose pose = rest_pose(body.skeleton);
    std::vector<Eigen::Vector3f> positions;
    skin(body, pose, positions);
    pose.local_rotation[5] = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX());
    const long before = g_allocations.load();
    skin(body, pose, positions);
    CHECK(g_allocations.load() == before);
  }

  TEST_CASE("the rest normals are unit vectors that point out of the body") {
    const Body& body = default_body();
    const std::vector<Eigen::Vector3d> normals = body.rest_normals();
    REQUIRE(normals.size() == body.rest_positions_m.size());
    // Out of the body: a point 5 mm along the normal is farther from the torso's axis (the
    // vertical through the hips' and neck's mean) than the vertex, for nearly every torso vertex
    const std::vector<uint8_t> part = body.vertex_part();
    const uint8_t torso = find_part(body, "torso");
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    int32_t torso_vertices = 0, outward = 0, unit = 0;
    for (size_t v = 0; v < normals.size(); ++v) {
      unit += std::abs(normals[v].norm() - 1.0) < 1e-9 ? 1 : 0;
      if (part[v] != torso) continue;
      centre += body.rest_positions_m[v].cast<double>();
      ++torso_vertices;
    }
    centre /= torso_vertices;
    const auto radius = [&](const Eigen::Vector3d& p) { return Eigen::Vector2d(p.x() - centre.x(), p.z() - centre.z()).norm(); };
    for (size_t v = 0; v < normals.size(); ++v) {
      if (part[v] != torso) continue;
      const Eigen::Vector3d p = body.rest_positions_m[v].cast<double>();
      outward += radius(p + 0.005 * normals[v]) > radius(p) ? 1 : 0;
    }
    MESSAGE(unit << " of " << normals.size() << " normals unit; " << outward << " of " << torso_vertices << " torso normals outward");
    CHECK(unit == static_cast<int32_t>(normals.size()));
    CHECK(outward > 0.9 * torso_vertices);
  }

  TEST_CASE("every triangle has a body part and the parts cover head, torso, arms, hands, legs and feet") {
    const Body& body = default_body();
    REQUIRE(body.triangle_part.size() == body.triangles.size());
    CHECK(body.part_names[0] == "background");
    CHECK(body.part_names.size() >= 12);
    CHECK(body.part_names.size() <= 17);
    std::vector<int> triangles_per_part(body.part_names.size(), 0);
    for (uint8_t p : body.triangle_part) {
      REQUIRE(p >= 1);
      REQUIRE(p < body.part_names.size());
      ++triangles_per_part[p];
    }
    for (const std::string name : {"head", "torso", "upper_arm.L", "forearm.L", "hand.L", "upper_arm.R", "forearm.R",
                             "hand.R", "thigh.L", "shin.L", "foot.L", "thigh.R", "shin.R", "foot.R"}) {
      const uint8_t id = find_part(body, name);
      CAPTURE(name);
      REQUIRE(id > 0);
      CHECK(triangles_per_part[id] > 100);
    }
    // Mirror symmetry of the shipped mesh: the two hands get similar triangle counts.
    CHECK(std::abs(triangles_per_part[find_part(body, "hand.L")] - triangles_per_part[find_part(body, "hand.R")]) < 50);
  }

  TEST_CASE("a missing file, a file that is not glTF and a glTF without a skin are rejected naming the file") {
    const std::string missing = MOCAP_TEST_CORPUS_DIR "/no_such_body.glb";
    CHECK(error_message([&] { load_body(missing); }) == missing + ": cannot open file");
    const std::string not_gltf = MOCAP_TEST_CORPUS_DIR "/not_gltf.glb";
    const std::string m1 = error_message([&] { load_body(not_gltf); });
    CHECK(m1.rfind(not_gltf + ": not a valid glTF 2.0 file", 0) == 0);
    CHECK(m1.find('\n') == std::string::npos);
    const std::string truncated = MOCAP_TEST_CORPUS_DIR "/truncated.glb";
    const std::string m2 = error_message([&] { load_body(truncated); });
    CHECK(m2.rfind(truncated + ": not a valid glTF 2.0 file", 0) == 0);
    CHECK(m2.find('\n') == std::string::npos);
    const std::string no_skin = MOCAP_TEST_CORPUS_DIR "/no_skin.gltf";
    CHECK(error_message([&] { load_body(no_skin); }) == no_skin + ": skins: no node has both a mesh and a skin");
  }

  TEST_CASE("asking for a joint the skeleton does not have names the joint and the context") {
    CHECK(error_message([] { default_body().skeleton.require("elbow.X", "rig.toml: actor.joint"); }) ==
          "rig.toml: actor.joint: unknown joint 'elbow.X'");
    CHECK(default_body().skeleton.find("elbow.X") == -1);
  }
}

}  // namespace
}  // namespace mocap::sim
