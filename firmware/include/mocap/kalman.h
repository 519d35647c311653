// A constant-velocity Kalman filter over the output pose vector, one independent [value, rate]
// state per component. All components share the same noise model, so they share one 2×2
// covariance and one gain: the cost is O(P) per update, the memory fixed by kMaxPoseDim.
// The caller re-projects onto rotations afterwards (a filtered 6-D vector is not a rotation).
#pragma once

#include <cstdint>

#include "mocap/capacity.h"

namespace mocap {

// The defaults were chosen for protocol B's default method (part-knn, with its continuity prior)
// on clips left out of training: three models, each trained without one CMU train clip
// (docs/protocol_b.md's folds), run over that clip at 30 Hz by mocap-tune-filter. Only the ratio
// acceleration_psd / measurement_std² (here 2500 / s³) changes the steady-state gain. Of a grid in
// steps of √2 it is the one of least mean error among those that halve every left-out clip's
// jitter (worst clip 0.48×; pooled 0.43× for +0.06°; the next step, 3500 / s³, leaves one clip
// at 0.51×). Until session 8 the criterion was the least jitter within +0.5° on the train clips'
// own unseen frames, which sit between training frames and are far easier than new motion; it
// chose the same ratio. Grid and held-out figures: docs/temporal.md.
struct KalmanConfig {
  float measurement_std = 0.02f;        ///< per component, pose units
  float acceleration_psd = 1.0f;        ///< white-acceleration spectral density, pose units² / s³
  uint64_t max_gap_ns = 100'000'000;    ///< a longer time gap (or a sequence jump) resets the filter
};

/// A track goes on from (last_sequence, last_timestamp_ns) to a trigger when it is the next one
/// and its time step is in (0, max_gap_ns]: the filter's rule, and the continuity prior's
/// (EstimatorConfig::continuity_bits).
inline bool track_continues(uint64_t last_sequence, uint64_t last_timestamp_ns, uint64_t sequence,
                            uint64_t timestamp_ns, uint64_t max_gap_ns) {
  return sequence == last_sequence + 1 && timestamp_ns > last_timestamp_ns &&
         timestamp_ns - last_timestamp_ns <= max_gap_ns;
}

class ConstantVelocityFilter {
 public:
  /// Sets the configuration and the dimension (1..kMaxPoseDim), and resets. False (nothing
  /// changed) for a bad dimension or non-positive/non-finite noise.
  [[nodiscard]] bool configure(const KalmanConfig& config, int32_t dim);
  /// Forgets the track: the next update starts a new one from its measurement.
  void reset() { has_state_ = false; }
  /// Feeds a measurement taken at `timestamp_ns` for trigger `sequence` and writes the filtered
  /// value to `out` (may alias `measurement`). Resets first when there is no track, when the
  /// sequence is not the previous one + 1, or when the time step is <= 0 or > max_gap_ns.
  /// Returns true when it reset.
  bool update(const float* measurement, uint64_t sequence, uint64_t timestamp_ns, float* out);
  int32_t dim() const { return dim_; }

 private:
  KalmanConfig config_;
  int32_t dim_ = 0;
  bool has_state_ = false;
  uint64_t last_sequence_ = 0;
  uint64_t last_timestamp_ns_ = 0;
  float p00_ = 0, p01_ = 0, p11_ = 0;  ///< shared covariance of [value, rate]
  float value_[kMaxPoseDim] = {};
  float rate_[kMaxPoseDim] = {};      ///< pose units per second
};

}  // namespace mocap
