// The per-camera residual in mocapd's outputs (the JSON line, the exit counters), the root in the
// JSON line, and the "camera moved" watch (camera_moved.h).
#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "mocap/runtime/camera_moved.h"
#include "mocap/runtime/counters.h"
#include "mocap/runtime/output.h"
#include "runtime_test_support.h"

using namespace mocap;
using namespace mocap::test;

namespace {

// A formatted pose line of a two-joint rot6d estimate, with `root` (or none) and two cameras.
std::string pose_line(const Estimate& e) {
  PoseLayout layout;
  layout.joint_count = 2;
  layout.joint_names[0] = "a";
  layout.joint_names[1] = "b";
  TriggerEvent trigger;
  trigger.sequence = 7;
  trigger.timestamp_ns = 1000;
  std::vector<char> buf(kPoseLineCapacity);
  const size_t n = format_pose_line(trigger, 7, e, layout, 12, buf.data(), buf.size());
  REQUIRE(n > 0);
  return std::string(buf.data(), n - 1);
}

std::unique_ptr<Estimate> two_joint_estimate() {
  auto e = std::make_unique<Estimate>();
  e->pose_dim = 12;
  e->joint_count = 2;
  for (auto& q : e->joint_rotations) q[0] = 1.0f;
  e->camera_count = 2;
  e->camera_residual[0] = 0.75f;
  e->camera_residual[1] = 3.5f;
  return e;
}

// The JSON object after "\"key\":{" up to its closing brace (no nesting inside).
std::string object_after(const std::string& line, const std::string& key, size_t from = 0) {
  const std::string needle = "\"" + key + "\":{";
  const size_t at = line.find(needle, from);
  if (at == std::string::npos) return "";
  const size_t start = at + needle.size();
  return line.substr(start, line.find('}', start) - start);
}

}  // namespace

TEST_SUITE("runtime camera residual") {
  TEST_CASE("a pose line carries each camera's residual, and the root and smoothed root only when there is one") {
    // Given an estimate without a root
    std::unique_ptr<Estimate> e = two_joint_estimate();
    const std::string plain = pose_line(*e);
    CHECK(json_array(plain, "camera_residual") == std::vector<double>{0.75, 3.5});
    CHECK(plain.find("\"root\"") == std::string::npos);
    // When it has a root, and a smoothed pose with its own root
    e->root_valid = true;
    const float position[3] = {0.25f, 0.9f, -0.5f}, smoothed[3] = {0.2f, 0.85f, -0.45f};
    for (int c = 0; c < 3; ++c) {
      e->root_position_m[c] = position[c];
      e->smoothed_root_position_m[c] = smoothed[c];
    }
    e->root_yaw_rad = 0.5f;
    e->smoothed_root_yaw_rad = -0.25f;
    e->smoothed_valid = true;
    e->smoothed_sequence = 6;
    const std::string line = pose_line(*e);
    // Then "root" gives the position in metres and the yaw in degrees, and "smoothed" its own
    const std::string root = object_after(line, "root");
    CHECK(json_array(root, "position_m") == std::vector<double>{0.25, 0.9, -0.5});
    CHECK(json_number(root, "yaw_deg") == doctest::Approx(0.5 * 180 / 3.14159265358979).epsilon(1e-5));
    const size_t smoothed_at = line.find("\"smoothed\":{");
    REQUIRE(smoothed_at != std::string::npos);
    const std::string smoothed_root = object_after(line, "root", smoothed_at);
    CHECK(json_array(smoothed_root, "position_m") == std::vector<double>{0.2, 0.85, -0.45});
    CHECK(json_number(smoothed_root, "yaw_deg") == doctest::Approx(-0.25 * 180 / 3.14159265358979).epsilon(1e-5));
    // And without the root, the line is the plain one byte for byte but for the smoothed pose
    e->root_valid = false;
    e->smoothed_valid = false;
    CHECK(pose_line(*e) == plain);
  }

  TEST_CASE("the exit counters give each camera's residual mean and p95 and its camera_moved episodes") {
    RuntimeCounters counters;
    counters.camera_count = 2;
    for (int i = 0; i < 100; ++i) {
      counters.camera_residual[0].record(1.0f);
      counters.camera_residual[1].record(i < 95 ? 1.0f : 9.0f);
    }
    counters.camera_moved[1] = 2;
    char line[kCountersLineCapacity];
    const size_t n = format_counters_json(counters, line, sizeof line);
    REQUIRE(n > 0);
    const std::string text(line, n);
    const std::string residual = object_after(text, "camera_residual");
    CHECK(json_array(residual, "mean") == std::vector<double>{1.0, 1.4});
    const std::vector<double> p95 = json_array(residual, "p95");  // to a bin, 1/64
    REQUIRE(p95.size() == 2);
    for (double v : p95) CHECK(v == doctest::Approx(1.0).epsilon(1.0 / 64));
    CHECK(json_array(text, "camera_moved") == std::vector<double>{0, 2});
    CHECK(counters.camera_residual[1].percentile(0.96) == doctest::Approx(9.0));
  }

  TEST_CASE("the watch warns once per episode for the camera whose median stays high while the others stay low") {
    CameraMovedConfig config;
    config.window = 10;
    config.moved_level = 2.5f;
    config.others_level = 1.6f;
    CameraMovedWatch watch;
    REQUIRE(watch.configure(3, config));
    std::vector<int32_t> started;
    const auto feed = [&](int poses, float a, float b, float c, bool spikes = false) {
      for (int i = 0; i < poses; ++i) {
        // A spike every 4th pose: a running median ignores it.
        const float spike = spikes && i % 4 == 0 ? 6.0f : 0.0f;
        const float r[3] = {a + spike, b, c};
        const int32_t moved = watch.record(r);
        if (moved >= 0) started.push_back(moved);
      }
    };
    feed(50, 1.0f, 1.1f, 0.9f, true);  // clean, with spikes on camera 0
    CHECK(started.empty());
    feed(30, 1.0f, 4.0f, 1.0f);  // camera 1 moved
    CHECK(started == std::vector<int32_t>{1});
    CHECK(watch.moved(1));
    feed(30, 1.0f, 1.0f, 1.0f);  // back in place: the episode ends
    CHECK_FALSE(watch.moved(1));
    feed(30, 3.0f, 3.0f, 3.0f);  // all high at once (a pose unlike any trained): no camera to name
    CHECK(started == std::vector<int32_t>{1});
    feed(30, 1.0f, 1.0f, 1.0f);
    feed(30, 1.0f, 4.0f, 1.0f);  // camera 1 again: a second episode
    CHECK(started == std::vector<int32_t>{1, 1});
  }

  TEST_CASE("the watch refuses a window or levels out of range") {
    CameraMovedWatch watch;
    CameraMovedConfig config;
    CHECK(watch.configure(2, config));
    CHECK_FALSE(watch.configure(0, config));
    CHECK_FALSE(watch.configure(kMaxCameras + 1, config));
    config.window = CameraMovedConfig::kMaxWindow + 1;
    CHECK_FALSE(watch.configure(2, config));
    config = CameraMovedConfig{};
    config.moved_level = config.others_level;
    CHECK_FALSE(watch.configure(2, config));
  }
}
