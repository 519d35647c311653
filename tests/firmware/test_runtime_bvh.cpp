// The BVH recorder (mocapd --bvh): the ZXY Euler decomposition, the hierarchy written depth-first
// from the blob's skeleton with the MOTION channels in that order, the frame count patched on
// close, and mocapd's recording read back by a small BVH parser here.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "blob_writer.h"
#include "mocap/runtime/bvh_recorder.h"
#include "runtime_test_support.h"

using namespace mocap;
using namespace mocap::test;

namespace {

constexpr double kPi = 3.14159265358979323846;

// What a BVH reader sees: joint names in file order, channels per joint, frames.
struct ParsedBvh {
  std::vector<std::string> joints;
  std::vector<int> channels;
  long declared_frames = -1;
  double frame_time_s = 0;
  std::vector<std::vector<double>> frames;
};

ParsedBvh parse_bvh(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  ParsedBvh p;
  std::string token;
  in >> token;
  REQUIRE(token == "HIERARCHY");
  int depth = 0;
  while (in >> token && token != "MOTION") {
    if (token == "ROOT" || token == "JOINT") {
      in >> token;
      p.joints.push_back(token);
    } else if (token == "CHANNELS") {
      int n = 0;
      in >> n;
      p.channels.push_back(n);
      for (int i = 0; i < n; ++i) in >> token;
    } else if (token == "{") {
      ++depth;
    } else if (token == "}") {
      --depth;
    }
  }
  CHECK(depth == 0);
  REQUIRE(token == "MOTION");
  in >> token >> p.declared_frames;
  CHECK(token == "Frames:");
  in >> token;
  CHECK(token == "Frame");
  in >> token >> p.frame_time_s;
  CHECK(token == "Time:");
  int total = 0;
  for (int c : p.channels) total += c;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::vector<double> v;
    double x = 0;
    while (ls >> x) v.push_back(x);
    if (v.empty()) continue;
    CHECK(static_cast<int>(v.size()) == total);
    p.frames.push_back(v);
  }
  return p;
}

