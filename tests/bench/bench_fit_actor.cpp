// The fit of the actor's build (mocap-fit-actor) on rendered frames of random shapes: for each
// trial a shape and placement drawn at random, 30 frames of the reference pose with sway rendered
// in the rig, the fit, and its errors (stature in cm, each factor in %, placement). One JSON
// object per trial, then a summary line. Not a test: the goal is height within 1 cm and
// every other factor within 3 %.
// Usage: bench_fit_actor [--rig FILE] [--trials N] [--seed S] [--threads T]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

#include "mocap/offline/fit_actor.h"
#include "mocap/sim/body_shape.h"
#include "mocap/sim/placement.h"
#include "mocap/sim/pose_set.h"

using namespace mocap;

int main(int argc, char** argv) {
  std::string rig_path = MOCAP_DATA_DIR "/rigs/ring_4cam.toml";
  int trials = 10, threads = 0;
  uint64_t seed = 2101;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--rig")) rig_path = argv[i + 1];
    else if (!std::strcmp(argv[i], "--trials")) trials = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--seed")) seed = std::strtoull(argv[i + 1], nullptr, 10);
    else if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: %s [--rig FILE] [--trials N] [--seed S] [--threads T]\n", argv[0]);
      return 2;
    }
  }
  try {
    const sim::Rig rig = sim::load_rig(rig_path);
    const sim::Body body = sim::load_body(sim::default_body_path());
    std::mt19937_64 rng(seed);
    const auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
    double worst_stature_cm = 0, worst_factor_pct = 0;
    int met = 0;
    for (int t = 0; t < trials; ++t) {
      // People's builds: 1.50-1.83 m tall, limbs and shoulders within 7 %, slim to broad.
      sim::BodyShape truth;
      truth.height = uniform(0.9, 1.1);
      truth.arms = uniform(0.93, 1.07);
      truth.legs = uniform(0.93, 1.07);
      truth.shoulders = uniform(0.93, 1.07);
      truth.girth = uniform(0.85, 1.2);
      char placement_text[96];
      std::snprintf(placement_text, sizeof placement_text, "x=%.3f,z=%.3f,yaw=%.1f", uniform(-0.15, 0.15), uniform(-0.15, 0.15),
                    uniform(-10, 10));
      const sim::Body shaped = sim::shape_body(body, truth);
      sim::PoseSet set = sim::make_pose_set("reference:30:" + std::to_string(seed + static_cast<uint64_t>(t)), shaped);
      const sim::PlacementSpec placement = sim::parse_placement(placement_text);
      sim::apply_placement(placement, shaped, set);
      const offline::CapturedFrames frames = offline::render_captured_frames(rig, shaped, set, "trial " + std::to_string(t));
      offline::FitActorOptions options;
      options.threads = threads;
      options.progress = false;
      const offline::ActorFit fit = offline::fit_actor(rig, body, frames, options);
      const double truth_iou = offline::actor_iou(rig, body, frames, truth, placement.x_m, placement.z_m, placement.yaw_deg);
      const double stature_cm = 100 * (sim::body_stature_m(sim::shape_body(body, fit.shape)) - sim::body_stature_m(shaped));
      const double factors_pct[4] = {100 * (fit.shape.arms / truth.arms - 1), 100 * (fit.shape.legs / truth.legs - 1),
                                     100 * (fit.shape.shoulders / truth.shoulders - 1), 100 * (fit.shape.girth / truth.girth - 1)};
      double worst = 0;
      for (double e : factors_pct) worst = std::max(worst, std::abs(e));
      worst_stature_cm = std::max(worst_stature_cm, std::abs(stature_cm));
      worst_factor_pct = std::max(worst_factor_pct, worst);
      met += std::abs(stature_cm) <= 1.0 && worst <= 3.0;
      std::printf("{\"trial\": %d, \"truth\": \"%s\", \"placement\": \"%s\", \"fit\": \"%s\", \"fit_placement\": "
                  "\"x=%.3f,z=%.3f,yaw=%.1f\", \"stature_error_cm\": %.2f, \"arms_error_pct\": %.2f, \"legs_error_pct\": %.2f, "
                  "\"shoulders_error_pct\": %.2f, \"girth_error_pct\": %.2f, \"iou\": %.4f, \"truth_iou\": %.4f, \"evaluations\": %d, \"seconds\": %.1f}\n",
                  t, truth.text().c_str(), placement_text, fit.shape.text().c_str(), fit.x_m, fit.z_m, fit.yaw_deg, stature_cm,
                  factors_pct[0], factors_pct[1], factors_pct[2], factors_pct[3], fit.iou_after, truth_iou, fit.evaluations, fit.seconds);
      std::fflush(stdout);
    }
    std::printf("{\"rig\": \"%s\", \"trials\": %d, \"seed\": %llu, \"within_goal\": %d, \"worst_stature_error_cm\": %.2f, "
                "\"worst_factor_error_pct\": %.2f}\n",
                rig_path.c_str(), trials, static_cast<unsigned long long>(seed), met, worst_stature_cm, worst_factor_pct);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_fit_actor: %s\n", e.what());
    return 1;
  }
  return 0;
}
