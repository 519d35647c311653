// Retargeting CMU motion onto the body's rig.
//
// The rest poses differ (CMU: T-pose, the mesh: A-pose with bent elbows), so rotations are not
// copied joint to joint. For each mapped limb bone, R_align rotates the mesh's rest bone direction
// onto the clip's rest bone direction; the body bone's world rotation is then
// R_world_clip(bone) * R_align, which puts the mesh bone along the clip bone in every frame. Torso,
// pelvis, clavicles, neck and head copy the clip's world rotation (R_align = identity), since their
// rest directions agree up to converter quirks. Unmapped bones (twist bones, spine04/02, neck03)
// keep the identity local rotation.
#pragma once
#include <mocap/sim/body.h>
#include <mocap/sim/bvh.h>

#include <cstdint>
#include <string>
#include <vector>

namespace mocap::sim {

struct RetargetOptions {
  double metres_per_unit = k_cmu_metres_per_unit;
  /// Root translation zero in every frame (training sets fix the root).
  bool pin_root_translation = false;
  /// Root rotation identity in every frame (the body keeps facing +Z).
  bool pin_root_rotation = false;
  /// First clip frame used; -1 = automatic: 1 for "*_cgspeed*" files, whose frame 0 is a synthetic
  /// T-pose added by the converter, else 0.
  int32_t first_frame = -1;
};

struct RetargetBone {
  std::string clip_joint;
  std::string body_joint;
  bool align = false;   ///< limb bone: rest direction aligned (see above)
};

/// The CMU -> MakeHuman map (../shared/data/README.md), fingers and thumbs left out.
const std::vector<RetargetBone>& cmu_to_makehuman_bones();

class Retargeter {
 public:
  /// Throws Error "CLIP: unknown joint 'x'" / "BODY: unknown joint 'x'" if a mapped joint is missing.
  Retargeter(const BvhClip& clip, const Body& body, const RetargetOptions& options = {});

  int32_t frame_count() const;      ///< frames after the skipped first ones
  double frame_time_s() const;
  /// The body pose of frame `frame` (0 = the first used clip frame). Throws Error if out of range.
  Pose pose(int32_t frame) const;
  /// Body joints that receive a rotation from the clip (root included), in skeleton order.
  const std::vector<int32_t>& mapped_body_joints() const { return mapped_body_joints_; }

 private:
  struct Bone {
    int32_t clip_joint;
    int32_t body_joint;
    Eigen::Quaterniond align;  ///< mesh rest direction -> clip rest direction
  };
  // Copies, so a Retargeter built from temporaries stays valid.
  BvhClip clip_;
  Skeleton body_skeleton_;
  RetargetOptions options_;
  int32_t first_frame_ = 0;
  double translation_scale_ = 1;   ///< clip units -> body metres (leg-length ratio included)
  std::vector<Bone> bones_;        ///< in body skeleton order
  std::vector<int32_t> mapped_body_joints_;
};

}  // namespace mocap::sim
