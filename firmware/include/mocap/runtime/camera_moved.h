// mocapd's "camera moved" warning: per camera, a running median of its residual over the last
// poses (Estimate::camera_residual, about 1 on a camera that agrees with its training), and an
// episode when one camera's median rises far above its training level while the other cameras'
// stay low, as when a camera is bumped. Fixed-size state, no allocation.
#pragma once
#include <cstdint>

#include "mocap/capacity.h"

namespace mocap {

/// The defaults were chosen on clean and bumped renders of the shipped protocol A and B models:
/// no warning on clean motions, a turn of 0.5° seen within half a window on protocol B.
struct CameraMovedConfig {
  static constexpr int32_t kMaxWindow = 256;
  int32_t window = 60;        ///< poses in each camera's running median (2 s at 30 Hz), 1..kMaxWindow
  float moved_level = 3.0f;   ///< an episode starts when one camera's median rises above this ...
  float others_level = 1.6f;  ///< ... while every other camera's stays below this; it ends when the
                              ///< camera's median is back below others_level
};

class CameraMovedWatch {
 public:
  /// Start-up: `camera_count` in 1..kMaxCameras. False when the config is out of range.
  [[nodiscard]] bool configure(int32_t camera_count, const CameraMovedConfig& config);
  /// One pose's residuals (camera_count of them). Returns the camera whose episode starts with
  /// this pose, or -1. No camera is judged before the window has filled.
  int32_t record(const float* residual);
  /// Camera `camera`'s running median (0 before its first value).
  [[nodiscard]] float median(int32_t camera) const { return median_[camera]; }
  /// Whether camera `camera` is in an episode.
  [[nodiscard]] bool moved(int32_t camera) const { return moved_[camera]; }
  [[nodiscard]] const CameraMovedConfig& config() const { return config_; }

 private:
  CameraMovedConfig config_;
  int32_t camera_count_ = 0;
  int32_t filled_ = 0;  ///< values in each ring, up to the window
  int32_t next_ = 0;    ///< the ring slot the next value goes to
  float ring_[kMaxCameras][CameraMovedConfig::kMaxWindow] = {};
  float median_[kMaxCameras] = {};
  bool moved_[kMaxCameras] = {};
};

}  // namespace mocap
