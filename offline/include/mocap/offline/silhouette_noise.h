// Segmentation noise on the training and test silhouettes: blobs, holes, erosion, dilation and
// flips near the person, speckle in the frame, or bit flips on the preprocessed tiles.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "mocap/sim/noise.h"

namespace mocap::offline {

/// Where render_training_set's `noise` goes (image models only; cameras are jittered by the
/// caller). i.i.d. flips over the whole 640×480 frame would put foreground pixels everywhere and
/// make the preprocessing's bounding box the whole frame, which no segmenter does; so
/// `kSilhouetteBox` corrupts each mask near the person: blobs, holes, erosion, dilation and
/// outline flips on the box grown by dilate_px (+ outline_px with outline flips, so neither is
/// clipped), flips inside the clean box itself (so they can neither grow nor move the box, and the
/// tile's scale stays that of the clean silhouette). Speckle alone goes anywhere in the frame: a
/// few isolated false specks far from the person are what a real segmenter leaves. Flips in the box are
/// mostly absorbed by the area-average downsampling to the 60×60 tile (each tile pixel averages
/// ~30 frame pixels before the 0.5 threshold), so `kTile` instead flips each bit of the
/// preprocessed tiles with probability flip_fraction: the prototype's "5 % i.i.d. flips on the
/// test tiles".
enum class NoiseTarget { kSilhouetteBox, kTile };

/// Flips each of the `bits` bits of one packed image with probability `fraction`.
void flip_tile_bits(uint64_t* packed, int32_t bits, double fraction, std::mt19937_64& rng);

/// The silhouette-local noise described above, on one 0/255 mask of width × height.
void apply_silhouette_noise(const sim::NoiseSpec& noise, std::vector<uint8_t>& mask, int32_t width, int32_t height,
                            std::mt19937_64& rng);

/// The per-sample noise of an augmented training set (mocap-train --train-noise): the samples i
/// with floor((i + 1)·fraction) > floor(i·fraction), a `fraction` of the n spread evenly, each get
/// one of the image kinds `spec` names, drawn uniformly with the generator seeded by (spec.seed,
/// i): erosion or dilation by a radius uniform in 1..the spec's, the other kinds (flips, blobs,
/// holes, speckle, outline flips) at the spec's level; the others get no noise. Throws sim::Error
/// when `spec` has no image kind or camera jitter, or fraction is outside (0, 1].
std::vector<sim::NoiseSpec> training_noise(const sim::NoiseSpec& spec, double fraction, int32_t n);

}  // namespace mocap::offline
