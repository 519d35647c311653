// mocap-train: renders the training set with the simulator on all cores (or reads EXR frames),
// preprocesses it with the firmware core, learns the aligned manifold when the protocol uses it
// (DESIGN §4) and writes the model blob through the firmware's host writer (§5). The logic is
// train_model (offline/train.h); this is its command line.
#include <cstdio>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "mocap/capacity.h"
#include "mocap/offline/train.h"
#include "mocap/sim/body.h"

using namespace mocap;
using namespace mocap::offline;

namespace {

// Sets `field` from the option only when it was given, so the protocol's value stays otherwise.
template <class T>
CLI::Option* add_protocol_option(CLI::App& app, const std::string& name, std::optional<T>& field, const std::string& help) {
  return app.add_option_function<T>(name, [&field](const T& value) { field = value; }, help);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mocap-train: render the training set, learn the model, write the model blob"};
  TrainOptions o;
  o.body_path = sim::default_body_path();
  bool quiet = false;
  std::string manifold;
  add_protocol_option(app, "--rig", o.rig_path, "calibration.toml of the cameras (default: the protocol's: A paper_2cam, "
                                                "B ring_4cam)");
  app.add_option("--body", o.body_path, "skinned glTF 2.0 body")->capture_default_str();
  app.add_option("--body-shape", o.body_shape, "the actor's build the model is trained for: height=1.04,arms=0.97,legs=1,"
                                               "shoulders=1.02,girth=1.1 (scale factors in 0.7..1.4, missing ones 1) or "
                                               "FILE.json (mocap-fit-actor writes it); recorded in the blob; default the "
                                               "shipped body");
  add_protocol_option(app, "--poses", o.poses, "training pose set: left-arm:N[:seed], upper-body:N[:seed], bvh:FILE[:stride], "
                                               "bvh-upper-body:FILE[:stride], SPEC+SPEC+... (default: the protocol's set)");
  app.add_option("--frames", o.frames_dir, "train on frames rendered elsewhere: DIR/frame_NNNNNN_camC.exr (sim/exr.h; "
                                           "mocap-sim --out writes them); the cameras come from the files, the poses "
                                           "from their headers or from --poses (frame i = pose i)");
  app.add_option("--protocol", o.protocol, "experiment protocol; A = the paper's left-arm experiment: poses "
                                           "left-arm:4000:1, k = 12, k_pose = 12, d = 3, mu and k_out validated (k_out in "
                                           "8..12), paper rig, the aligned manifold, --mask-cleanup dense-box; B = the upper body: poses "
                                           "upper-body-elbow:54750:1 (elbow hinge and forearm roll from the train clips) + "
                                           "upper-body-elbow-near:18250:2:30 (arms within 30° of the clips') + the shoulders "
                                           "and elbows of data/bvh/train/*.bvh every 4th frame, k = 24, four-camera ring, "
                                           "--crop upper-body, --parts sides, no manifold (--manifold on learns it with d = "
                                           "12, mu 0.01, k_out 8; --mu auto --k-out 0 validates them again)")
      ->capture_default_str();
  add_protocol_option(app, "--k", o.k, "image neighbours of the training graph and the shipped methods (blob k)")
      ->check(CLI::Range(2, kMaxK));
  add_protocol_option(app, "--k-pose", o.k_pose, "pose neighbours")->check(CLI::Range(2, kMaxK));
  add_protocol_option(app, "--dim", o.dim, "embedding dimension d")->check(CLI::Range(1, kMaxDim));
  add_protocol_option(app, "--mu", o.mu, "alignment weight, or 'auto' (leave-out validation on the training set)");
  add_protocol_option(app, "--k-out", o.k_out, "manifold neighbours; 0 = chosen by validation in 8..12");
  app.add_option("--manifold", manifold, "on: learn the aligned manifold (oos needs it); off: only the image methods "
                                         "(default: the protocol's, A on, B off; on when --mu auto or --k-out 0 validates it)")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--reg", o.reg, "weight regularisation (times the Gram trace)")->capture_default_str();
  add_protocol_option(app, "--crop", o.crop, "tile crop: silhouette (each frame's own box, the paper's) or upper-body (one "
                                             "fixed box per camera around everything but the legs over the training poses); "
                                             "default: the protocol's (A silhouette, B upper-body)");
  add_protocol_option(app, "--parts", o.parts, "part-knn parts: none, or sides (the .L and .R active joints, each with the "
                                               "tile bits it shows in; needs a fixed crop); default: the protocol's (A none, B sides)");
  add_protocol_option(app, "--mask-cleanup", o.mask_cleanup, "mask clean-up in preprocessing, recorded in the blob and "
                                                             "run the same on the device: none, or dense-box (the "
                                                             "silhouette crop is the box of the pixels with 6 or more "
                                                             "person pixels in their 3x3 neighbourhood, so specks off "
                                                             "the person do not stretch it; no effect with a fixed "
                                                             "crop); default: the protocol's (A dense-box, B none)")
      ->check(CLI::IsMember({"none", "dense-box"}));
  add_protocol_option(app, "--train-noise", o.train_noise, "segmentation noise on a share of the training samples "
                                                           "(sim/noise.h keys; each noisy sample gets one of the kinds "
                                                           "given, erode/dilate by a radius uniform in 1..R), e.g. "
                                                           "erode=2,dilate=2,seed=5; 'none' = clean; default: the protocol's");
  add_protocol_option(app, "--train-noise-fraction", o.train_noise_fraction, "the share of the training samples "
                                                                             "--train-noise goes on, spread evenly")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--placement", o.placement, "where the training actor stands and faces: x=0.2,z=-0.1,yaw=15 (every "
                                             "pose) or area=1,yaw=30,seed=3 (per pose, uniform in +-area/2 m and +-yaw "
                                             "deg around the centre spot); default none (the centre, facing +Z)");
  app.add_option("--outline-px", o.outline_px, "the rig's segmenter outline, as mocap-fit-actor reports it: every "
                                               "training mask eroded (< 0) or dilated (> 0) by that many pixels, -3..3")
      ->capture_default_str();
  app.add_option("--seed", o.seed, "seed of the validation split")->capture_default_str();
  app.add_option("--threads", o.threads, "threads (0 = all cores)")->capture_default_str();
  app.add_option("--out", o.out_path, "model blob to write")->required();
  app.add_option("--export-npy", o.export_npy_dir, "also write images.npy (uint8 n x D) and poses.npy to this directory");
  app.add_flag("--quiet", quiet, "no progress lines");
  CLI11_PARSE(app, argc, argv);
  if (!manifold.empty()) o.manifold = manifold == "on";
  o.progress = !quiet;
  try {
    train_model(o, stdout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap-train: %s\n", e.what());
    return 1;
  }
  return 0;
}
