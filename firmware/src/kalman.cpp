#include "mocap/kalman.h"

#include <cmath>

namespace mocap {
namespace {

// Prior on the rate of a new track: ±10 pose units per second, i.e. no knowledge (a 6-D component
// spans [-1, 1]); the first few measurements determine it.
constexpr float kInitialRateVariance = 100.0f;

}  // namespace

bool ConstantVelocityFilter::configure(const KalmanConfig& config, int32_t dim) {
  if (dim < 1 || dim > kMaxPoseDim) return false;
  if (!(config.measurement_std > 0.0f) || !std::isfinite(config.measurement_std)) return false;
  if (!(config.acceleration_psd > 0.0f) || !std::isfinite(config.acceleration_psd)) return false;
  if (config.max_gap_ns == 0) return false;
  config_ = config;
  dim_ = dim;
  has_state_ = false;
  return true;
}

bool ConstantVelocityFilter::update(const float* measurement, uint64_t sequence,
                                    uint64_t timestamp_ns, float* out) {
  const float r = config_.measurement_std * config_.measurement_std;
  const bool reset =
      !has_state_ || !track_continues(last_sequence_, last_timestamp_ns_, sequence, timestamp_ns, config_.max_gap_ns);
  if (reset) {
    for (int32_t i = 0; i < dim_; ++i) {
      value_[i] = measurement[i];
      rate_[i] = 0.0f;
      out[i] = measurement[i];
    }
    p00_ = r;
    p01_ = 0.0f;
    p11_ = kInitialRateVariance;
  } else {
    const float dt = static_cast<float>(static_cast<double>(timestamp_ns - last_timestamp_ns_) * 1e-9);
    const float q = config_.acceleration_psd;
    // Predict: F = [1 dt; 0 1], Q = q·[dt³/3 dt²/2; dt²/2 dt] (white acceleration).
    const float pp00 = p00_ + dt * (2.0f * p01_ + dt * p11_) + q * dt * dt * dt / 3.0f;
    const float pp01 = p01_ + dt * p11_ + q * dt * dt / 2.0f;
    const float pp11 = p11_ + q * dt;
    // Update with H = [1 0]; the gain is the same for every component.
    const float s = pp00 + r;
    const float k0 = pp00 / s;
    const float k1 = pp01 / s;
    for (int32_t i = 0; i < dim_; ++i) {
      const float predicted = value_[i] + dt * rate_[i];
      const float innovation = measurement[i] - predicted;
      value_[i] = predicted + k0 * innovation;
      rate_[i] += k1 * innovation;
      out[i] = value_[i];
    }
    p00_ = (1.0f - k0) * pp00;
    p01_ = (1.0f - k0) * pp01;
    p11_ = pp11 - k1 * pp01;
  }
  has_state_ = true;
  last_sequence_ = sequence;
  last_timestamp_ns_ = timestamp_ns;
  return reset;
}

}  // namespace mocap
