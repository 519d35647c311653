// mocap-refine-rig's library (refine_rig.h) on rendered frames: a known calibration error is
// recovered, and the sets it must refuse are refused with their message.
#include <doctest/doctest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>

#include "mocap/offline/refine_rig.h"
#include "mocap/offline/training_set.h"
#include "mocap/sim/error.h"
#include "mocap/sim/exr.h"
#include "mocap/sim/frame_stream_writer.h"
#include "mocap/sim/noise.h"
#include "mocap/sim/pose_set.h"
#include "mocap/sim/renderer.h"
#include "mocap/sim/skinning.h"
#include "offline_test_support.h"

using namespace mocap;
using namespace mocap::offline;

namespace {

// The paper's rig at half its resolution (320 x 240), so that the test renders fast.
sim::Rig small_rig() {
  sim::Rig rig = sim::load_rig(MOCAP_DATA_DIR "/rigs/paper_2cam.toml");
  for (sim::Camera& camera : rig.cameras) {
    camera.width_px /= 2;
    camera.height_px /= 2;
    camera.intrinsics(0, 0) /= 2;
    camera.intrinsics(1, 1) /= 2;
    camera.intrinsics(0, 2) = (camera.intrinsics(0, 2) + 0.5) / 2 - 0.5;
    camera.intrinsics(1, 2) = (camera.intrinsics(1, 2) + 0.5) / 2 - 0.5;
  }
  return rig;
}

struct Fixture {
  sim::Body body = sim::load_body(sim::default_body_path());
  sim::Rig believed = small_rig();
  std::vector<uint8_t> blob_bytes;
  BlobView blob;

  Fixture() {
    const TrainingSet train = render_training_set(believed, body, sim::make_pose_set("left-arm:300:5", body), 2, false);
    blob_bytes = test::train_test_blob(train, believed, body);
    REQUIRE(open_blob(blob_bytes.data(), blob_bytes.size(), blob).ok());
  }

