// The robustness sweep: one blob, one test pose set, the error and the per-frame
// confidence at every level of every noise kind (pixel flips, boundary erosion and dilation,
// missing blob chunks, camera pose error), against the same test set without noise.
//
// Every level renders the test set again with the level's NoiseSpec (sim/noise.h; image noise near
// the person, training_set.h), seeded, so a sweep is reproducible. Camera pose error jitters every
// camera of the rig (the blob's cameras unless a rig is given) by exactly the asked angle about a
// random axis before rendering: the test images come from cameras that are not where the blob
// believes them to be.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mocap/blob.h"
#include "mocap/offline/evaluate.h"
#include "mocap/offline/training_set.h"
#include "mocap/sim/body.h"
#include "mocap/sim/noise.h"
#include "mocap/sim/pose_set.h"
#include "mocap/sim/rig.h"

namespace mocap::offline {

/// One level of one kind: `kind` names the model ("clean", "flips_box", "flips_tile", "erode",
/// "dilate", "blobs", "holes", "speckle", "outline_flips", "camera_deg"), `level` its size in the
/// kind's unit (fraction, px, blob radius px, count of holes or specks, fraction, degrees), `spec`
/// the parse_noise_spec text.
struct NoiseLevel {
  std::string kind;
  double level = 0;
  std::string spec;
  NoiseTarget flips_on = NoiseTarget::kSilhouetteBox;
};

/// The default sweep: flips 1, 2, 5, 10 % (inside the person's box and on the tile bits), erosion
/// and dilation 1, 2, 3 px, 2 missing blobs of radius 10, 20, 40 px, 3 and 10 holes (radius up to
/// 4 px), 3 and 20 specks (radius 1 px), 5 and 20 % flips in the 2 px band around the outline,
/// camera rotation error 1° and 2°, all seeded with `seed`; the first level is "clean".
std::vector<NoiseLevel> default_noise_levels(uint64_t seed = 3);

/// Parses "kind:level,kind:level,..." (kinds as above, "clean" needs no level; a "blobs" level is
/// the radius of 2 blobs, a "holes" / "speckle" level their count) into levels seeded with `seed`, "clean" first whether listed or not.
/// Throws sim::Error naming the item.
std::vector<NoiseLevel> parse_noise_levels(const std::string& text, uint64_t seed = 3);

struct NoiseSweepRow {
  NoiseLevel noise;
  double mean_deg = 0, p95_deg = 0, max_deg = 0;  ///< direction error over the test set
  double mean_geodesic_deg = 0;                   ///< mean per-joint geodesic rotation error
  double mean_ratio = 0;                          ///< mean_deg / the clean row's mean_deg
  double mean_confidence = 0;
  double auc_noisy = 0;      ///< ROC AUC of "this level's frame" vs "clean frame" by low confidence
                             ///< (0.5 on the clean row itself)
  double auc_error10 = 0;    ///< ROC AUC of "error > 10°" vs not, by low confidence, at this level;
                             ///< NaN (JSON null) when no frame or every frame is over 10°
  int32_t error10_count = 0; ///< frames with error > 10° at this level
  std::vector<double> error_deg;   ///< per test pose
  std::vector<double> confidence;  ///< per test pose (Estimate::confidence)
};

struct NoiseSweep {
  std::string method;                 ///< eval_method_name
  std::vector<NoiseSweepRow> rows;    ///< rows[0] is clean
  double auc_error10_pooled = 0;      ///< "error > 10°" vs not over every frame of every row
};

/// Renders the test set once per level (the first must be "clean") and runs it through
/// evaluate_blob with every method (oos, image-knn or part-knn: resolve carries no confidence) and
/// `config`; one sweep per method, in order. `rig` is the rig to render with (the blob's cameras).
/// A clip (test_poses.frame_time_s > 0) is estimated in frame order (TestOrder::kClip).
std::vector<NoiseSweep> run_noise_sweep(const BlobView& blob, const sim::Rig& rig, const sim::Body& body,
                                        const sim::PoseSet& test_poses, const std::vector<NoiseLevel>& levels,
                                        const std::vector<EvalMethod>& methods, int32_t threads, bool progress,
                                        const EstimatorConfig& config = {});

/// ROC AUC (Mann–Whitney, ties count one half) of telling `positive` scores from `negative` ones
/// when a *higher* score means positive. 0.5 = chance, 1 = every positive above every negative.
/// Throws sim::Error when either side is empty.
double roc_auc(const std::vector<double>& positive, const std::vector<double>& negative);

/// The table (one line per row: kind, level, mean / p95 / max deg, ratio to clean, mean
/// confidence, AUCs) as text.
std::string noise_sweep_table(const NoiseSweep& sweep);
/// The rows as a JSON array of objects (no per-frame data) with the pooled AUC in every row.
std::string noise_sweep_json(const NoiseSweep& sweep);
/// Writes DIR/noise_sweep.csv (kind,level,spec with ';' for ',',mean_deg,p95_deg,max_deg,mean_ratio,
/// mean_confidence,auc_noisy,auc_error10) and DIR/noise_frames.csv (kind,level,index,error_deg,
/// confidence) and DIR/label.txt, the input of offline/plots/plot_noise.py, for one method's sweep.
void write_noise_sweep_csv(const NoiseSweep& sweep, const std::string& dir, const std::string& label);

}  // namespace mocap::offline
