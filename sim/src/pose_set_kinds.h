// What the pose-set kinds share inside the library: the spec fields, the seeded draws, and each
// kind's builder (pose_set.h documents the kinds; pose_set.cpp parses a spec and dispatches).
#pragma once
#include <mocap/sim/body.h>
#include <mocap/sim/pose_set.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace mocap::sim {

inline constexpr double k_pi = 3.14159265358979323846;

// Uniform doubles from the raw 64-bit engine output (not std::uniform_real_distribution, whose
// algorithm the standard leaves open), so a seed gives the same set with any standard library.
class Random {
 public:
  explicit Random(uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  Eigen::Vector3d direction() {
    const double z = uniform(-1.0, 1.0);
    const double phi = uniform(0.0, 2.0 * k_pi);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    return {r * std::cos(phi), r * std::sin(phi), z};
  }

 private:
  std::mt19937_64 engine_;
};

struct SizeAndSeed {
  int32_t count = 0;
  uint64_t seed = 1;
};

// A decimal integer of 1..19 digits, no sign; false otherwise.
bool parse_unsigned(const std::string& s, uint64_t& out);
// "N[:seed]": N in 1..10 000 000, the seed 1 unless given.
SizeAndSeed parse_size_and_seed(const std::string& spec, const std::string& rest);

// "N:seed[:JITTER_DEG]:FILE[:stride]" (kind names the spec in errors; with_jitter, the field is
// there): the sets drawn around clips.
struct SizedClipSpec {
  SizeAndSeed size;
  double jitter_deg = 0;
  std::string file;  // FILE[:stride], for bvh_set
};

SizedClipSpec parse_sized_clip_spec(const std::string& spec, const std::string& rest, const std::string& kind,
                                    bool with_jitter);

// How many candidates a rejection sampler may draw for `count` poses before it gives up.
inline int64_t attempt_limit(int32_t count) { return 1000 * static_cast<int64_t>(count) + 10000; }

// Each kind's builder; `spec` names the set in errors, `rest` is the spec after "KIND:".
PoseSet left_arm_set(const std::string& spec, const SizeAndSeed& size, const Body& body);
PoseSet left_arm_motion_set(const std::string& spec, const SizeAndSeed& size, const Body& body);
PoseSet upper_body_set(const std::string& spec, const SizeAndSeed& size, const Body& body);
PoseSet upper_body_elbow_set(const std::string& spec, const std::string& rest, const Body& body);
PoseSet upper_body_elbow_near_set(const std::string& spec, const std::string& rest, const Body& body);
PoseSet upper_body_sweep_set(const std::string& spec, const std::string& rest, const Body& body);
PoseSet bvh_set(const std::string& spec, const std::string& rest, const Body& body);
PoseSet bvh_upper_body_set(const std::string& spec, const std::string& rest, const Body& body);
PoseSet bvh_upper_body_mirrored_set(const std::string& spec, const std::string& rest, const Body& body);
PoseSet reference_set(const std::string& spec, const SizeAndSeed& size, const Body& body);

}  // namespace mocap::sim
