// mocap-refine-rig: repairs a calibration from frames the rig captured. Estimates the poses with
// the blob, searches each camera's correction of camera_from_world that makes the rendered
// silhouettes agree best with the captured ones (refine_rig.h), and writes the calibration file
// again with only the cameras' rotation and translation changed. The logic is refine_rig; this is
// its command line.
#include <cstdio>
#include <fstream>
#include <string>

#include <CLI/CLI.hpp>

#include "mocap/blob.h"
#include "mocap/offline/model_blob.h"
#include "mocap/offline/refine_rig.h"
#include "mocap/offline/report_file.h"
#include "mocap/sim/body.h"
#include "mocap/sim/error.h"
#include "mocap/sim/rig.h"

using namespace mocap;
using namespace mocap::offline;

int main(int argc, char** argv) {
  CLI::App app{"mocap-refine-rig: correct each camera's pose in a calibration from captured silhouettes"};
  std::string rig_path, frames_dir, stream_path, blob_path, out_path, truth_path, body_path = sim::default_body_path(),
              body_shape_text;
  RefineOptions options;
  int32_t max_frames = 40;
  bool quiet = false;
  app.add_option("--rig", rig_path, "the calibration the rig believes (aniposelib / Pose2Sim calibration.toml)")->required();
  CLI::Option* frames_option =
      app.add_option("--frames", frames_dir, "captured frames: DIR/frame_NNNNNN_camC.exr (as mocap-train --frames reads)");
  CLI::Option* stream_option =
      app.add_option("--stream", stream_path, "captured frames: a frame stream file (as mocap-sim --stream writes)");
  frames_option->excludes(stream_option);
  app.add_option("--blob", blob_path, "the model blob whose estimator gives the poses (trained for this rig)")->required();
  app.add_option("--out", out_path, "the corrected calibration to write (same format and unit as --rig)")->required();
  app.add_option("--body", body_path, "skinned glTF 2.0 body")->capture_default_str();
  app.add_option("--body-shape", body_shape_text, "the actor's build for the renders: height=1.04,arms=0.97,... or "
                                                  "FILE.json (default: the shape recorded in the blob)");
  app.add_option("--threads", options.threads, "render threads (0 = all cores)")->capture_default_str();
  app.add_option("--max-frames", max_frames, "use at most N frames, spread evenly over the set (0 = all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--truth", truth_path, "a simulation's true calibration: also report each camera's error before and "
                                        "after refinement against it");
  app.add_flag("--quiet", quiet, "no progress lines");
  CLI11_PARSE(app, argc, argv);
  options.progress = !quiet;
  try {
    if (frames_dir.empty() && stream_path.empty()) throw sim::Error("give the captured frames: --frames DIR or --stream FILE");
    // The output must be writable before the work starts; the file itself is written (through a
    // partial file and a rename) only at the end.
    require_writable_report(out_path, "the calibration");
    const sim::Rig rig = sim::load_rig(rig_path);
    MappedFile file;
    const BlobView blob = open_blob_file(blob_path, file);
    const sim::Rig truth = truth_path.empty() ? sim::Rig{} : sim::load_rig(truth_path);
    if (!truth_path.empty() && truth.cameras.size() != rig.cameras.size())
      throw sim::error_at(truth_path, 0, std::to_string(truth.cameras.size()) + " cameras, but the rig " + rig_path +
                                             " has " + std::to_string(rig.cameras.size()));
    const CapturedFrames frames =
        frames_dir.empty() ? read_frame_stream(stream_path, max_frames) : read_exr_frames(frames_dir, max_frames);
    check_frames(frames, rig, rig_path, blob, blob_path);
    const sim::BodyShape body_shape =
        body_shape_text.empty() ? blob_body_shape(*blob.metadata) : sim::parse_body_shape(body_shape_text);
    const sim::Body body = sim::shape_body(sim::load_body(body_path), body_shape);
    const RefineResult result = refine_rig(rig, blob, body, frames, options);
    write_report_file(out_path, sim::rig_file_with_poses(rig, result.rig.cameras));
    std::printf("mocap-refine-rig: %d frames with a pose, %.1f s; wrote %s\n", result.frames_used, result.seconds,
                out_path.c_str());
    for (size_t c = 0; c < result.cameras.size(); ++c) {
      const CameraRefinement& r = result.cameras[c];
      std::printf("  %s: correction %.3f deg, %.1f mm; IoU %.4f -> %.4f", r.name.c_str(), r.rotation_deg, r.translation_mm,
                  r.iou_before, r.iou_after);
      if (!truth_path.empty()) {
        const auto [deg_before, mm_before] = camera_error(rig.cameras[c], truth.cameras[c]);
        const auto [deg_after, mm_after] = camera_error(result.rig.cameras[c], truth.cameras[c]);
        std::printf("; error against the truth %.3f deg, %.1f mm -> %.3f deg, %.2f mm", deg_before, mm_before, deg_after,
                    mm_after);
      }
      std::printf("\n");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap-refine-rig: %s\n", e.what());
    return 1;
  }
  return 0;
}
