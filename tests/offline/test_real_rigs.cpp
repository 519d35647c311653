// Real rigs end to end through the shipped tools: cameras of common sizes up to the frame capacity
// train (mocap-train, protocol A) and run (mocap-sim's stream into mocapd), a size above it is
// refused in one line; and mocapd counts a "camera moved" warning for a camera bumped after
// training, for that camera only, and none on a clean stream.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "mocap/capacity.h"
#include "mocap/sim/rig.h"

namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs `command` with stdout to `out` and stderr to `err`; returns the exit status.
int run(const std::string& command, const fs::path& out, const fs::path& err) {
  return std::system((command + " > '" + out.string() + "' 2> '" + err.string() + "'").c_str());
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

struct Scratch {
  fs::path dir;
  explicit Scratch(const char* name)
      : dir(fs::temp_directory_path() / (std::string(name) + std::to_string(std::random_device{}()))) {
    fs::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

// Runs `command` with its output in `dir`; REQUIREs exit 0 and returns what it wrote on stderr.
std::string run_ok(const fs::path& dir, const std::string& command) {
  const fs::path out = dir / "out", err = dir / "err";
  const int status = run(command, out, err);
  const std::string text = read_text(err);
  INFO(command);
  INFO(text);
  REQUIRE(status == 0);
  return text;
}

// mocap-sim's frame stream of the first `frames` poses of `poses` seen by `rig`.
void render_stream(const fs::path& dir, const std::string& rig, const std::string& poses, int frames,
                   const fs::path& stream) {
  run_ok(dir, quoted(MOCAP_SIM_EXE) + " --rig " + quoted(rig) + " --poses " + quoted(poses) + " --frames " +
                  std::to_string(frames) + " --threads 2 --quiet --stream " + quoted(stream.string()));
}

// mocapd on `stream`: its stderr (the start-up line, any warnings, the counters).
std::string run_mocapd(const fs::path& dir, const fs::path& blob, const fs::path& stream) {
  return run_ok(dir, quoted(MOCAPD_EXE) + " --blob " + quoted(blob.string()) + " --camera stdin < " +
                         quoted(stream.string()));
}

// The paper's rig with every camera at width × height: K scaled with the height (the same
// vertical field of view), the principal point at the image centre, as a user's calibration of
// other cameras at the same places.
std::string paper_rig_at(int32_t width, int32_t height) {
  mocap::sim::Rig rig = mocap::sim::load_rig(std::string(MOCAP_DATA_DIR) + "/rigs/paper_2cam.toml");
  const double scale = height / 480.0;
  for (mocap::sim::Camera& camera : rig.cameras) {
    camera.width_px = width;
    camera.height_px = height;
    camera.intrinsics(0, 0) *= scale;
    camera.intrinsics(1, 1) *= scale;
    camera.intrinsics(0, 2) = (width - 1) / 2.0;
    camera.intrinsics(1, 2) = (height - 1) / 2.0;
  }
  return mocap::sim::rig_to_toml(rig);
}

// The number after "\"key\":" in `text`, or NaN.
double number_after(const std::string& text, const std::string& key) {
  const size_t at = text.find("\"" + key + "\":");
  return at == std::string::npos ? std::nan("") : std::strtod(text.c_str() + at + key.size() + 3, nullptr);
}

// The integers of the array after "\"key\":[".
std::vector<long> array_after(const std::string& text, const std::string& key) {
  std::vector<long> values;
  const size_t at = text.find("\"" + key + "\":[");
  if (at == std::string::npos) return values;
  const char* p = text.c_str() + at + key.size() + 4;
  while (*p != ']' && *p != '\0') {
    char* end = nullptr;
    values.push_back(std::strtol(p, &end, 10));
    if (end == p) break;
    p = *end == ',' ? end + 1 : end;
  }
  return values;
}

}  // namespace

TEST_SUITE("offline.real_rigs") {
  TEST_CASE("rigs of 800x600, 1280x720 and 1920x1080 cameras train with mocap-train and run in mocapd") {
    Scratch s("mocap_rig_sizes_");
    for (const auto& [width, height] : std::vector<std::pair<int32_t, int32_t>>{{800, 600}, {1280, 720}, {1920, 1080}}) {
      const std::string size = std::to_string(width) + "x" + std::to_string(height);
      CAPTURE(size);
      // Given a calibration of that size
      const fs::path rig = s.dir / (size + ".toml"), blob = s.dir / (size + ".blob"), stream = s.dir / (size + ".stream");
      std::ofstream(rig) << paper_rig_at(width, height);
      // When a small protocol A model is trained on it, and a motion rendered with it is run
      run_ok(s.dir, quoted(MOCAP_TRAIN_EXE) + " --rig " + quoted(rig.string()) +
                        " --poses left-arm:300:5 --mu 0.1 --k-out 10 --threads 2 --quiet --out " + quoted(blob.string()));
      render_stream(s.dir, rig.string(), "left-arm-motion:30:7", 30, stream);
      // Then every trigger gave a pose
      const std::string counters = run_mocapd(s.dir, blob, stream);
      INFO(counters);
      CHECK(number_after(counters, "triggers") == 30);
      CHECK(number_after(counters, "poses") == 30);
    }
  }

  TEST_CASE("a model trained for a shaped body records the shape, mocapd --check prints it, and a bad shape is refused") {
    const Scratch s("mocap_body_shape_");
    const fs::path blob = s.dir / "shaped.blob";
    run_ok(s.dir, quoted(MOCAP_TRAIN_EXE) + " --poses left-arm:200:5 --mu 0.1 --k-out 10 --threads 2 --quiet "
                  "--body-shape height=1.05,arms=0.95,girth=1.1 --out " + quoted(blob.string()));
    run_ok(s.dir, quoted(MOCAPD_EXE) + " --blob " + quoted(blob.string()) + " --check");
    const std::string check = read_text(s.dir / "out");
    INFO(check);
    CHECK(check.find("body_shape: height=1.05 arms=0.95 legs=1 shoulders=1 girth=1.1\n") != std::string::npos);
    // (and protocol A's mask clean-up and its root on the centre spot, whose box crops follow nothing)
    CHECK(check.find("mask_cleanup: dense-box\n") != std::string::npos);
    CHECK(check.find("root: trained area +-0.000 x +-0.000 m, yaw +-0.0 deg; crops do not follow it\n") != std::string::npos);
    const fs::path bad = s.dir / "bad.blob";
    CHECK(run(quoted(MOCAP_TRAIN_EXE) + " --poses left-arm:200:5 --quiet --body-shape legs=0.5 --out " + quoted(bad.string()),
              s.dir / "out", s.dir / "err") != 0);
    CHECK(read_text(s.dir / "err") == "mocap-train: body shape 'legs=0.5': 'legs' must be in [0.7, 1.4], found '0.5'\n");
    CHECK(!fs::exists(bad));
  }

  TEST_CASE("a camera one pixel wider than the frame capacity is refused by mocap-train in one line") {
    Scratch s("mocap_rig_too_wide_");
    const fs::path rig = s.dir / "wide.toml", blob = s.dir / "wide.blob", out = s.dir / "out", err = s.dir / "err";
    std::ofstream(rig) << paper_rig_at(mocap::kMaxFrameWidth + 1, 1080);
    CHECK(run(quoted(MOCAP_TRAIN_EXE) + " --rig " + quoted(rig.string()) +
                  " --poses left-arm:50:5 --mu 0.1 --k-out 10 --threads 2 --quiet --out " + quoted(blob.string()),
              out, err) != 0);
    const std::string text = read_text(err);
    INFO(text);
    CHECK(text.find("width = " + std::to_string(mocap::kMaxFrameWidth + 1) + " is above the frame capacity " +
                    std::to_string(mocap::kMaxFrameWidth)) != std::string::npos);
    CHECK(std::count(text.begin(), text.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(blob));
  }

  TEST_CASE("mocapd warns that a camera moved for the bumped camera only, and never on a clean stream") {
    // Given a small protocol B model (its fixed crops see a camera's turn; protocol A's crop to the
    // silhouette's box normalises most of it away)
    Scratch s("mocap_camera_moved_");
    const std::string rig = std::string(MOCAP_DATA_DIR) + "/rigs/ring_4cam.toml";
    const fs::path blob = s.dir / "b.blob";
    run_ok(s.dir, quoted(MOCAP_TRAIN_EXE) + " --protocol B --poses upper-body:1000:3 --threads 2 --quiet --out " +
                      quoted(blob.string()));
    // And camera 1 of its rig rolled by 4° about its optical axis (a bump after calibration; a pan
    // or a tilt mostly slides the silhouette, which the crop that follows that camera's own
    // silhouette and feet absorbs, so the estimate hardly changes)
    mocap::sim::Rig moved = mocap::sim::load_rig(rig);
    const Eigen::Isometry3d turn(Eigen::AngleAxisd(4.0 * 3.14159265358979323846 / 180, Eigen::Vector3d::UnitZ()));
    moved.cameras[1].camera_from_world = turn * moved.cameras[1].camera_from_world;
    const fs::path moved_rig = s.dir / "moved.toml";
    std::ofstream(moved_rig) << mocap::sim::rig_to_toml(moved);
    for (const auto& [name, render_rig] : std::vector<std::pair<std::string, std::string>>{{"clean", rig},
                                                                                           {"moved", moved_rig.string()}}) {
      CAPTURE(name);
      const fs::path stream = s.dir / (name + ".stream");
      // When a train clip's upper body moves in front of the clean or the moved rig for 5 s
      render_stream(s.dir, render_rig, "bvh-upper-body:" + std::string(MOCAP_DATA_DIR) + "/bvh/train/cmu_02_05_from_amc.bvh:3",
                    150, stream);
      // Then the moved rig's camera 1, and only it, has one warning episode and one stderr line
      const std::string text = run_mocapd(s.dir, blob, stream);
      INFO(text);
      CHECK(number_after(text, "poses") == 150);
      const std::vector<long> warnings = array_after(text, "camera_moved");
      size_t lines = 0;
      for (size_t at = text.find("mocapd: camera_moved: "); at != std::string::npos;
           at = text.find("mocapd: camera_moved: ", at + 1))
        ++lines;
      if (name == "clean") {
        CHECK(warnings == std::vector<long>{0, 0, 0, 0});
        CHECK(lines == 0);
      } else {
        CHECK(warnings == std::vector<long>{0, 1, 0, 0});
        CHECK(text.find("camera_moved: camera 1 ") != std::string::npos);
        CHECK(lines == 1);
      }
    }
  }
}
