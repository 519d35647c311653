// The capture volume and the limbs of a part-knn model (DESIGN §4.1): the fixed upper-body crop,
// the side parts, each part's tile bits and the bit order that makes every part's bits one run.
#pragma once

#include <cstdint>
#include <vector>

#include "mocap/offline/training_set.h"
#include "mocap/preprocess.h"
#include "mocap/sim/body.h"
#include "mocap/sim/pose_set.h"
#include "mocap/sim/rig.h"

namespace mocap::offline {

/// The crop rule of `--crop upper-body`: per camera, the union over `pose_set` of the projected
/// box of every vertex that is not on a leg (thigh, shin, foot), grown by 5 % of its size on each
/// side and clamped to the image. The legs of an upper-body model never move, so cutting them off
/// doubles the tile's resolution on the arms; and a fixed crop keeps a tile pixel on one ray, so
/// raising one arm no longer rescales the other arm's pixels (the silhouette box does).
std::vector<PixelBox> upper_body_crops(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& pose_set,
                                       int32_t threads);

/// The body part ids of skeleton joint `joint` and of every joint below it, in skeleton order, each once.
std::vector<uint8_t> body_parts_below(const sim::Body& body, int32_t joint);

/// The parts of `--parts sides`: the active joints grouped by their name's side (".L", ".R"),
/// each group a run of consecutive active joints, its body parts those of the joints and of every
/// joint below them. Empty when fewer than two sides have active joints. Throws sim::Error when a
/// side's joints are not consecutive in the pose vector.
std::vector<TrainingPart> side_parts(const sim::Body& body, const std::vector<int32_t>& active_joints);

/// Each part's mask from set.part_coverage: the tile bits that the part covers in at least
/// `min_share` of the frames and more often than any other part (a tie to the first part): a bit
/// both arms reach belongs to the one that is there more often (on protocol B's training folds
/// this beat giving it to both), and each bit belongs to one part, so order_bits_by_part makes
/// every mask one run. Throws when a mask comes out empty.
void part_masks_from_coverage(TrainingSet& set, double min_share = 0.002);

/// Reorders the bits of every image and mask so that each part's mask is one run of bits (part 0's
/// bits first, then part 1's, ..., then the rest, each in tile order) and records the order in
/// set.bit_order. Hamming distances between images do not change; part-knn then reads a part's
/// few dozen words instead of the whole image.
void order_bits_by_part(TrainingSet& set);

}  // namespace mocap::offline
