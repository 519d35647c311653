#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include "mocap/kalman.h"

using namespace mocap;

TEST_SUITE("firmware.kalman") {
  TEST_CASE("filtering a noisy constant-velocity track reduces its error") {
    // Given a 3-component track moving at constant rates, sampled at 100 Hz with noise 0.05
    ConstantVelocityFilter filter;
    KalmanConfig cfg;
    cfg.measurement_std = 0.05f;
    cfg.acceleration_psd = 0.5f;
    REQUIRE(filter.configure(cfg, 3));
    std::mt19937_64 rng(5);
    std::normal_distribution<float> noise(0, 0.05f);
    const float rate[3] = {0.5f, -0.2f, 0.05f};
    double raw_sq = 0, filtered_sq = 0;
    int counted = 0;
    for (int i = 0; i < 400; ++i) {
      const double t_s = i * 0.01;
      float truth[3], z[3], out[3];
      for (int c = 0; c < 3; ++c) {
        truth[c] = 0.1f * c + rate[c] * static_cast<float>(t_s);
        z[c] = truth[c] + noise(rng);
      }
      // When it is filtered
      const bool reset = filter.update(z, 1000 + static_cast<uint64_t>(i), 5'000'000'000ull + i * 10'000'000ull, out);
      CHECK(reset == (i == 0));
      if (i >= 50) {  // after convergence
        for (int c = 0; c < 3; ++c) {
          raw_sq += double(z[c] - truth[c]) * (z[c] - truth[c]);
          filtered_sq += double(out[c] - truth[c]) * (out[c] - truth[c]);
        }
        ++counted;
      }
    }
    // Then its RMS error is well below the measurement noise
    const double raw_rms = std::sqrt(raw_sq / (3 * counted));
    const double filtered_rms = std::sqrt(filtered_sq / (3 * counted));
    MESSAGE("raw RMS " << raw_rms << ", filtered RMS " << filtered_rms);
    CHECK(filtered_rms < 0.5 * raw_rms);
  }

  TEST_CASE("a sequence jump, a long time gap or time going backwards restarts the track") {
    ConstantVelocityFilter filter;
    KalmanConfig cfg;
    cfg.max_gap_ns = 50'000'000;
    REQUIRE(filter.configure(cfg, 1));
    float z = 0, out = 0;
    CHECK(filter.update(&z, 1, 1'000'000'000, &out));
    z = 0.01f;
    CHECK_FALSE(filter.update(&z, 2, 1'010'000'000, &out));
    z = 5.0f;  // after a dropped trigger the new measurement is taken as is
    CHECK(filter.update(&z, 4, 1'030'000'000, &out));
    CHECK(out == 5.0f);
    CHECK_FALSE(filter.update(&z, 5, 1'040'000'000, &out));
    CHECK(filter.update(&z, 6, 1'100'000'000, &out));  // 60 ms > 50 ms
    CHECK(filter.update(&z, 7, 1'000'000'000, &out));  // backwards
    filter.reset();
    CHECK(filter.update(&z, 8, 1'010'000'000, &out));
  }

  TEST_CASE("a bad configuration is refused") {
    ConstantVelocityFilter filter;
    KalmanConfig cfg;
    CHECK_FALSE(filter.configure(cfg, 0));
    CHECK_FALSE(filter.configure(cfg, kMaxPoseDim + 1));
    cfg.measurement_std = 0;
    CHECK_FALSE(filter.configure(cfg, 3));
    cfg.measurement_std = 0.1f;
    cfg.acceleration_psd = NAN;
    CHECK_FALSE(filter.configure(cfg, 3));
  }

  TEST_CASE("at the shipped defaults a 30 Hz track with frame-to-frame noise has its second differences at least halved") {
    // Given a slowly turning component (0.5 pose units/s, a gentle acceleration) sampled at 30 Hz
    // with 0.03 units (about 2°) of independent noise per frame
    ConstantVelocityFilter filter;
    REQUIRE(filter.configure(KalmanConfig{}, 1));
    std::mt19937_64 rng(9);
    std::normal_distribution<float> noise(0, 0.03f);
    std::vector<float> raw, filtered;
    for (int i = 0; i < 300; ++i) {
      const float t_s = static_cast<float>(i) / 30.0f;
      const float z = 0.5f * t_s + 0.05f * t_s * t_s + noise(rng);
      float out = 0;
      // When every trigger is filtered
      (void)filter.update(&z, static_cast<uint64_t>(i), 1'000'000'000ull + static_cast<uint64_t>(i) * 33'333'333ull, &out);
      raw.push_back(z);
      filtered.push_back(out);
    }
    // Then the mean |second difference| (the jitter of docs/temporal.md in one dimension), after the
    // first second, is at most half the raw one
    auto jitter = [](const std::vector<float>& v) {
      double sum = 0;
      for (size_t i = 30; i + 2 < v.size(); ++i) sum += std::fabs(v[i + 2] - 2 * v[i + 1] + v[i]);
      return sum / static_cast<double>(v.size() - 32);
    };
    MESSAGE("second differences: raw " << jitter(raw) << ", filtered " << jitter(filtered));
    CHECK(jitter(filtered) < 0.5 * jitter(raw));
  }
}