  // `poses` rendered through `cameras`, as a device would capture them.
  CapturedFrames capture(const sim::Rig& cameras, const std::string& poses) const {
    const sim::PoseSet set = sim::make_pose_set(poses, body);
    sim::Renderer renderer(cameras, body.triangles, static_cast<uint32_t>(body.vertex_count()));
    CapturedFrames frames;
    frames.source = "rendered:" + poses;
    frames.cameras = static_cast<int32_t>(cameras.cameras.size());
    for (const sim::Camera& camera : cameras.cameras) {
      frames.width_px.push_back(camera.width_px);
      frames.height_px.push_back(camera.height_px);
    }
    std::vector<Eigen::Vector3f> positions;
    std::vector<sim::CameraImage> images;
    for (const sim::Pose& pose : set.poses) {
      sim::skin(body, pose, positions);
      renderer.render(positions, images);
      std::vector<std::vector<uint8_t>> row;
      for (const sim::CameraImage& image : images) row.push_back(image.mask);
      frames.masks.push_back(row);
    }
    return frames;
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

}  // namespace

TEST_SUITE("refine_rig") {
  TEST_CASE("a camera error of one degree and ten millimetres is undone where the silhouettes show it") {
    Fixture& f = fixture();
    sim::Rig truth = f.believed;
    for (size_t c = 0; c < truth.cameras.size(); ++c) {
      std::mt19937_64 rng = sim::noise_rng(17, ~uint64_t{0}, c);
      truth.cameras[c] = sim::jitter_camera(f.believed.cameras[c], 1.0, 10.0, rng);
    }
    const CapturedFrames frames = f.capture(truth, "left-arm-motion:8:3");
    check_frames(frames, f.believed, "believed.toml", f.blob, "test.blob");
    RefineOptions options;
    options.threads = 2;
    options.progress = false;
    const RefineResult result = refine_rig(f.believed, f.blob, f.body, frames, options);
    REQUIRE(result.cameras.size() == truth.cameras.size());
    // Where the body's rest vertices land in the image, against where the true camera puts them
    // (mean distance, px): what a silhouette can tell of a camera. An orbit about the actor moves
    // them least (refine_rig.h), so the pose error itself is bounded only loosely.
    const auto reprojection_px = [&](const sim::Camera& camera, const sim::Camera& reference) {
      double sum = 0;
      for (const Eigen::Vector3f& p : f.body.rest_positions_m)
        sum += (camera.project(p.cast<double>()) - reference.project(p.cast<double>())).norm();
      return sum / static_cast<double>(f.body.rest_positions_m.size());
    };
    for (size_t c = 0; c < truth.cameras.size(); ++c) {
      CAPTURE(c);
      const auto [deg_before, mm_before] = camera_error(f.believed.cameras[c], truth.cameras[c]);
      CHECK(deg_before == doctest::Approx(1.0).epsilon(1e-9));
      CHECK(mm_before == doctest::Approx(10.0).epsilon(1e-9));
      CHECK(reprojection_px(f.believed.cameras[c], truth.cameras[c]) > 4.0);
      CHECK(reprojection_px(result.rig.cameras[c], truth.cameras[c]) < 0.25);
      const auto [deg, mm] = camera_error(result.rig.cameras[c], truth.cameras[c]);
      CHECK(deg < deg_before);
      CHECK(result.cameras[c].iou_after > result.cameras[c].iou_before);
    }
  }

  TEST_CASE("frames read from EXR files and from a frame stream are the masks that were written") {
    Fixture& f = fixture();
    const CapturedFrames frames = f.capture(f.believed, "left-arm-motion:5:3");
    const std::string dir = "/tmp/mocap_test_refine_rig_exr";
    const std::string stream_path = "/tmp/mocap_test_refine_rig.stream";
    std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
    {
      sim::FrameStreamWriter stream(stream_path, f.believed.cameras);
      for (int32_t i = 0; i < frames.frames(); ++i) {
        std::vector<sim::CameraImage> images(f.believed.cameras.size());
        for (size_t c = 0; c < images.size(); ++c) {
          images[c].width_px = frames.width_px[c];
          images[c].height_px = frames.height_px[c];
          images[c].mask = frames.masks[static_cast<size_t>(i)][c];
          sim::ExrFrame exr;
          exr.camera = f.believed.cameras[c];
          exr.image = images[c];
          sim::write_exr(sim::exr_frame_path(dir, i, c), exr);
        }
        stream.write(static_cast<uint64_t>(i), 0, {1.0f, 2.0f, 3.0f}, images);
      }
      stream.finish();
    }
    // At most 3 of the 5 frames, spread evenly: frames 0, 1 and 3.
    for (const CapturedFrames& read : {read_exr_frames(dir, 3), read_frame_stream(stream_path, 3)}) {
      CAPTURE(read.source);
      REQUIRE(read.frames() == 3);
      REQUIRE(read.cameras == 2);
      CHECK(read.width_px == frames.width_px);
      CHECK(read.height_px == frames.height_px);
      const int32_t expected[] = {0, 1, 3};
      for (int32_t i = 0; i < 3; ++i)
        for (size_t c = 0; c < 2; ++c) {
          const std::vector<uint8_t>& a = read.masks[static_cast<size_t>(i)][c];
          const std::vector<uint8_t>& b = frames.masks[static_cast<size_t>(expected[i])][c];
          REQUIRE(a.size() == b.size());
          bool same = true;
          for (size_t p = 0; p < a.size(); ++p) same = same && ((a[p] != 0) == (b[p] != 0));
          CHECK(same);
        }
    }
    std::system(("rm -rf " + dir).c_str());
    std::remove(stream_path.c_str());
  }

  TEST_CASE("frames of another size or camera count than the rig's are refused with the numbers") {
    Fixture& f = fixture();
    CapturedFrames frames = f.capture(f.believed, "left-arm-motion:2:3");
    CapturedFrames wrong_size = frames;
    wrong_size.width_px[1] = 640;
    CHECK_THROWS_WITH_AS(check_frames(wrong_size, f.believed, "believed.toml", f.blob, "test.blob"),
                         doctest::Contains("camera 1 frame size 640x240, but believed.toml cam_1.size = [320, 240]"),
                         sim::Error);
    CapturedFrames one_camera = frames;
    one_camera.cameras = 1;
    CHECK_THROWS_WITH_AS(check_frames(one_camera, f.believed, "believed.toml", f.blob, "test.blob"),
                         doctest::Contains("1 cameras, but the rig believed.toml has 2"), sim::Error);
  }

  TEST_CASE("a rig with another camera count than the blob's is refused") {
    Fixture& f = fixture();
    const CapturedFrames frames = f.capture(f.believed, "left-arm-motion:2:3");
    sim::Rig three = f.believed;
    three.cameras.push_back(three.cameras[0]);
    CHECK_THROWS_WITH_AS(check_frames(frames, three, "three.toml", f.blob, "test.blob"),
                         doctest::Contains("test.blob: m = 2 cameras, but the rig three.toml has 3"), sim::Error);
  }

  TEST_CASE("a set in which a camera sees no person is refused, naming every such camera") {
    Fixture& f = fixture();
    CapturedFrames frames = f.capture(f.believed, "left-arm-motion:2:3");
    for (auto& row : frames.masks) std::fill(row[1].begin(), row[1].end(), 0);
    CHECK_THROWS_WITH_AS(check_frames(frames, f.believed, "believed.toml", f.blob, "test.blob"),
                         doctest::Contains("no person in any of the 2 frames of cam_1 (camera 1)"), sim::Error);
    for (auto& row : frames.masks) std::fill(row[0].begin(), row[0].end(), 0);
    CHECK_THROWS_WITH_AS(check_frames(frames, f.believed, "believed.toml", f.blob, "test.blob"),
                         doctest::Contains("of cam_0 (camera 0), cam_1 (camera 1)"), sim::Error);
  }

  TEST_CASE("an output that cannot be written, or a refused set, leaves no calibration file") {
    Fixture& f = fixture();
    const std::string blob_path = "/tmp/mocap_test_refine_rig.blob";
    std::ofstream(blob_path, std::ios::binary).write(reinterpret_cast<const char*>(f.blob_bytes.data()),
                                                      static_cast<std::streamsize>(f.blob_bytes.size()));
    const std::string log = "/tmp/mocap_test_refine_rig.log";
    const auto run = [&](const std::string& frames_dir, const std::string& out) {
      const std::string command = std::string(MOCAP_REFINE_RIG_EXE) + " --rig " MOCAP_DATA_DIR "/rigs/paper_2cam.toml" +
                                  " --frames " + frames_dir + " --blob " + blob_path + " --out " + out + " --quiet 2> " + log;
      const int status = std::system(command.c_str());
      std::ifstream in(log);
      std::string line;
      std::getline(in, line);
      return std::make_pair(status, line);
    };
    const auto [unwritable_status, unwritable] = run("/tmp", "/nonexistent_dir_for_refine_test/new.toml");
    CHECK(unwritable_status != 0);
    CHECK(unwritable == "mocap-refine-rig: /nonexistent_dir_for_refine_test/new.toml: cannot write the calibration here");
    // A directory without frames: refused, and --out is not there afterwards.
    const std::string empty_dir = "/tmp/mocap_test_refine_rig_empty";
    std::system(("mkdir -p " + empty_dir).c_str());
    const std::string out = "/tmp/mocap_test_refine_rig_new.toml";
    std::remove(out.c_str());
    const auto [refused_status, refused] = run(empty_dir, out);
    CHECK(refused_status != 0);
    CHECK(refused.find("no frame_NNNNNN_camC.exr files") != std::string::npos);
    CHECK_FALSE(std::ifstream(out).good());
    CHECK_FALSE(std::ifstream(out + ".partial").good());
    std::remove(blob_path.c_str());
  }

  TEST_CASE("mocap-sim --rendered-rig writes the jittered cameras it rendered with, in the rig file's format") {
    const std::string out = "/tmp/mocap_test_refine_rig_rendered.toml";
    const std::string rig_path = MOCAP_DATA_DIR "/rigs/paper_2cam.toml";
    const std::string command = std::string(MOCAP_SIM_EXE) + " --rig " + rig_path +
                                " --poses left-arm:1:1 --noise jitter_deg=2,jitter_mm=20,seed=9 --png /tmp/mocap_test_refine_rig.png"
                                " --rendered-rig " + out + " --quiet > /dev/null";
    REQUIRE(std::system(command.c_str()) == 0);
    const sim::Rig believed = sim::load_rig(rig_path);
    const sim::Rig rendered = sim::load_rig(out);
    REQUIRE(rendered.cameras.size() == believed.cameras.size());
    for (size_t c = 0; c < believed.cameras.size(); ++c) {
      std::mt19937_64 rng = sim::noise_rng(9, ~uint64_t{0}, c);
      const sim::Camera truth = sim::jitter_camera(believed.cameras[c], 2.0, 20.0, rng);
      const auto [deg, mm] = camera_error(rendered.cameras[c], truth);
      CHECK(deg < 1e-9);
      CHECK(mm < 1e-9);
      CHECK(rendered.cameras[c].name == believed.cameras[c].name);
    }
    std::remove(out.c_str());
    std::remove("/tmp/mocap_test_refine_rig.png");
  }
}