// The quaternion (w, x, y, z) of Rz(z)·Rx(x)·Ry(y).
void quaternion_from_zxy(double z, double x, double y, double* q) {
  const double qz[4] = {std::cos(z / 2), 0, 0, std::sin(z / 2)};
  const double qx[4] = {std::cos(x / 2), std::sin(x / 2), 0, 0};
  const double qy[4] = {std::cos(y / 2), 0, std::sin(y / 2), 0};
  auto mul = [](const double* a, const double* b, double* o) {
    o[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    o[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    o[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    o[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  };
  double t[4];
  mul(qz, qx, t);
  mul(t, qy, q);
}

}  // namespace

TEST_SUITE("runtime bvh recorder") {
  TEST_CASE("the ZXY channel values rebuild the quaternion they came from") {
    std::mt19937 rng(7);
    std::normal_distribution<double> g;
    double worst_deg = 0;
    for (int i = 0; i < 2000; ++i) {
      double q[4] = {g(rng), g(rng), g(rng), g(rng)};
      const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      const float qf[4] = {float(q[0] / n), float(q[1] / n), float(q[2] / n), float(q[3] / n)};
      double z = 0, x = 0, y = 0;
      zxy_degrees_from_quaternion(qf, z, x, y);
      CHECK(std::abs(x) <= 90.0);
      double back[4];
      quaternion_from_zxy(z * kPi / 180, x * kPi / 180, y * kPi / 180, back);
      const double dot = std::abs(back[0] * qf[0] + back[1] * qf[1] + back[2] * qf[2] + back[3] * qf[3]);
      worst_deg = std::max(worst_deg, 2 * std::acos(std::min(1.0, dot)) * 180 / kPi);
    }
    CHECK(worst_deg < 0.05);  // float input; away from gimbal lock the loss is far smaller
  }

  TEST_CASE("the hierarchy is depth-first and each pose fills its joint's channels") {
    // Blob order root, a, b, a1 (parents first, not depth-first); only b is in the pose.
    BlobContents c = bar_model(8, 0.0, 1.5);
    const float zero[3] = {0, 0, 0}, up[3] = {0, 0.1f, 0}, side[3] = {0.2f, 0, 0}, x_axis[3] = {1, 0, 0};
    c.joints.clear();
    c.joints.push_back(make_blob_joint("root", -1, false, zero, x_axis));
    c.joints.push_back(make_blob_joint("a", 0, false, up, x_axis));
    c.joints.push_back(make_blob_joint("b", 0, true, side, x_axis));
    c.joints.push_back(make_blob_joint("a1", 1, false, up, x_axis));
    const std::vector<uint8_t> bytes = write_blob(c);
    BlobView blob;
    REQUIRE(open_blob(bytes.data(), bytes.size(), blob).ok());
    TempDir dir;
    const std::string path = dir.file("rec.bvh");
    {
      BvhRecorder rec;
      REQUIRE_MESSAGE(rec.open(path.c_str(), blob, 0.02), rec.error());
      Estimate e;
      e.joint_count = 1;
      for (int i = 0; i < 3; ++i) {
        const double angle = 0.1 * (i + 1);  // about z
        e.joint_rotations[0][0] = float(std::cos(angle / 2));
        e.joint_rotations[0][3] = float(std::sin(angle / 2));
        REQUIRE(rec.record(e));
      }
      REQUIRE(rec.close());
      CHECK(rec.frames() == 3);
    }
    const ParsedBvh p = parse_bvh(path);
    CHECK(p.joints == std::vector<std::string>{"root", "a", "a1", "b"});
    CHECK(p.channels == std::vector<int>{6, 3, 3, 3});
    CHECK(p.declared_frames == 3);
    CHECK(p.frame_time_s == doctest::Approx(0.02));
    REQUIRE(p.frames.size() == 3);
    for (int i = 0; i < 3; ++i) {
      CAPTURE(i);
      const std::vector<double>& f = p.frames[static_cast<size_t>(i)];
      for (int k = 0; k < 12; ++k) CHECK(f[static_cast<size_t>(k)] == 0.0);  // root, a, a1 at rest
      CHECK(f[12] == doctest::Approx(0.1 * (i + 1) * 180 / kPi).epsilon(1e-3));  // b: Zrotation
      CHECK(std::abs(f[13]) < 1e-3);
      CHECK(std::abs(f[14]) < 1e-3);
    }
  }

  TEST_CASE("an estimated root moves and turns the root: OFFSET plus position is the root in cm, the yaw turns about +Y") {
    // Given a skeleton whose root rests at (0, 0.9, -0.1) m with one active child
    BlobContents c = bar_model(8, 0.0, 1.5);
    const float rest[3] = {0, 0.9f, -0.1f}, side[3] = {0.2f, 0, 0}, x_axis[3] = {1, 0, 0};
    c.joints.clear();
    c.joints.push_back(make_blob_joint("root", -1, false, rest, x_axis));
    c.joints.push_back(make_blob_joint("b", 0, true, side, x_axis));
    const std::vector<uint8_t> bytes = write_blob(c);
    BlobView blob;
    REQUIRE(open_blob(bytes.data(), bytes.size(), blob).ok());
    TempDir dir;
    const std::string path = dir.file("root.bvh");
    const double yaw = 0.4;  // rad
    {
      BvhRecorder rec;
      REQUIRE_MESSAGE(rec.open(path.c_str(), blob, 0.02), rec.error());
      Estimate e;
      e.joint_count = 1;
      e.joint_rotations[0][0] = 1.0f;
      // When one pose has a root and the next has none
      e.root_valid = true;
      e.root_position_m[0] = 0.25f;
      e.root_position_m[1] = 0.95f;
      e.root_position_m[2] = -0.4f;
      e.root_yaw_rad = float(yaw);
      REQUIRE(rec.record(e));
      e.root_valid = false;
      REQUIRE(rec.record(e));
      REQUIRE(rec.close());
    }
    // Then the first frame's root channels put the root at the estimate, turned by the yaw
    const ParsedBvh p = parse_bvh(path);
    REQUIRE(p.frames.size() == 2);
    const std::vector<double>& f = p.frames[0];
    CHECK(f[0] + 0.0 == doctest::Approx(25.0).epsilon(1e-4));   // OFFSET 0 + 25 cm
    CHECK(f[1] + 90.0 == doctest::Approx(95.0).epsilon(1e-4));  // OFFSET 90 cm + 5 cm
    CHECK(f[2] - 10.0 == doctest::Approx(-40.0).epsilon(1e-4)); // OFFSET -10 cm - 30 cm
    CHECK(std::abs(f[3]) < 1e-3);                                // Zrotation
    CHECK(std::abs(f[4]) < 1e-3);                                // Xrotation
    CHECK(f[5] == doctest::Approx(yaw * 180 / kPi).epsilon(1e-4)); // Yrotation
    // And without a root the frame is pinned at the rest place, facing +Z, as before
    for (int k = 0; k < 6; ++k) CHECK(p.frames[1][static_cast<size_t>(k)] == 0.0);
  }

  TEST_CASE("with a smoothing lag each frame is the smoothed pose, and a track's last frame its causal one") {
    BlobContents c = bar_model(8, 0.0, 1.5);
    const std::vector<uint8_t> bytes = write_blob(c);
    BlobView blob;
    REQUIRE(open_blob(bytes.data(), bytes.size(), blob).ok());
    TempDir dir;
    const std::string path = dir.file("smoothed.bvh");
    // Causal poses at 10°·(i+1), smoothed ones at 10°·(i+1) + 1° for the trigger before.
    auto about_z = [](float* q, double deg) {
      q[0] = float(std::cos(deg * kPi / 360));
      q[1] = q[2] = 0;
      q[3] = float(std::sin(deg * kPi / 360));
    };
    {
      BvhRecorder rec;
      CHECK_FALSE(rec.open(path.c_str(), blob, 0.02, kMaxSmoothingLag + 1));
      REQUIRE_MESSAGE(rec.open(path.c_str(), blob, 0.02, 1), rec.error());
      // Given a track of triggers 10, 11, 12 and, after a lost trigger, a new one of 14, 15
      const uint64_t sequences[5] = {10, 11, 12, 14, 15};
      for (int i = 0; i < 5; ++i) {
        Estimate e;
        e.joint_count = 1;
        e.sequence = sequences[i];
        e.filter_reset = i == 0 || i == 3;
        about_z(e.joint_rotations[0], 10.0 * (i + 1));
        e.smoothed_valid = !e.filter_reset;
        if (e.smoothed_valid) {
          e.smoothed_sequence = sequences[i - 1];
          about_z(e.smoothed_joint_rotations[0], 10.0 * i + 1.0);
        }
        // When each estimate is recorded
        REQUIRE(rec.record(e));
      }
      REQUIRE(rec.close());
      CHECK(rec.frames() == 5);
    }
    // Then there is one frame per pose, in order: 10 and 11 smoothed, 12 causal (its track ended),
    // 14 smoothed, 15 causal (the file closed)
    const ParsedBvh p = parse_bvh(path);
    CHECK(p.declared_frames == 5);
    REQUIRE(p.frames.size() == 5);
    const double expected[5] = {11, 21, 30, 41, 50};
    for (int i = 0; i < 5; ++i) {
      CAPTURE(i);
      CHECK(p.frames[static_cast<size_t>(i)][6] == doctest::Approx(expected[i]).epsilon(1e-3));
    }
  }

  TEST_CASE("mocapd --bvh records one frame per pose with the drawn angle") {
    TempDir dir, frames;
    const std::string blob = dir.write("model.blob", write_blob(bar_model(64, 0.0, 1.5)));
    std::vector<double> angles;
    for (int i = 0; i < 6; ++i) {
      angles.push_back(0.2 + 0.2 * i);
      const std::vector<Mask> masks = bar_scene(angles.back());
      frames.write("frame_00000" + std::to_string(i) + "_cam0.pgm", pgm_bytes(masks[0]));
      frames.write("frame_00000" + std::to_string(i) + "_cam1.pgm", pgm_bytes(masks[1]));
    }
    const std::string bvh = dir.file("motion.bvh");
    const ProcessResult r = run_mocapd({"--blob", blob, "--camera", "files:" + frames.path(), "--filter",
                                        "off", "--bvh", bvh});
    REQUIRE(r.exit_code == 0);
    CHECK(split_lines(r.out).size() == 6);
    const ParsedBvh p = parse_bvh(bvh);
    CHECK(p.joints == std::vector<std::string>{"root", "bar"});
    CHECK(p.declared_frames == 6);
    REQUIRE(p.frames.size() == 6);
    for (size_t i = 0; i < 6; ++i) {
      CAPTURE(i);
      CHECK(std::abs(p.frames[i][6] - angles[i] * 180 / kPi) < 3.0);  // the host test's bound
    }
  }

  TEST_CASE("mocapd --bvh with the filter on records the smoothed poses, one frame per pose") {
    TempDir dir, frames;
    const std::string blob = dir.write("model.blob", write_blob(bar_model(64, 0.0, 1.5)));
    for (int i = 0; i < 6; ++i) {
      const std::vector<Mask> masks = bar_scene(0.2 + 0.05 * i);
      frames.write("frame_00000" + std::to_string(i) + "_cam0.pgm", pgm_bytes(masks[0]));
      frames.write("frame_00000" + std::to_string(i) + "_cam1.pgm", pgm_bytes(masks[1]));
    }
    const std::string bvh = dir.file("motion.bvh");
    const ProcessResult r = run_mocapd({"--blob", blob, "--camera", "files:" + frames.path(), "--filter", "on",
                                        "--bvh", bvh});
    REQUIRE(r.exit_code == 0);
    const std::vector<std::string> lines = split_lines(r.out);
    REQUIRE(lines.size() == 6);
    const ParsedBvh p = parse_bvh(bvh);
    CHECK(p.declared_frames == 6);
    REQUIRE(p.frames.size() == 6);
    // Frames 0–4 are the smoothed poses the next lines carry; frame 5 is the last line's own
    for (size_t i = 0; i < 6; ++i) {
      CAPTURE(i);
      const std::string source = i < 5 ? lines[i + 1].substr(lines[i + 1].find("\"smoothed\":{")) : lines[i];
      const std::vector<double> q = json_array(source, "q");
      REQUIRE(q.size() == 4);
      CHECK(p.frames[i][6] == doctest::Approx(2 * std::atan2(q[3], q[0]) * 180 / kPi).epsilon(1e-3));
    }
  }

  TEST_CASE("mocapd runs the filter settings of --filter-config: a file's smoothing_lag 0 drops the smoothed pose") {
    TempDir dir, frames;
    const std::string blob = dir.write("model.blob", write_blob(bar_model(64, 0.0, 1.5)));
    for (int i = 0; i < 4; ++i) {
      const std::vector<Mask> masks = bar_scene(0.2 + 0.05 * i);
      frames.write("frame_00000" + std::to_string(i) + "_cam0.pgm", pgm_bytes(masks[0]));
      frames.write("frame_00000" + std::to_string(i) + "_cam1.pgm", pgm_bytes(masks[1]));
    }
    const std::string text = "smoothing_lag=0\n";
    const std::string config = dir.write("filter.txt", std::vector<uint8_t>(text.begin(), text.end()));
    const ProcessResult r = run_mocapd({"--blob", blob, "--camera", "files:" + frames.path(), "--filter", "on",
                                        "--filter-config", config});
    REQUIRE(r.exit_code == 0);
    CHECK(r.err.find("smoothing lag 0") != std::string::npos);
    const std::vector<std::string> lines = split_lines(r.out);
    REQUIRE(lines.size() == 4);
    for (const std::string& line : lines) CHECK(line.find("\"smoothed\"") == std::string::npos);
    // --smoothing-lag on the command line is over the file's
    const ProcessResult lagged = run_mocapd({"--blob", blob, "--camera", "files:" + frames.path(), "--filter", "on",
                                             "--filter-config", config, "--smoothing-lag", "1"});
    REQUIRE(lagged.exit_code == 0);
    CHECK(split_lines(lagged.out).back().find("\"smoothed\":{") != std::string::npos);
  }

  TEST_CASE("a BVH file that cannot be created stops mocapd at start-up with one line") {
    TempDir dir, frames;
    const std::string blob = dir.write("model.blob", write_blob(bar_model(16, 0.0, 1.5)));
    const std::vector<Mask> masks = bar_scene(0.5);
    frames.write("frame_000000_cam0.pgm", pgm_bytes(masks[0]));
    frames.write("frame_000000_cam1.pgm", pgm_bytes(masks[1]));
    const std::string bvh = dir.file("no/such/dir.bvh");
    const ProcessResult r = run_mocapd({"--blob", blob, "--camera", "files:" + frames.path(), "--bvh", bvh});
    CHECK(r.exit_code == 1);
    CHECK(r.out.empty());
    CHECK(r.err.find("mocapd: --bvh " + bvh + ": cannot create: ") == 0);
    CHECK(split_lines(r.err).size() == 1);
  }
}
