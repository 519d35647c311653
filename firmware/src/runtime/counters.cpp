#include "mocap/runtime/counters.h"

#include <cinttypes>
#include <cmath>
#include <cstdio>

namespace mocap {

namespace {
// log_[j] holds [2^(12+j), 2^(13+j)) µs; the last bin is open-ended.
int32_t log_bin(uint64_t latency_us) {
  int32_t bin = 0;
  uint64_t upper = uint64_t{LatencyHistogram::kLinearLimitUs} << 1;
  while (bin < LatencyHistogram::kLogBins - 1 && latency_us >= upper) {
    ++bin;
    upper <<= 1;
  }
  return bin;
}
// The 1-based rank of the `fraction` percentile among `count` values (count > 0): the ceil keeps
// p100 at the maximum.
uint64_t percentile_rank(double fraction, uint64_t count) {
  if (!(fraction > 0.0)) fraction = 0.0;
  if (fraction > 1.0) fraction = 1.0;
  const uint64_t rank = static_cast<uint64_t>(std::ceil(fraction * static_cast<double>(count)));
  return rank == 0 ? 1 : rank;
}

}  // namespace

void LatencyHistogram::record(uint64_t latency_us) {
  if (latency_us < kLinearLimitUs) {
    ++linear_[latency_us];
  } else {
    ++log_[log_bin(latency_us)];
  }
  ++count_;
  if (latency_us > max_us_) max_us_ = latency_us;
}

uint64_t LatencyHistogram::percentile_us(double fraction) const {
  if (count_ == 0) return 0;
  const uint64_t rank = percentile_rank(fraction, count_);
  uint64_t seen = 0;
  for (uint32_t i = 0; i < kLinearLimitUs; ++i) {
    seen += linear_[i];
    if (seen >= rank) return i;
  }
  uint64_t upper = uint64_t{kLinearLimitUs} << 1;
  for (int32_t j = 0; j < kLogBins; ++j, upper <<= 1) {
    seen += log_[j];
    // The last bin is open-ended: its only honest bound is the maximum seen.
    if (seen >= rank) return j + 1 < kLogBins && upper - 1 < max_us_ ? upper - 1 : max_us_;
  }
  return max_us_;
}

void ResidualHistogram::record(float residual) {
  const float v = residual > 0.0f ? residual : 0.0f;  // NaN too
  const float bin = v * kBinsPerUnit;
  ++bins_[bin < static_cast<float>(kBins - 1) ? static_cast<int32_t>(bin) : kBins - 1];
  ++count_;
  sum_ += v;
  if (v > max_) max_ = v;
}

float ResidualHistogram::percentile(double fraction) const {
  if (count_ == 0) return 0.0f;
  const uint64_t rank = percentile_rank(fraction, count_);
  uint64_t seen = 0;
  for (int32_t i = 0; i < kBins; ++i) {
    seen += bins_[i];
    if (seen < rank) continue;
    const float upper = static_cast<float>(i + 1) / kBinsPerUnit;
    return i + 1 < kBins && upper < max_ ? upper : max_;
  }
  return max_;
}

namespace {

// Appends `,"camera_residual":{"mean":[…],"p95":[…]},"camera_moved":[…]` (nothing without
// cameras). Returns the length, or -1 when it does not fit.
int format_cameras(const RuntimeCounters& c, char* buf, size_t capacity) {
  const int32_t cameras = c.camera_count < kMaxCameras ? c.camera_count : kMaxCameras;
  size_t used = 0;
  const auto fits = [&](int n) {
    used = n < 0 || static_cast<size_t>(n) >= capacity - used ? capacity : used + static_cast<size_t>(n);
    return used < capacity;
  };
  if (cameras < 1) return 0;
  bool ok = fits(std::snprintf(buf, capacity, ",\"camera_residual\":{\"mean\":["));
  for (int32_t i = 0; i < cameras && ok; ++i)
    ok = fits(std::snprintf(buf + used, capacity - used, "%s%.3f", i > 0 ? "," : "",
                            static_cast<double>(c.camera_residual[i].mean())));
  if (ok) ok = fits(std::snprintf(buf + used, capacity - used, "],\"p95\":["));
  for (int32_t i = 0; i < cameras && ok; ++i)
    ok = fits(std::snprintf(buf + used, capacity - used, "%s%.3f", i > 0 ? "," : "",
                            static_cast<double>(c.camera_residual[i].percentile(0.95))));
  if (ok) ok = fits(std::snprintf(buf + used, capacity - used, "]},\"camera_moved\":["));
  for (int32_t i = 0; i < cameras && ok; ++i)
    ok = fits(std::snprintf(buf + used, capacity - used, "%s%" PRIu64, i > 0 ? "," : "", c.camera_moved[i]));
  if (ok) ok = fits(std::snprintf(buf + used, capacity - used, "]"));
  return ok ? static_cast<int>(used) : -1;
}

}  // namespace

size_t format_counters_json(const RuntimeCounters& c, char* buf, size_t capacity) {
  if (capacity == 0) return 0;
  char cameras[kCountersLineCapacity - 512] = "";
  const int camera_length = format_cameras(c, cameras, sizeof cameras);
  if (camera_length < 0) {
    buf[0] = '\0';
    return 0;
  }
  const int n = std::snprintf(
      buf, capacity,
      "{\"counters\":{\"frames\":%" PRIu64 ",\"frames_stale\":%" PRIu64 ",\"triggers\":%" PRIu64
      ",\"triggers_missed\":%" PRIu64 ",\"poses\":%" PRIu64 ",\"drops\":{\"missing\":%" PRIu64
      ",\"late\":%" PRIu64 ",\"mismatched\":%" PRIu64 ",\"estimate\":%" PRIu64
      ",\"strobe\":%" PRIu64 "},\"source_errors\":%" PRIu64 ",\"output_errors\":%" PRIu64
      ",\"latency_us\":{\"count\":%" PRIu64 ",\"p50\":%" PRIu64 ",\"p99\":%" PRIu64
      ",\"max\":%" PRIu64 "}%s}}\n",
      c.frames, c.frames_stale, c.triggers, c.triggers_missed, c.poses, c.drops_missing,
      c.drops_late, c.drops_mismatched, c.drops_estimate, c.drops_strobe, c.source_errors, c.output_errors,
      c.latency.count(), c.latency.percentile_us(0.50), c.latency.percentile_us(0.99),
      c.latency.max_us(), cameras);
  if (n < 0 || static_cast<size_t>(n) >= capacity) {
    buf[0] = '\0';
    return 0;
  }
  return static_cast<size_t>(n);
}

}  // namespace mocap
