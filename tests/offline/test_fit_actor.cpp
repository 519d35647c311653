// mocap-fit-actor's library (fit_actor.h) on rendered frames of the reference pose: a known body
// shape and placement are recovered; and the command line refuses frames it cannot use.
#include <doctest/doctest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "mocap/offline/fit_actor.h"
#include "mocap/offline/silhouette_agreement.h"
#include "mocap/sim/body_shape.h"
#include "mocap/sim/noise.h"
#include "mocap/sim/placement.h"
#include "mocap/sim/pose_set.h"

namespace mocap::offline {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The four-camera ring at half its resolution, so that the test renders fast.
sim::Rig small_ring() {
  sim::Rig rig = sim::load_rig(MOCAP_DATA_DIR "/rigs/ring_4cam.toml");
  for (sim::Camera& camera : rig.cameras) camera = scaled_camera(camera, 2);
  return rig;
}

TEST_SUITE("fit_actor") {
  TEST_CASE("the fit recovers a known body shape and placement from frames of the reference pose") {
    const sim::Rig rig = small_ring();
    const sim::Body body = sim::load_body(sim::default_body_path());
    const sim::BodyShape truth = sim::parse_body_shape("height=1.05,arms=0.96,legs=1.03,shoulders=1.03,girth=1.1");
    const sim::Body shaped = sim::shape_body(body, truth);
    sim::PoseSet set = sim::make_pose_set("reference:12:5", shaped);
    sim::apply_placement(sim::parse_placement("x=0.06,z=-0.04,yaw=5"), shaped, set);
    const CapturedFrames frames = render_captured_frames(rig, shaped, set, "rendered");
    FitActorOptions options;
    options.threads = 2;
    options.progress = false;
    const ActorFit fit = fit_actor(rig, body, frames, options);
    INFO(fit.shape.text());
    CHECK(fit.frames_used == 12);
    CHECK(std::abs(sim::body_stature_m(sim::shape_body(body, fit.shape)) - sim::body_stature_m(shaped)) < 0.01);
    CHECK(fit.shape.arms == doctest::Approx(truth.arms).epsilon(0.03));
    CHECK(fit.shape.legs == doctest::Approx(truth.legs).epsilon(0.03));
    CHECK(fit.shape.shoulders == doctest::Approx(truth.shoulders).epsilon(0.03));
    CHECK(fit.shape.girth == doctest::Approx(truth.girth).epsilon(0.03));
    CHECK(std::abs(fit.x_m - 0.06) < 0.01);
    CHECK(std::abs(fit.z_m + 0.04) < 0.01);
    CHECK(std::abs(fit.yaw_deg - 5) < 1);
    CHECK(fit.iou_after > fit.iou_before);
    CHECK(fit.iou_after > 0.9);
    CHECK(fit.outline_px == 0);
  }

  TEST_CASE("the fit finds a strict segmenter's outline, and the body under it") {
    // Given frames of a shaped actor whose masks a segmenter gives a pixel inside the outline
    const sim::Rig rig = small_ring();
    const sim::Body body = sim::load_body(sim::default_body_path());
    const sim::BodyShape truth = sim::parse_body_shape("height=0.97,arms=1.03,girth=0.95");
    const sim::Body shaped = sim::shape_body(body, truth);
    const sim::PoseSet set = sim::make_pose_set("reference:8:6", shaped);
    CapturedFrames frames = render_captured_frames(rig, shaped, set, "rendered");
    for (auto& row : frames.masks)
      for (size_t c = 0; c < row.size(); ++c) sim::erode(row[c], frames.width_px[c], frames.height_px[c], 1);
    FitActorOptions options;
    options.threads = 2;
    options.progress = false;

    // When the fit runs on them
    const ActorFit fit = fit_actor(rig, body, frames, options);

    // Then it reports the outline, and the girth is the body's rather than the outline's
    INFO(fit.shape.text());
    CHECK(fit.outline_px == -1);
    CHECK(std::abs(sim::body_stature_m(sim::shape_body(body, fit.shape)) - sim::body_stature_m(shaped)) < 0.01);
    CHECK(fit.shape.arms == doctest::Approx(truth.arms).epsilon(0.03));
    CHECK(fit.shape.girth == doctest::Approx(truth.girth).epsilon(0.03));
  }

  TEST_CASE("mocap-fit-actor refuses frames without a person and frames of another rig, in one line, and writes nothing") {
    const std::string dir = "/tmp/mocap_test_fit_actor";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    const std::string ring = MOCAP_DATA_DIR "/rigs/ring_4cam.toml", paper = MOCAP_DATA_DIR "/rigs/paper_2cam.toml";
    const std::string away = dir + "/away.stream", here = dir + "/here.stream", out = dir + "/shape.json";
    REQUIRE(std::system((std::string(MOCAP_SIM_EXE) + " --rig " + paper + " --poses reference:3 --placement x=40 --quiet --stream " +
                         away + " > /dev/null").c_str()) == 0);
    REQUIRE(std::system((std::string(MOCAP_SIM_EXE) + " --rig " + ring + " --poses reference:3 --quiet --stream " + here +
                         " > /dev/null").c_str()) == 0);
    const auto fit = [&](const std::string& rig, const std::string& stream) {
      const std::string err = dir + "/err";
      const int status = std::system((std::string(MOCAP_FIT_ACTOR_EXE) + " --rig " + rig + " --stream " + stream + " --out " +
                                      out + " --quiet > /dev/null 2> " + err).c_str());
      CHECK(status != 0);
      return read_text(err);
    };
    CHECK(fit(paper, away) == "mocap-fit-actor: " + away + ": no person in any of the 3 frames of cam_0 (camera 0), cam_1 (camera 1)\n");
    CHECK(fit(paper, here) == "mocap-fit-actor: " + here + ": 4 cameras, but the rig " + paper + " has 2\n");
    const std::string malformed = dir + "/bad.stream";
    std::ofstream(malformed) << "not a stream";
    CHECK(fit(paper, malformed).rfind("mocap-fit-actor: " + malformed + ": ", 0) == 0);
    CHECK(!std::filesystem::exists(out));
    std::filesystem::remove_all(dir);
  }
}

}  // namespace
}  // namespace mocap::offline
