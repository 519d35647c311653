// The actor's build at bring-up (mocap-fit-actor): from frames in which the user holds the
// reference pose (sim::reference_pose), the body shape (sim/body_shape.h) and the placement (where
// they stand and face, sim/placement.h) whose Embree-rendered silhouettes agree best with the
// captured ones in every camera.
//
// One render of the reference pose per candidate serves every frame: the fit counts its XOR with
// each frame's captured masks, so the held pose's sway averages out. The search is Nelder-Mead over
// the 8 parameters from a quarter of the resolution to the full one, twice: from the shipped body
// and from a scan of each parameter over its plausible span; the better at full resolution wins.
// Then the segmenter's outline offset: the captured masks grown or shrunk back by 1 or 2 pixels,
// the body re-fitted at full resolution for each, the best agreement kept.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mocap/offline/refine_rig.h"
#include "mocap/sim/body.h"
#include "mocap/sim/body_shape.h"
#include "mocap/sim/pose_set.h"
#include "mocap/sim/rig.h"

namespace mocap::offline {

struct FitActorOptions {
  int32_t threads = 0;    ///< render threads (0 = every core)
  bool progress = true;   ///< per level and iteration, the agreement and the values, on stderr
};

struct ActorFit {
  sim::BodyShape shape;
  double x_m = 0, z_m = 0, yaw_deg = 0;  ///< the placement (sim::parse_placement's keys)
  /// The segmenter's outline against the body's, in pixels: -1 = the captured masks lie one pixel
  /// inside it (a strict segmenter), +1 outside; -2..2. Train for it with mocap-train --outline-px.
  int32_t outline_px = 0;
  double iou_before = 0;                 ///< the shipped body at the centre spot, full resolution, all frames used
  double iou_after = 0;                  ///< the fitted body and placement, against the masks with the outline taken back
  std::vector<double> camera_iou;        ///< per camera, after
  int32_t frames_used = 0;               ///< frames in which every camera sees the person
  int32_t evaluations = 0;               ///< candidates rendered
  double seconds = 0;
};

/// Fits `body` (the shipped mesh, unshaped) to `frames` (checked with check_frames against `rig`).
/// Throws mocap::sim::Error naming frames.source when no frame shows the person in every camera.
ActorFit fit_actor(const sim::Rig& rig, const sim::Body& body, const CapturedFrames& frames,
                   const FitActorOptions& options = {});

/// The agreement the fit maximises (IoU at full resolution over the usable frames) at a given
/// shape and placement: how well a body explains the frames. Throws like fit_actor.
double actor_iou(const sim::Rig& rig, const sim::Body& body, const CapturedFrames& frames, const sim::BodyShape& shape,
                 double x_m, double z_m, double yaw_deg);

/// The silhouettes of `set`'s poses of `body` in `rig`'s cameras, as the rig would capture them
/// (a simulation's frames for studies and tests of the fit). `source` names them in messages.
CapturedFrames render_captured_frames(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& set,
                                      const std::string& source);

}  // namespace mocap::offline
