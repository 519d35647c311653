// The parametric body on the shipped MakeHuman mesh: each factor changes what it names, and the
// spec and file parser refuses what it cannot use.
#include <mocap/sim/body_shape.h>
#include <mocap/sim/error.h>
#include <mocap/sim/skeleton.h>
#include <mocap/sim/skinning.h>

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include "sim_test_support.h"

namespace mocap::sim {
namespace {

using test::default_body;
using test::error_message;

float lowest_y(const Body& body) {
  float lo = std::numeric_limits<float>::infinity();
  for (const Eigen::Vector3f& v : body.rest_positions_m) lo = std::min(lo, v.y());
  return lo;
}

Eigen::Vector3d head(const Body& body, const char* joint) {
  return rest_heads_m(body.skeleton)[static_cast<size_t>(body.skeleton.require(joint, "test"))];
}

// Distance of a point from the line through a and b.
double distance_from_line(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d u = (b - a).normalized();
  const Eigen::Vector3d d = p - a;
  return (d - d.dot(u) * u).norm();
}

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path) << text;
  return path;
}

TEST_SUITE("body shape") {
  TEST_CASE("a shape of factors 1 reproduces the shipped body bit for bit") {
    const Body& body = default_body();
    const Body shaped = shape_body(body, BodyShape{});
    REQUIRE(shaped.vertex_count() == body.vertex_count());
    for (size_t v = 0; v < body.rest_positions_m.size(); ++v) CHECK((shaped.rest_positions_m[v].array() == body.rest_positions_m[v].array()).all());
    for (int32_t j = 0; j < body.skeleton.joint_count(); ++j) {
      const size_t i = static_cast<size_t>(j);
      CHECK((shaped.skeleton.rest_offset_m[i].array() == body.skeleton.rest_offset_m[i].array()).all());
      CHECK((shaped.rest_tail_m[i].array() == body.rest_tail_m[i].array()).all());
      CHECK((shaped.joint_from_mesh[i].matrix().array() == body.joint_from_mesh[i].matrix().array()).all());
    }
  }

  TEST_CASE("the shaped body's skin at rest is its rest mesh, so the bind matrices follow the bones") {
    const Body shaped = shape_body(default_body(), parse_body_shape("height=1.1,arms=0.9,legs=1.15,shoulders=1.1,girth=1.2"));
    std::vector<Eigen::Vector3f> skinned;
    skin(shaped, rest_pose(shaped.skeleton), skinned);
    double worst = 0;
    for (size_t v = 0; v < skinned.size(); ++v) worst = std::max(worst, static_cast<double>((skinned[v] - shaped.rest_positions_m[v]).norm()));
    CHECK(worst < 1e-5);
  }

  TEST_CASE("longer arms move the wrist by the shoulder-to-wrist length times the factor minus 1") {
    const Body& body = default_body();
    const Body shaped = shape_body(body, parse_body_shape("arms=1.1"));
    for (const char* side : {"L", "R"}) {
      const std::string s(side);
      const Eigen::Vector3d shoulder = head(body, ("upperarm01." + s).c_str());
      const Eigen::Vector3d wrist = head(body, ("wrist." + s).c_str());
      CHECK((head(shaped, ("upperarm01." + s).c_str()) - shoulder).norm() < 1e-12);
      const Eigen::Vector3d moved = head(shaped, ("wrist." + s).c_str()) - wrist;
      CHECK((moved - 0.1 * (wrist - shoulder)).norm() < 1e-12);
    }
    CHECK(lowest_y(shaped) == lowest_y(body));
    CHECK((head(shaped, "head") - head(body, "head")).norm() < 1e-12);
  }

  TEST_CASE("girth leaves every bone alone and moves the upper arm's skin away from its bone by the factor") {
    const Body& body = default_body();
    const Body shaped = shape_body(body, parse_body_shape("girth=1.2"));
    const std::vector<Eigen::Vector3d> heads = rest_heads_m(body.skeleton);
    const std::vector<Eigen::Vector3d> shaped_heads = rest_heads_m(shaped.skeleton);
    for (size_t j = 0; j < heads.size(); ++j) CHECK((shaped_heads[j] - heads[j]).norm() < 1e-6);
    // The two upper-arm bones are nearly collinear: skin bound to them only keeps its ratio to
    // the axis from the shoulder to the elbow.
    const int32_t first = body.skeleton.require("upperarm01.L", "test");
    const int32_t second = body.skeleton.require("upperarm02.L", "test");
    const Eigen::Vector3d shoulder = head(body, "upperarm01.L"), elbow = head(body, "lowerarm01.L");
    int32_t checked = 0;
    for (size_t v = 0; v < body.rest_positions_m.size(); ++v) {
      float on_upper_arm = 0;
      for (size_t k = 0; k < 4; ++k) {
        const int32_t j = body.skin_joints[v][k];
        if (j == first || j == second) on_upper_arm += body.skin_weights[v][k];
      }
      const Eigen::Vector3d p = body.rest_positions_m[v].cast<double>();
      const double along = (p - shoulder).dot((elbow - shoulder).normalized()) / (elbow - shoulder).norm();
      if (on_upper_arm < 0.9999f || along < 0.3 || along > 0.7) continue;
      const double before = distance_from_line(p, shoulder, elbow);
      const double after = distance_from_line(shaped.rest_positions_m[v].cast<double>(), shoulder, elbow);
      CHECK(after == doctest::Approx(1.2 * before).epsilon(0.02));
      ++checked;
    }
    CHECK(checked > 20);
  }

  TEST_CASE("height scales the stature and keeps the feet on the floor") {
    const Body& body = default_body();
    for (double factor : {0.8, 1.25}) {
      BodyShape shape;
      shape.height = factor;
      const Body shaped = shape_body(body, shape);
      CHECK(body_stature_m(shaped) == doctest::Approx(factor * body_stature_m(body)).epsilon(1e-6));
      CHECK(lowest_y(shaped) == doctest::Approx(lowest_y(body)).epsilon(1e-6));
    }
  }

  TEST_CASE("longer legs stretch the shin, lift the pelvis and keep the feet on the floor") {
    const Body& body = default_body();
    const Body shaped = shape_body(body, parse_body_shape("legs=1.2"));
    const double shin = (head(body, "foot.L") - head(body, "lowerleg01.L")).norm();
    CHECK((head(shaped, "foot.L") - head(shaped, "lowerleg01.L")).norm() == doctest::Approx(1.2 * shin).epsilon(1e-9));
    CHECK(lowest_y(shaped) == doctest::Approx(lowest_y(body)).epsilon(1e-6));
    const double hip_to_floor = head(body, "upperleg01.L").y() - lowest_y(body);
    CHECK(head(shaped, "root").y() - head(body, "root").y() == doctest::Approx(0.2 * hip_to_floor).epsilon(0.05));
  }

  TEST_CASE("the shoulder factor scales the distance between the shoulder joints") {
    const Body& body = default_body();
    const Body shaped = shape_body(body, parse_body_shape("shoulders=1.1"));
    const double before = (head(body, "upperarm01.L") - head(body, "upperarm01.R")).norm();
    CHECK((head(shaped, "upperarm01.L") - head(shaped, "upperarm01.R")).norm() == doctest::Approx(1.1 * before).epsilon(1e-12));
    CHECK((head(shaped, "neck01") - head(body, "neck01")).norm() < 1e-12);
  }

  TEST_CASE("a spec and a JSON file give the same shape, missing keys being 1") {
    const BodyShape spec = parse_body_shape("height=1.04,arms=0.97,girth=1.1");
    CHECK(spec.height == 1.04);
    CHECK(spec.arms == 0.97);
    CHECK(spec.legs == 1);
    CHECK(spec.shoulders == 1);
    CHECK(spec.girth == 1.1);
    const std::string path = write_temp("mocap_body_shape_ok.json", R"({"height": 1.04, "arms": 0.97, "girth": 1.1})");
    const BodyShape file = parse_body_shape(path);
    CHECK(file.text() == spec.text());
    CHECK(parse_body_shape(spec.text()).text() == spec.text());
    const std::string written = (std::filesystem::temp_directory_path() / "mocap_body_shape_written.json").string();
    write_body_shape_json(written, spec);
    CHECK(parse_body_shape(written).text() == spec.text());
    // A file's name may hold '=' (say, a study's shape_erode=1.json): ".json" makes it a path
    const std::string with_equals = write_temp("mocap_body_shape_girth=1.1.json", R"({"height": 1.04, "arms": 0.97, "girth": 1.1})");
    CHECK(parse_body_shape(with_equals).text() == spec.text());
    CHECK(parse_body_shape("").is_default());
  }

  TEST_CASE("a bad spec or file is refused with a message naming the key, the value or the file") {
    CHECK(error_message([] { parse_body_shape("height=1.04,neck=1.1"); }) ==
          "body shape 'height=1.04,neck=1.1': unknown key 'neck' (expected height, arms, legs, shoulders, girth)");
    CHECK(error_message([] { parse_body_shape("arms=1.6"); }) == "body shape 'arms=1.6': 'arms' must be in [0.7, 1.4], found '1.6'");
    CHECK(error_message([] { parse_body_shape("legs=long"); }) == "body shape 'legs=long': 'legs' needs a number, found 'long'");
    const std::string missing = "/nonexistent/shape.json";
    CHECK(error_message([&] { parse_body_shape(missing); }) == missing + ": cannot open body shape file");
    const std::string malformed = write_temp("mocap_body_shape_malformed.json", "{\"height\": 1.0,");
    CHECK(error_message([&] { parse_body_shape(malformed); }).rfind(malformed + ": not valid JSON: ", 0) == 0);
    const std::string text = write_temp("mocap_body_shape_text.json", R"({"girth": "wide"})");
    CHECK(error_message([&] { parse_body_shape(text); }) == text + ": 'girth' needs a number, found \"wide\"");
    const std::string small = write_temp("mocap_body_shape_small.json", R"({"shoulders": 0.5})");
    CHECK(error_message([&] { parse_body_shape(small); }) == small + ": 'shoulders' must be in [0.7, 1.4], found '0.5'");
    const std::string array = write_temp("mocap_body_shape_array.json", "[1, 2]");
    CHECK(error_message([&] { parse_body_shape(array); }) == array + ": expected a JSON object with the keys height, arms, legs, shoulders, girth");
    BodyShape out_of_range;
    out_of_range.girth = 2;
    CHECK(error_message([&] { shape_body(default_body(), out_of_range); }).find("'girth' must be in [0.7, 1.4], found '2'") != std::string::npos);
  }
}

}  // namespace
}  // namespace mocap::sim
