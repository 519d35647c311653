#include "mocap/offline/silhouette_agreement.h"

#include <cstdio>

namespace mocap::offline {

std::vector<int32_t> spread(int32_t total, int32_t count) {
  std::vector<int32_t> out;
  if (count <= 0 || count >= total) {
    for (int32_t i = 0; i < total; ++i) out.push_back(i);
    return out;
  }
  for (int32_t i = 0; i < count; ++i) out.push_back(static_cast<int32_t>((int64_t(i) * total) / count));
  return out;
}

sim::Camera scaled_camera(const sim::Camera& camera, int32_t scale) {
  sim::Camera out = camera;
  if (scale == 1) return out;
  out.width_px = camera.width_px / scale;
  out.height_px = camera.height_px / scale;
  const double s = 1.0 / scale;
  out.intrinsics(0, 0) *= s;
  out.intrinsics(0, 1) *= s;
  out.intrinsics(1, 1) *= s;
  out.intrinsics(0, 2) = (camera.intrinsics(0, 2) + 0.5) * s - 0.5;
  out.intrinsics(1, 2) = (camera.intrinsics(1, 2) + 0.5) * s - 0.5;
  return out;
}

std::vector<uint8_t> scaled_mask(const std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t scale) {
  if (scale == 1) return mask;
  const int32_t w = width / scale, h = height / scale;
  std::vector<uint8_t> out(static_cast<size_t>(w) * static_cast<size_t>(h), 0);
  for (int32_t y = 0; y < h; ++y)
    for (int32_t x = 0; x < w; ++x) {
      int32_t set = 0;
      for (int32_t dy = 0; dy < scale; ++dy)
        for (int32_t dx = 0; dx < scale; ++dx)
          set += mask[static_cast<size_t>(y * scale + dy) * static_cast<size_t>(width) + static_cast<size_t>(x * scale + dx)] != 0;
      out[static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x)] = 2 * set >= scale * scale ? 1 : 0;
    }
  return out;
}

Agreement agreement(const sim::CameraImage& image, const std::vector<uint8_t>& captured, int64_t captured_px,
                    const std::vector<bool>* left_out) {
  int64_t rendered = 0, both = 0, skipped = 0;
  const sim::PixelBox& box = image.rendered_box;
  for (int32_t y = box.y0; y < box.y1; ++y) {
    const size_t row = static_cast<size_t>(y) * static_cast<size_t>(image.width_px);
    for (int32_t x = box.x0; x < box.x1; ++x) {
      const size_t i = row + static_cast<size_t>(x);
      const bool p = captured[i] != 0;
      if (left_out != nullptr && (*left_out)[image.part[i]]) {
        skipped += p;
        continue;
      }
      const bool r = image.mask[i] != 0;
      rendered += r;
      both += r && p;
    }
  }
  Agreement a;
  a.xor_px = rendered + captured_px - skipped - 2 * both;
  a.union_px = rendered + captured_px - skipped - both;
  return a;
}

std::string format_seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, s < 10 ? "%.1f s" : "%.0f s", s);
  return buf;
}

}  // namespace mocap::offline
