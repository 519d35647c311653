#include "mocap/preprocess.h"

#include <cstring>

namespace mocap {
namespace {

constexpr int32_t S = kTileSide;

// One output column (or row) of the area resize, in "sub-units" of 1/S source pixel: source pixel x
// spans [S·x, S·x + S), output cell o spans [o·len, (o+1)·len) for a box of `len` pixels. All
// overlaps are integers, so the average and its 1/2 threshold are exact on every platform.
struct Span {
  int32_t first;         ///< first source pixel (relative to the box)
  int32_t last;          ///< last source pixel, inclusive
  int32_t first_weight;  ///< overlap of the first pixel (the whole span when first == last)
  int32_t last_weight;   ///< overlap of the last pixel
};

void make_spans(int32_t len, Span* spans) {
  for (int32_t o = 0; o < S; ++o) {
    const int32_t begin = o * len;
    const int32_t end = (o + 1) * len;  // exclusive
    Span sp;
    sp.first = begin / S;
    sp.last = (end - 1) / S;
    if (sp.first == sp.last) {
      sp.first_weight = end - begin;
      sp.last_weight = 0;
    } else {
      sp.first_weight = S * (sp.first + 1) - begin;
      sp.last_weight = end - S * sp.last;
    }
    spans[o] = sp;
  }
}

// "frame.width" of camera 2 → "frame[2].width": string literals, so the Status can point at them.
const char* camera_field(const char* field, int32_t cam) {
  static constexpr const char* kFields[] = {"frame.pixels", "frame.width", "frame.height", "frame.stride"};
  static constexpr const char* kNamed[8][4] = {
      {"frame[0].pixels", "frame[0].width", "frame[0].height", "frame[0].stride"},
      {"frame[1].pixels", "frame[1].width", "frame[1].height", "frame[1].stride"},
      {"frame[2].pixels", "frame[2].width", "frame[2].height", "frame[2].stride"},
      {"frame[3].pixels", "frame[3].width", "frame[3].height", "frame[3].stride"},
      {"frame[4].pixels", "frame[4].width", "frame[4].height", "frame[4].stride"},
      {"frame[5].pixels", "frame[5].width", "frame[5].height", "frame[5].stride"},
      {"frame[6].pixels", "frame[6].width", "frame[6].height", "frame[6].stride"},
      {"frame[7].pixels", "frame[7].width", "frame[7].height", "frame[7].stride"},
  };
  if (cam < 0 || cam >= 8) return field;
  for (int i = 0; i < 4; ++i)
    if (field == kFields[i] || std::strcmp(field, kFields[i]) == 0) return kNamed[cam][i];
  return field;
}

Status check_frame(const FrameView& frame, uint8_t threshold) {
  if (frame.pixels == nullptr) return make_status(StatusCode::kInvalidArgument, "frame.pixels");
  if (threshold < 1) return make_status(StatusCode::kBelowMinimum, "threshold", threshold, 1);
  if (frame.width < 1) return make_status(StatusCode::kBelowMinimum, "frame.width", frame.width, 1);
  if (frame.height < 1) return make_status(StatusCode::kBelowMinimum, "frame.height", frame.height, 1);
  if (frame.width > kMaxFrameWidth)
    return make_status(StatusCode::kFrameTooLarge, "frame.width", frame.width, kMaxFrameWidth);
  if (frame.height > kMaxFrameHeight)
    return make_status(StatusCode::kFrameTooLarge, "frame.height", frame.height, kMaxFrameHeight);
  if (frame.stride < frame.width)
    return make_status(StatusCode::kBelowMinimum, "frame.stride", frame.stride, frame.width);
  return ok_status();
}

// The box of the dense person pixels: those with at least kDenseNeighbours person pixels in their
// 3×3 neighbourhood (themselves included; outside the frame is background, so a speck on the edge
// is no denser than one inside). One pass, each row's 3-wide counts in a ring. x1 < 0 when no
// pixel is dense.
constexpr uint8_t kDenseNeighbours = 6;
PixelBox dense_box(const FrameView& frame, uint8_t threshold) {
  const int32_t w = frame.width, h = frame.height;
  uint8_t ring[3][kMaxFrameWidth];
  uint8_t column_any[kMaxFrameWidth];
  std::memset(column_any, 0, static_cast<size_t>(w));
  const auto row_counts = [&](int32_t y, uint8_t* out) {
    const uint8_t* row = frame.pixels + static_cast<int64_t>(y) * frame.stride;
    out[0] = static_cast<uint8_t>((row[0] >= threshold) + (w > 1 && row[1] >= threshold));
    for (int32_t x = 1; x + 1 < w; ++x)
      out[x] = static_cast<uint8_t>((row[x - 1] >= threshold) + (row[x] >= threshold) + (row[x + 1] >= threshold));
    if (w > 1) out[w - 1] = static_cast<uint8_t>((row[w - 2] >= threshold) + (row[w - 1] >= threshold));
  };

  PixelBox box{w, h, -1, -1};
  static constexpr uint8_t outside[kMaxFrameWidth] = {};  // the rows above and below the frame
  row_counts(0, ring[0]);
  for (int32_t y = 0; y < h; ++y) {
    if (y + 1 < h) row_counts(y + 1, ring[(y + 1) % 3]);
    const uint8_t* up = y > 0 ? ring[(y - 1) % 3] : outside;
    const uint8_t* mid = ring[y % 3];
    const uint8_t* down = y + 1 < h ? ring[(y + 1) % 3] : outside;
    uint8_t any = 0;
    for (int32_t x = 0; x < w; ++x) {
      const uint8_t dense = static_cast<uint8_t>(up[x] + mid[x] + down[x] >= kDenseNeighbours);
      column_any[x] |= dense;
      any |= dense;
    }
    if (!any) continue;
    if (box.y0 > y) box.y0 = y;
    box.y1 = y;
  }
  if (box.y1 < 0) return box;
  for (int32_t x = 0; x < w; ++x)
    if (column_any[x]) { box.x0 = x; break; }
  for (int32_t x = w - 1; x >= 0; --x)
    if (column_any[x]) { box.x1 = x; break; }
  return box;
}

}  // namespace

const char* mask_cleanup_name(uint32_t value) {
  switch (value) {
    case static_cast<uint32_t>(MaskCleanup::kNone): return "none";
    case static_cast<uint32_t>(MaskCleanup::kDenseBox): return "dense-box";
    default: return "unknown";
  }
}

Status name_camera(Status st, int32_t cam) {
  if (st.code == StatusCode::kEmptySilhouette || st.code == StatusCode::kFullSilhouette) st.value = cam;
  else st.field = camera_field(st.field, cam);
  return st;
}

Status preprocess_tile(const FrameView& frame, uint8_t threshold, uint8_t* tile_out, PixelBox* box_out,
                       const PixelBox* fixed_crop, MaskCleanup cleanup) {
  if (tile_out == nullptr) return make_status(StatusCode::kInvalidArgument, "tile_out");
  const Status checked = check_frame(frame, threshold);
  if (!checked.ok()) return checked;
  if (!known_mask_cleanup(static_cast<uint32_t>(cleanup)))
    return make_status(StatusCode::kBadValue, "mask_cleanup", static_cast<int64_t>(cleanup),
                       static_cast<int64_t>(MaskCleanup::kDenseBox));

  const int32_t w = frame.width;
  const int32_t h = frame.height;
  PixelBox box{w, h, -1, -1};
  if (fixed_crop != nullptr) {
    box = *fixed_crop;
    if (box.x0 < 0) return make_status(StatusCode::kBadValue, "crop.x0", box.x0, 0);
    if (box.y0 < 0) return make_status(StatusCode::kBadValue, "crop.y0", box.y0, 0);
    if (box.x1 < box.x0 || box.x1 >= w) return make_status(StatusCode::kBadValue, "crop.x1", box.x1, w - 1);
    if (box.y1 < box.y0 || box.y1 >= h) return make_status(StatusCode::kBadValue, "crop.y1", box.y1, h - 1);
  } else if (cleanup == MaskCleanup::kDenseBox) {
    box = dense_box(frame, threshold);
    if (box.y1 < 0) return make_status(StatusCode::kEmptySilhouette, "silhouette", 0);
    if (box.x0 == 0 && box.y0 == 0 && box.x1 == w - 1 && box.y1 == h - 1)
      return make_status(StatusCode::kFullSilhouette, "silhouette", 0);
  } else {
    // One pass over every pixel: per-row and per-column maxima, both plain loops the compiler
    // vectorises (this pass reads the whole frame; the rest touches only the box).
    uint8_t column_max[kMaxFrameWidth];
    std::memset(column_max, 0, sizeof(column_max));
    for (int32_t y = 0; y < h; ++y) {
      const uint8_t* row = frame.pixels + static_cast<int64_t>(y) * frame.stride;
      uint8_t rmax = 0;
      for (int32_t x = 0; x < w; ++x) {
        const uint8_t v = row[x];
        rmax = v > rmax ? v : rmax;
        column_max[x] = v > column_max[x] ? v : column_max[x];
      }
      if (rmax < threshold) continue;
      if (box.y0 > y) box.y0 = y;
      box.y1 = y;
    }
    if (box.y1 >= 0) {
      for (int32_t x = 0; x < w; ++x)
        if (column_max[x] >= threshold) { box.x0 = x; break; }
      for (int32_t x = w - 1; x >= 0; --x)
        if (column_max[x] >= threshold) { box.x1 = x; break; }
    }
    if (box.y1 < 0) return make_status(StatusCode::kEmptySilhouette, "silhouette", 0);
    if (box.x0 == 0 && box.y0 == 0 && box.x1 == w - 1 && box.y1 == h - 1)
      return make_status(StatusCode::kFullSilhouette, "silhouette", 0);
  }
  if (box_out != nullptr) *box_out = box;

  const int32_t bw = box.x1 - box.x0 + 1;
  const int32_t bh = box.y1 - box.y0 + 1;
  Span col_spans[S];
  Span row_spans[S];
  make_spans(bw, col_spans);
  make_spans(bh, row_spans);
  const int64_t cell_area = static_cast<int64_t>(bw) * bh;
  // Per output row: first sum its source rows down each column with their overlaps (a vectorised
  // multiply-add across the box), then each output cell across its columns. A column's sum is at
  // most bh, a cell's at most bw·bh, kept in int64.
  int32_t column_acc[kMaxFrameWidth];
  bool any_person = false;
  int32_t ones = 0;
  const uint8_t* box_origin = frame.pixels + static_cast<int64_t>(box.y0) * frame.stride + box.x0;
  for (int32_t r = 0; r < S; ++r) {
    const Span& rs = row_spans[r];
    for (int32_t y = rs.first; y <= rs.last; ++y) {
      const int32_t weight = y == rs.first ? rs.first_weight : y == rs.last ? rs.last_weight : S;
      const uint8_t* row = box_origin + static_cast<int64_t>(y) * frame.stride;
      if (y == rs.first) {
        for (int32_t x = 0; x < bw; ++x) column_acc[x] = row[x] >= threshold ? weight : 0;
      } else {
        for (int32_t x = 0; x < bw; ++x) column_acc[x] += row[x] >= threshold ? weight : 0;
      }
    }
    uint8_t* out = tile_out + r * S;
    for (int32_t c = 0; c < S; ++c) {
      const Span& cs = col_spans[c];
      int64_t sum = static_cast<int64_t>(cs.first_weight) * column_acc[cs.first];
      if (cs.last != cs.first) {
        int64_t interior = 0;
        for (int32_t x = cs.first + 1; x < cs.last; ++x) interior += column_acc[x];
        sum += static_cast<int64_t>(cs.last_weight) * column_acc[cs.last] + S * interior;
      }
      out[c] = 2 * sum >= cell_area ? 1 : 0;
      any_person |= sum > 0;
      ones += out[c];
    }
  }
  if (fixed_crop != nullptr) {
    // The silhouette's own box cannot be empty or all ones; a fixed crop can (the person left the
    // capture volume, or the camera is covered).
    if (!any_person) return make_status(StatusCode::kEmptySilhouette, "silhouette", 0);
    if (ones == kTileBits) return make_status(StatusCode::kFullSilhouette, "silhouette", 0);
  }
  return ok_status();
}

void pack_tiles(const uint8_t* const* tiles, int32_t m, uint64_t* packed_out, const uint16_t* bit_order) {
  const int32_t words = words_per_image(m);
  for (int32_t i = 0; i < words; ++i) packed_out[i] = 0;
  int64_t bit = 0;
  for (int32_t r = 0; r < S; ++r)
    for (int32_t cam = 0; cam < m; ++cam) {
      const uint8_t* src = tiles[cam] + r * S;
      if (bit_order == nullptr) {
        for (int32_t c = 0; c < S; ++c, ++bit)
          packed_out[bit >> 6] |= static_cast<uint64_t>(src[c] & 1u) << (bit & 63);
      } else {
        for (int32_t c = 0; c < S; ++c, ++bit) {
          const uint32_t at = bit_order[bit];
          packed_out[at >> 6] |= static_cast<uint64_t>(src[c] & 1u) << (at & 63);
        }
      }
    }
}

Status preprocess_frames(const FrameView* frames, int32_t m, uint8_t threshold, uint64_t* packed_out,
                         const PixelBox* fixed_crops, const uint16_t* bit_order, MaskCleanup cleanup) {
  if (frames == nullptr) return make_status(StatusCode::kInvalidArgument, "frames");
  if (packed_out == nullptr) return make_status(StatusCode::kInvalidArgument, "packed_out");
  if (m < 1) return make_status(StatusCode::kBelowMinimum, "m", m, 1);
  if (m > kMaxCameras) return make_status(StatusCode::kAboveCapacity, "m", m, kMaxCameras);
  uint8_t tiles[kMaxCameras][kTileBits];
  const uint8_t* tile_ptrs[kMaxCameras];
  for (int32_t cam = 0; cam < m; ++cam) {
    const Status st = preprocess_tile(frames[cam], threshold, tiles[cam], nullptr,
                                      fixed_crops != nullptr ? &fixed_crops[cam] : nullptr, cleanup);
    if (!st.ok()) return name_camera(st, cam);
    tile_ptrs[cam] = tiles[cam];
  }
  pack_tiles(tile_ptrs, m, packed_out, bit_order);
  return ok_status();
}

}  // namespace mocap
