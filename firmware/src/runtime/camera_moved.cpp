#include "mocap/runtime/camera_moved.h"

#include <algorithm>
#include <cmath>

namespace mocap {

bool CameraMovedWatch::configure(int32_t camera_count, const CameraMovedConfig& config) {
  if (camera_count < 1 || camera_count > kMaxCameras || config.window < 1 ||
      config.window > CameraMovedConfig::kMaxWindow || !(config.others_level > 0.0f) ||
      !(config.moved_level > config.others_level) || !std::isfinite(config.moved_level))
    return false;
  *this = CameraMovedWatch{};
  config_ = config;
  camera_count_ = camera_count;
  return true;
}

int32_t CameraMovedWatch::record(const float* residual) {
  const int32_t window = config_.window;
  for (int32_t c = 0; c < camera_count_; ++c)
    ring_[c][next_] = std::isfinite(residual[c]) ? residual[c] : 0.0f;
  next_ = (next_ + 1) % window;
  if (filled_ < window) ++filled_;
  float scratch[CameraMovedConfig::kMaxWindow];
  for (int32_t c = 0; c < camera_count_; ++c) {
    std::copy(ring_[c], ring_[c] + filled_, scratch);
    float* middle = scratch + filled_ / 2;
    std::nth_element(scratch, middle, scratch + filled_);
    median_[c] = *middle;
  }
  if (filled_ < window) return -1;
  int32_t started = -1;
  for (int32_t c = 0; c < camera_count_; ++c) {
    if (moved_[c]) {
      moved_[c] = median_[c] >= config_.others_level;
      continue;
    }
    if (median_[c] <= config_.moved_level) continue;
    bool others_low = true;
    for (int32_t o = 0; o < camera_count_; ++o)
      if (o != c && median_[o] >= config_.others_level) others_low = false;
    if (!others_low) continue;
    moved_[c] = true;
    if (started < 0) started = c;
  }
  return started;
}

}  // namespace mocap
