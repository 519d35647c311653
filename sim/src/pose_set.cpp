#include <mocap/sim/pose_set.h>

#include "pose_set_kinds.h"

#include <mocap/sim/error.h>

#include <algorithm>
#include <cstdlib>
#include <iterator>

namespace mocap::sim {
namespace {

constexpr int32_t k_max_set_size = 10'000'000;

}  // namespace

bool parse_unsigned(const std::string& s, uint64_t& out) {
  if (s.empty() || s.size() > 19) return false;
  out = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    out = out * 10 + static_cast<uint64_t>(c - '0');
  }
  return true;
}

SizeAndSeed parse_size_and_seed(const std::string& spec, const std::string& rest) {
  const size_t colon = rest.find(':');
  const std::string n_text = rest.substr(0, colon);
  uint64_t n = 0;
  if (!parse_unsigned(n_text, n) || n == 0 || n > static_cast<uint64_t>(k_max_set_size)) {
    throw Error("spec '" + spec + "': N must be an integer in 1.." + std::to_string(k_max_set_size) + ", got '" + n_text + "'");
  }
  SizeAndSeed out;
  out.count = static_cast<int32_t>(n);
  if (colon != std::string::npos) {
    const std::string seed_text = rest.substr(colon + 1);
    if (!parse_unsigned(seed_text, out.seed)) {
      throw Error("spec '" + spec + "': seed must be a non-negative integer, got '" + seed_text + "'");
    }
  }
  return out;
}

SizedClipSpec parse_sized_clip_spec(const std::string& spec, const std::string& rest, const std::string& kind,
                                    bool with_jitter) {
  const std::string expected = "expected " + kind + ":N:seed:" + (with_jitter ? "JITTER_DEG:" : "") + "FILE[:stride]";
  // Each field ends at a ':'; a missing one names the field that should follow.
  size_t begin = 0;
  const auto field = [&](const char* next) {
    const size_t colon = rest.find(':', begin);
    if (colon == std::string::npos) throw Error("spec '" + spec + "': " + expected + ", no " + next);
    const std::string text = rest.substr(begin, colon - begin);
    begin = colon + 1;
    return text;
  };
  const std::string n_text = field("seed");
  const std::string seed_text = field(with_jitter ? "JITTER_DEG" : "FILE");
  SizedClipSpec out;
  out.size = parse_size_and_seed(spec, n_text + ":" + seed_text);
  if (with_jitter) {
    const std::string jitter_text = field("FILE");
    char* end = nullptr;
    out.jitter_deg = std::strtod(jitter_text.c_str(), &end);
    if (jitter_text.empty() || end != jitter_text.c_str() + jitter_text.size() || !(out.jitter_deg >= 0) || out.jitter_deg > 90)
      throw Error("spec '" + spec + "': JITTER_DEG must be a number in 0..90, got '" + jitter_text + "'");
  }
  out.file = rest.substr(begin);
  return out;
}

namespace {

// Every kind, in the order the unknown-kind error lists them. A sampled kind takes "N[:seed]"
// (N may be left out where default_count > 0); a kind that reads clips parses its own fields.
struct Kind {
  const char* name;
  const char* fields;  // after the name, as the help and the errors show it
  PoseSet (*sampled)(const std::string& spec, const SizeAndSeed& size, const Body& body);
  PoseSet (*from_clips)(const std::string& spec, const std::string& rest, const Body& body);
  int32_t default_count;
};
constexpr Kind k_kinds[] = {
    {"left-arm", ":N[:seed]", left_arm_set, nullptr, 0},
    {"left-arm-motion", ":N[:seed]", left_arm_motion_set, nullptr, 0},
    {"upper-body", ":N[:seed]", upper_body_set, nullptr, 0},
    {"bvh", ":FILE[:stride]", nullptr, bvh_set, 0},
    {"bvh-upper-body", ":FILE[:stride]", nullptr, bvh_upper_body_set, 0},
    {"bvh-upper-body-mirrored", ":FILE[:stride]", nullptr, bvh_upper_body_mirrored_set, 0},
    {"upper-body-elbow", ":N:seed:FILE[:stride]", nullptr, upper_body_elbow_set, 0},
    {"upper-body-elbow-near", ":N:seed:JITTER_DEG:FILE[:stride]", nullptr, upper_body_elbow_near_set, 0},
    {"upper-body-sweep", ":N:seed:FILE[:stride]", nullptr, upper_body_sweep_set, 0},
    {"reference", "[:N[:seed]]", reference_set, nullptr, k_reference_default_frames},
};

PoseSet single_pose_set(const std::string& spec, const Body& body) {
  const size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string rest = colon == std::string::npos ? std::string() : spec.substr(colon + 1);
  for (const Kind& k : k_kinds) {
    if (kind != k.name) continue;
    if (k.from_clips != nullptr) return k.from_clips(spec, rest, body);
    if (colon == std::string::npos && k.default_count > 0) return k.sampled(spec, SizeAndSeed{k.default_count, 1}, body);
    if (colon == std::string::npos) throw Error("spec '" + spec + "': expected " + kind + k.fields);
    return k.sampled(spec, parse_size_and_seed(spec, rest), body);
  }
  throw Error("spec '" + spec + "': unknown kind '" + kind + "' (expected " + pose_set_kind_names() + ")");
}

}  // namespace

std::string pose_set_kind_names() {
  std::string names;
  for (const Kind& k : k_kinds) names += std::string(k.name) + k.fields + ", ";
  return names + "or SPEC+SPEC+...";
}

PoseSet make_pose_set(const std::string& spec, const Body& body) {
  if (spec.find('+') == std::string::npos) return single_pose_set(spec, body);
  PoseSet set;
  set.spec = spec;
  size_t begin = 0;
  for (bool first = true; begin <= spec.size(); first = false) {
    const size_t plus = std::min(spec.find('+', begin), spec.size());
    const std::string part_spec = spec.substr(begin, plus - begin);
    if (part_spec.empty()) throw Error("spec '" + spec + "': empty part between '+'");
    PoseSet part = single_pose_set(part_spec, body);
    if (first) {
      set.active_joints = part.active_joints;
      set.frame_time_s = part.frame_time_s;
      set.kept_fraction = part.kept_fraction;
    } else {
      std::vector<std::string> a = set.active_joints, b = part.active_joints;
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      if (a != b) throw Error("spec '" + spec + "': part '" + part_spec + "' moves other joints than the first part");
      if (part.frame_time_s != set.frame_time_s) set.frame_time_s = 0;
    }
    set.poses.insert(set.poses.end(), std::make_move_iterator(part.poses.begin()), std::make_move_iterator(part.poses.end()));
    begin = plus + 1;
  }
  return set;
}

}  // namespace mocap::sim
