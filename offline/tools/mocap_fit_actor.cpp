// mocap-fit-actor: the first step of bringing up a new actor. From frames in which they hold the
// reference pose (mocap-sim --poses reference renders it), fits the body shape and placement whose
// rendered silhouettes agree best with the captured ones (fit_actor.h), prints them with the
// agreement, and writes the shape as the JSON file that --body-shape reads. The logic is
// fit_actor; this is its command line.
#include <cstdio>
#include <fstream>
#include <string>

#include <CLI/CLI.hpp>

#include "mocap/offline/fit_actor.h"
#include "mocap/offline/report_file.h"
#include "mocap/offline/refine_rig.h"
#include "mocap/sim/body.h"
#include "mocap/sim/body_shape.h"
#include "mocap/sim/error.h"
#include "mocap/sim/rig.h"

using namespace mocap;
using namespace mocap::offline;

int main(int argc, char** argv) {
  CLI::App app{"mocap-fit-actor: fit the actor's body shape and placement to frames of the reference pose"};
  std::string rig_path, frames_dir, stream_path, out_path, body_path = sim::default_body_path();
  FitActorOptions options;
  int32_t max_frames = 16;
  bool quiet = false;
  app.add_option("--rig", rig_path, "the rig's calibration (aniposelib / Pose2Sim calibration.toml)")->required();
  CLI::Option* frames_option =
      app.add_option("--frames", frames_dir, "captured frames of the reference pose: DIR/frame_NNNNNN_camC.exr");
  CLI::Option* stream_option =
      app.add_option("--stream", stream_path, "captured frames of the reference pose: a frame stream file");
  frames_option->excludes(stream_option);
  app.add_option("--out", out_path, "the body shape to write (JSON: height, arms, legs, shoulders, girth), for --body-shape")
      ->required();
  app.add_option("--body", body_path, "skinned glTF 2.0 body (the shipped mesh the shape scales)")->capture_default_str();
  app.add_option("--threads", options.threads, "render threads (0 = all cores)")->capture_default_str();
  app.add_option("--max-frames", max_frames, "use at most N frames, spread evenly over the set (0 = all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_flag("--quiet", quiet, "no progress lines");
  CLI11_PARSE(app, argc, argv);
  options.progress = !quiet;
  try {
    if (frames_dir.empty() && stream_path.empty()) throw sim::Error("give the captured frames: --frames DIR or --stream FILE");
    require_writable_report(out_path, "the body shape");
    const sim::Rig rig = sim::load_rig(rig_path);
    const CapturedFrames frames =
        frames_dir.empty() ? read_frame_stream(stream_path, max_frames) : read_exr_frames(frames_dir, max_frames);
    check_frames(frames, rig, rig_path);
    const sim::Body body = sim::load_body(body_path);
    const ActorFit fit = fit_actor(rig, body, frames, options);
    sim::write_body_shape_json(out_path, fit.shape);
    std::printf("mocap-fit-actor: %d frames, %d candidates rendered, %.1f s; wrote %s\n", fit.frames_used, fit.evaluations,
                fit.seconds, out_path.c_str());
    std::printf("  body shape: height %.4f, arms %.4f, legs %.4f, shoulders %.4f, girth %.4f (stature %.3f m)\n",
                fit.shape.height, fit.shape.arms, fit.shape.legs, fit.shape.shoulders, fit.shape.girth,
                sim::body_stature_m(sim::shape_body(body, fit.shape)));
    std::printf("  placement: x=%.3f,z=%.3f,yaw=%.1f\n", fit.x_m, fit.z_m, fit.yaw_deg);
    std::printf("  outline: %+d px (%s); train with --body-shape %s --outline-px %d\n", fit.outline_px,
                fit.outline_px < 0   ? "the masks lie inside the body's outline"
                : fit.outline_px > 0 ? "the masks reach past the body's outline"
                                     : "the masks follow the body's outline",
                out_path.c_str(), fit.outline_px);
    std::printf("  IoU %.4f -> %.4f:", fit.iou_before, fit.iou_after);
    for (size_t c = 0; c < fit.camera_iou.size(); ++c) std::printf(" %s %.4f", rig.cameras[c].name.c_str(), fit.camera_iou[c]);
    std::printf("\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap-fit-actor: %s\n", e.what());
    return 1;
  }
  return 0;
}
