// Fuzzes preprocessing of arbitrary frames: the input chooses m, each frame's size, stride and the
// threshold, and supplies the pixels. Any input must give a Status or a tile, never a read outside
// the frames (ASan) or UB; an accepted image must have zero pad bits and 0/1 tiles, and packing
// through a bit order must move its bits, nothing else.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "mocap/preprocess.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  if (size < 2) return 0;
  const int32_t m = 1 + data[0] % kMaxCameras;
  const uint8_t threshold = data[1];
  size_t pos = 2;
  auto next16 = [&]() -> uint32_t {
    if (pos + 2 > size) return 0;
    const uint32_t v = uint32_t(data[pos]) | uint32_t(data[pos + 1]) << 8;
    pos += 2;
    return v;
  };
  FrameView frames[kMaxCameras];
  std::vector<std::unique_ptr<uint8_t[]>> storage;
  for (int32_t cam = 0; cam < m; ++cam) {
    // Sizes slightly beyond the capacity too, so the refusals are exercised.
    const int32_t width = static_cast<int32_t>(next16() % (kMaxFrameWidth + 8));
    const int32_t height = static_cast<int32_t>(next16() % (kMaxFrameHeight + 8));
    const int32_t stride = width + static_cast<int32_t>(next16() % 5);
    const size_t bytes = static_cast<size_t>(stride) * static_cast<size_t>(height);
    // Exact size: the last row ends at the buffer's end, as a caller's frame might.
    const size_t alloc = bytes == 0 ? 1 : bytes - static_cast<size_t>(stride - width);
    storage.emplace_back(new uint8_t[alloc]);
    uint8_t* pixels = storage.back().get();
    // Pixels from the remaining input, repeated: small inputs still make whole silhouettes.
    const size_t rest = size - pos;
    for (size_t i = 0; i < alloc; ++i) pixels[i] = rest > 0 ? data[pos + i % rest] : 0;
    frames[cam] = FrameView{pixels, width, height, stride};
  }
  uint64_t packed[kMaxWordsPerImage];
  const Status st = preprocess_frames(frames, m, threshold, packed);
  char msg[256];
  st.format(msg, sizeof msg);
  if (st.ok()) {
    const int32_t words = words_per_image(m);
    const int32_t spare = words * 64 - m * kTileBits;
    if (spare > 0 && (packed[words - 1] >> (64 - spare)) != 0) std::abort();
    // Through a bit order (a fixed rotation of the bits, m·S·S entries): the same bits moved,
    // each tile-order bit b set exactly when bit order[b] is, the pad bits still zero.
    static uint16_t order[kMaxCameras * kTileBits];
    const int32_t bits = m * kTileBits;
    const int32_t shift = 1 + data[1] % 97;
    for (int32_t b = 0; b < bits; ++b) order[b] = static_cast<uint16_t>((b + shift * 37) % bits);
    uint64_t moved[kMaxWordsPerImage];
    if (!preprocess_frames(frames, m, threshold, moved, nullptr, order).ok()) std::abort();
    for (int32_t b = 0; b < bits; ++b)
      if (((packed[b >> 6] >> (b & 63)) & 1u) != ((moved[order[b] >> 6] >> (order[b] & 63)) & 1u)) std::abort();
    if (spare > 0 && (moved[words - 1] >> (64 - spare)) != 0) std::abort();
  }
  uint8_t tile[kTileBits];
  PixelBox plain_box;
  const Status plain = preprocess_tile(frames[0], threshold, tile, &plain_box);
  if (plain.ok())
    for (int32_t i = 0; i < kTileBits; ++i)
      if (tile[i] > 1) std::abort();
  // The dense-box clean-up: its crop lies inside the plain silhouette box (inside the frame where
  // sparse pixels on every border made the plain box the whole frame), its tile is 0/1.
  PixelBox dense_box;
  if (preprocess_tile(frames[0], threshold, tile, &dense_box, nullptr, MaskCleanup::kDenseBox).ok()) {
    if (!plain.ok() && plain.code != StatusCode::kFullSilhouette) std::abort();
    if (!plain.ok()) plain_box = PixelBox{0, 0, frames[0].width - 1, frames[0].height - 1};
    if (dense_box.x0 < plain_box.x0 || dense_box.y0 < plain_box.y0 || dense_box.x1 > plain_box.x1 ||
        dense_box.y1 > plain_box.y1 || dense_box.x0 > dense_box.x1 || dense_box.y0 > dense_box.y1)
      std::abort();
    for (int32_t i = 0; i < kTileBits; ++i)
      if (tile[i] > 1) std::abort();
  }
  // A fixed crop from the input's last 8 bytes, up to a pixel beyond each border: inside the
  // frame it gives a tile or a silhouette status, outside a bad value, never a read outside.
  if (size >= 10) {
    const uint8_t* b = data + size - 8;
    auto coord = [&](int i, int32_t extent) {
      return static_cast<int32_t>((uint32_t(b[2 * i]) | uint32_t(b[2 * i + 1]) << 8) % uint32_t(extent + 3)) - 1;
    };
    const int32_t w = frames[0].width > 0 ? frames[0].width : 1, h = frames[0].height > 0 ? frames[0].height : 1;
    const PixelBox crop{coord(0, w), coord(1, h), coord(2, w), coord(3, h)};
    PixelBox box;
    const Status cropped = preprocess_tile(frames[0], threshold, tile, &box, &crop);
    cropped.format(msg, sizeof msg);
    if (cropped.ok()) {
      if (box.x0 != crop.x0 || box.y1 != crop.y1) std::abort();
      for (int32_t i = 0; i < kTileBits; ++i)
        if (tile[i] > 1) std::abort();
    }
  }
  return 0;
}
