// The runtime's counters (DESIGN §7): what happened to every frame and every trigger, and a
// fixed-size latency histogram. Plain data, no allocation; printed as one JSON line at shutdown.
#pragma once
#include <cstddef>
#include <cstdint>

#include "mocap/capacity.h"

namespace mocap {

/// Trigger → pose latency histogram in microseconds. 1 µs bins below kLinearLimitUs (the
/// range the estimator is meant to live in), then one bin per power of two up to ~35 minutes,
/// so a percentile below the linear limit is exact to 1 µs and above it to a factor of two.
/// Never allocates; record() never fails (values beyond the last bin land in it).
class LatencyHistogram {
 public:
  static constexpr uint32_t kLinearLimitUs = 4096;
  static constexpr int32_t kLogBins = 20;  ///< [2^12, 2^13), ..., [2^31, ∞) µs

  void record(uint64_t latency_us);
  /// The smallest latency L (µs, a bin's upper edge, capped at the maximum seen) such that at
  /// least `fraction` of the recorded values are ≤ L. 0 when nothing was recorded.
  [[nodiscard]] uint64_t percentile_us(double fraction) const;
  [[nodiscard]] uint64_t count() const { return count_; }
  [[nodiscard]] uint64_t max_us() const { return max_us_; }

 private:
  uint32_t linear_[kLinearLimitUs] = {};
  uint32_t log_[kLogBins] = {};
  uint64_t count_ = 0;
  uint64_t max_us_ = 0;
};

/// One camera's residuals (Estimate::camera_residual) over the poses: their mean, and a histogram
/// of 1/64-wide bins up to kLimit (values above land in the last bin) for the p95. Never allocates.
class ResidualHistogram {
 public:
  static constexpr int32_t kBinsPerUnit = 64;
  static constexpr int32_t kLimit = 64;  ///< residuals; a moved camera's stays far below
  static constexpr int32_t kBins = kBinsPerUnit * kLimit;

  void record(float residual);
  /// The smallest bin upper edge R such that at least `fraction` of the values are ≤ R (capped at
  /// the maximum seen). 0 when nothing was recorded.
  [[nodiscard]] float percentile(double fraction) const;
  [[nodiscard]] float mean() const { return count_ > 0 ? static_cast<float>(sum_ / static_cast<double>(count_)) : 0.0f; }
  [[nodiscard]] uint64_t count() const { return count_; }

 private:
  uint32_t bins_[kBins] = {};
  uint64_t count_ = 0;
  double sum_ = 0;
  float max_ = 0;
};

/// Every counter the daemon keeps. Drops are per trigger; a trigger is counted exactly once as
/// either a pose (`poses`) or one of the drop causes, so
///   triggers == poses + drops_missing + drops_late + drops_mismatched + drops_estimate
///               + drops_strobe.
struct RuntimeCounters {
  uint64_t frames = 0;            ///< frames delivered by the camera source (all cameras)
  uint64_t frames_stale = 0;      ///< frames older than the trigger they were read for, discarded
  uint64_t triggers = 0;          ///< triggers that fired and were handled
  uint64_t triggers_missed = 0;   ///< gaps in the trigger sequence (the runtime was too slow)
  uint64_t poses = 0;             ///< triggers that gave a pose
  uint64_t drops_missing = 0;     ///< a camera had no frame for the trigger
  uint64_t drops_late = 0;        ///< a frame outside the trigger's time window
  uint64_t drops_mismatched = 0;  ///< frames of one trigger that do not belong together
  uint64_t drops_estimate = 0;    ///< the estimator returned a non-ok status (e.g. empty silhouette)
  uint64_t drops_strobe = 0;      ///< a camera's exposure (strobe) input did not fire (strobe_gpio.h)
  uint64_t source_errors = 0;     ///< malformed/truncated input or a failing device
  uint64_t output_errors = 0;     ///< a JSON line that could not be written
  LatencyHistogram latency;       ///< trigger → pose, poses only
  int32_t camera_count = 0;       ///< cameras of the two below
  ResidualHistogram camera_residual[kMaxCameras];  ///< per camera, poses only
  uint64_t camera_moved[kMaxCameras] = {};         ///< per camera, "camera moved" episodes (camera_moved.h)
};

/// Formats the counters as one JSON object followed by '\n' into `buf` (NUL-terminated).
/// Returns the length written, or 0 if `capacity` is too small (the buffer is then untouched
/// beyond a NUL at buf[0]). kCountersLineCapacity bytes always suffice.
inline constexpr size_t kCountersLineCapacity = 1024 + kMaxCameras * 64;
size_t format_counters_json(const RuntimeCounters& counters, char* buf, size_t capacity);

}  // namespace mocap
