// Preprocessing (DESIGN §4.1), identical for training and run time: the trainer calls these very
// functions on simulator frames.
//
// Per camera: threshold (pixel >= threshold is person), crop to the bounding box of the person
// pixels, area-resize the box to S×S (each output cell averages the exact fractional area it
// covers; computed in integers so x86 and ARM agree bit for bit), and set the cell when the
// covered person fraction is >= 1/2. The m tiles are placed side by side in camera order, making
// an S-row × (m·S)-column strip, vectorised row-major: bit i = row·(m·S) + camera·S + column,
// stored in word i / 64 at bit position i % 64 (LSB first). Bits past m·S·S are zero.
#pragma once

#include <cstdint>

#include "mocap/capacity.h"
#include "mocap/status.h"

namespace mocap {

/// One camera's mask, not owned. Row r starts at pixels + r·stride (stride >= width, in bytes).
struct FrameView {
  const uint8_t* pixels = nullptr;
  int32_t width = 0;   ///< pixels
  int32_t height = 0;  ///< pixels
  int32_t stride = 0;  ///< bytes between rows
};

/// Words of one packed image of m cameras: ceil(m·S·S / 64).
constexpr int32_t words_per_image(int32_t m) { return (m * kTileBits + 63) / 64; }

/// A pixel rectangle, inclusive: the person's bounding box, or a fixed crop.
struct PixelBox {
  int32_t x0 = 0, y0 = 0, x1 = -1, y1 = -1;
};

/// A clean-up of the masks in preprocessing (BlobMetadata::mask_cleanup), the same in the trainer
/// and on the device.
enum class MaskCleanup : uint32_t {
  kNone = 0,
  /// The silhouette's box (the crop without a fixed crop) is that of the dense person pixels,
  /// those with at least 6 person pixels in their 3×3 neighbourhood (outside the frame counts
  /// as background): specks and flips of a pixel or two off the person do not move or stretch the
  /// crop, while limbs 3 px wide still reach it (2 px wide ones less their last pixel). The tile
  /// averages the mask itself. Nothing changes with a fixed crop.
  kDenseBox = 1,
};
/// Whether `value` is a MaskCleanup this build knows.
constexpr bool known_mask_cleanup(uint32_t value) { return value <= static_cast<uint32_t>(MaskCleanup::kDenseBox); }
/// "none", "dense-box"; "unknown" otherwise.
const char* mask_cleanup_name(uint32_t value);

/// The S×S tile of one frame: `tile_out[r·S + c]` is 0 or 1. `box_out` (optional) gets the crop.
/// kEmptySilhouette when no pixel reaches the threshold, kFullSilhouette when the box touches all
/// four borders (the camera is covered or segmentation failed), kInvalidArgument / kFrameTooLarge
/// for a bad FrameView (field "frame.width" etc.). `threshold` must be >= 1. Never allocates.
///
/// With `fixed_crop` the tile is that rectangle of the frame, whatever the silhouette's extent
/// (BlobCamera::crop); it must lie inside the frame (kBadValue "crop.x1" etc. otherwise). Then
/// kEmptySilhouette means no person pixel inside it and kFullSilhouette a tile of all ones.
///
/// `cleanup` (kBadValue "mask_cleanup" when unknown): with kDenseBox, kEmptySilhouette also when
/// no person pixel is dense.
[[nodiscard]] Status preprocess_tile(const FrameView& frame, uint8_t threshold, uint8_t* tile_out,
                                     PixelBox* box_out = nullptr, const PixelBox* fixed_crop = nullptr,
                                     MaskCleanup cleanup = MaskCleanup::kNone);

/// A status of preprocess_tile for camera `cam`, naming it: silhouette statuses get value = cam,
/// frame field errors become "frame[cam].width" etc. (cameras 0..7).
[[nodiscard]] Status name_camera(Status st, int32_t cam);

/// Packs m tiles (each S·S bytes of 0/1, camera order) into `words_per_image(m)` words: tile bit
/// b (b = (r·m + camera)·S + c, row r and column c of the camera's tile) goes to packed bit b, or
/// to bit_order[b] when given (a permutation of 0..m·S·S−1, ModelView::bit_order).
void pack_tiles(const uint8_t* const* tiles, int32_t m, uint64_t* packed_out, const uint16_t* bit_order = nullptr);

/// The whole of §4.1: m frames → `words_per_image(m)` packed words. On a failing camera the status
/// names it (value = camera index) and `packed_out` is unspecified. 1 <= m <= kMaxCameras.
/// `fixed_crops` (optional, m boxes): the cameras' fixed crops, as in preprocess_tile.
/// `bit_order` (optional): as in pack_tiles. `cleanup`: as in preprocess_tile.
[[nodiscard]] Status preprocess_frames(const FrameView* frames, int32_t m, uint8_t threshold,
                                       uint64_t* packed_out, const PixelBox* fixed_crops = nullptr,
                                       const uint16_t* bit_order = nullptr,
                                       MaskCleanup cleanup = MaskCleanup::kNone);

}  // namespace mocap
