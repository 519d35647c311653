// V4L2 cameras (`mocapd --camera v4l2:DEV0,DEV1,...`, one device per camera, DESIGN §7): mmap
// streaming with the buffers set up at start-up, GREY or YUYV reduced to luminance, and a
// background model — the mean of the first frames captured at start-up, with the scene empty —
// so that real grey frames become silhouettes: a pixel is person (255) where its luminance
// differs from the background by more than a threshold, else 0.
//
// Each frame keeps the driver's sequence number and timestamp (CLOCK_MONOTONIC for
// V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC; the arrival time otherwise), so the sync matches it to its
// trigger by sequence and time window. A camera that delivers nothing for the stall timeout, or
// a device that goes away, ends next_frames() with kError and a message naming the camera: the
// daemon stops with it counted (source_errors), never with a stale frame.
//
// Tested on the host with synthetic frames (the conversions and the background model, below);
// the device path has not run against a driver here (vivid is not in the HIL guest yet).
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "mocap/runtime/camera.h"

namespace mocap {

/// Luminance of a GREY (8-bit) image with `stride` bytes per row into a packed width×height buffer.
void luminance_from_grey(const uint8_t* src, int32_t width, int32_t height, int32_t stride, uint8_t* dst);
/// Luminance of a YUYV 4:2:2 image (Y0 U Y1 V per two pixels; width even) into width×height.
void luminance_from_yuyv(const uint8_t* src, int32_t width, int32_t height, int32_t stride, uint8_t* dst);

/// The background of one camera: the per-pixel mean of the frames added at start-up.
class BackgroundModel {
 public:
  /// Start-up: allocates the sums and the background for width×height pixels.
  void reset(int32_t width, int32_t height);
  void add(const uint8_t* luminance);
  /// Ends learning: background = rounded mean. False when no frame was added.
  [[nodiscard]] bool finish();
  /// mask[i] = 255 where |luminance[i] − background[i]| > threshold, else 0. Never allocates.
  void segment(const uint8_t* luminance, uint8_t threshold, uint8_t* mask) const;
  [[nodiscard]] const uint8_t* background() const { return background_.get(); }
  [[nodiscard]] int32_t frames() const { return frames_; }

 private:
  int32_t pixels_ = 0;
  int32_t frames_ = 0;
  std::unique_ptr<uint32_t[]> sum_;
  std::unique_ptr<uint8_t[]> background_;
};

struct V4l2Config {
  int32_t width = 0, height = 0;   ///< required frame size (the blob's rig camera)
  int32_t buffers = 4;             ///< mmap buffers per device
  int32_t background_frames = 10;  ///< frames averaged into the background at start-up
  uint8_t threshold = 30;          ///< luminance difference that makes a pixel person
  int32_t stall_timeout_ms = 1000; ///< no frame for this long = the camera stopped
};

class V4l2CameraSource final : public CameraSource {
 public:
  /// `devices`: one path per camera (1..kMaxCameras).
  V4l2CameraSource(const std::string* devices, int32_t count, const V4l2Config& config);
  ~V4l2CameraSource() override;
  V4l2CameraSource(const V4l2CameraSource&) = delete;
  V4l2CameraSource& operator=(const V4l2CameraSource&) = delete;
  /// Start-up: opens, negotiates GREY (else YUYV) at the configured size, maps the buffers,
  /// starts streaming and learns the background. False with error() naming the device.
  [[nodiscard]] bool open();
  [[nodiscard]] const char* name() const override { return "v4l2"; }
  [[nodiscard]] int32_t camera_count() const override { return count_; }
  [[nodiscard]] PullResult next_frames(const bool* advance, FrameSet& frames) override;
  [[nodiscard]] const char* error() const override { return error_.text; }
  [[nodiscard]] uint64_t frames_delivered() const override { return delivered_; }
  [[nodiscard]] bool frame_size(int32_t camera, int32_t& width, int32_t& height) const override;

 private:
  struct Device;
  /// Dequeues camera c's next buffer into its luminance buffer and re-queues it.
  PullResult capture(int32_t c, uint64_t& sequence, uint64_t& timestamp_ns);

  int32_t count_ = 0;
  V4l2Config config_;
  std::unique_ptr<Device[]> devices_;
  ErrorLine error_;
  uint64_t delivered_ = 0;
};

}  // namespace mocap
