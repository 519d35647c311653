#include <mocap/sim/body_shape.h>

#include <mocap/sim/error.h>
#include <mocap/sim/key_numbers.h>
#include <mocap/sim/skeleton.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <utility>

namespace mocap::sim {
namespace {

enum class Segment { kTorso, kHead, kShoulder, kArm, kHand, kLeg, kFoot };

// A joint's segment is that of its nearest ancestor (itself included) in this table.
struct SegmentAnchor {
  const char* joint;
  Segment segment;
};
constexpr SegmentAnchor k_segment_anchors[] = {
    {"root", Segment::kTorso},          {"neck01", Segment::kHead},
    {"clavicle.L", Segment::kShoulder}, {"clavicle.R", Segment::kShoulder},
    {"upperarm01.L", Segment::kArm},    {"upperarm01.R", Segment::kArm},
    {"wrist.L", Segment::kHand},        {"wrist.R", Segment::kHand},
    {"upperleg01.L", Segment::kLeg},    {"upperleg01.R", Segment::kLeg},
    {"foot.L", Segment::kFoot},         {"foot.R", Segment::kFoot},
};

constexpr const char* k_keys = "height, arms, legs, shoulders, girth";

double* field(BodyShape& shape, const std::string& key) {
  if (key == "height") return &shape.height;
  if (key == "arms") return &shape.arms;
  if (key == "legs") return &shape.legs;
  if (key == "shoulders") return &shape.shoulders;
  if (key == "girth") return &shape.girth;
  return nullptr;
}

// Sets `key` to `number`, or throws "WHERE: what" naming the key and the value as written.
void set_factor(BodyShape& shape, const std::string& where, const std::string& key, double number, const std::string& value) {
  double* f = field(shape, key);
  if (f == nullptr) throw Error(where + ": unknown key '" + key + "' (expected " + k_keys + ")");
  if (!(number >= k_body_shape_min && number <= k_body_shape_max)) {
    throw Error(where + ": '" + key + "' must be in [0.7, 1.4], found '" + value + "'");
  }
  *f = number;
}

std::string shortest(double x) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, x);
  return std::string(buffer, result.ptr);
}

BodyShape parse_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw error_at(path, 0, "cannot open body shape file");
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw error_at(path, 0, std::string("not valid JSON: ") + e.what());
  }
  if (!json.is_object()) throw error_at(path, 0, std::string("expected a JSON object with the keys ") + k_keys);
  BodyShape shape;
  for (const auto& [key, value] : json.items()) {
    if (field(shape, key) == nullptr) throw error_at(path, 0, "unknown key '" + key + "' (expected " + std::string(k_keys) + ")");
    if (!value.is_number()) throw error_at(path, 0, "'" + key + "' needs a number, found " + value.dump());
    set_factor(shape, path, key, value.get<double>(), value.dump());
  }
  return shape;
}

void check_range(const BodyShape& shape) {
  const std::string where = "body shape '" + shape.text() + "'";
  const std::pair<const char*, double> factors[] = {{"height", shape.height}, {"arms", shape.arms}, {"legs", shape.legs},
                                                    {"shoulders", shape.shoulders}, {"girth", shape.girth}};
  BodyShape checked;
  for (const auto& [key, number] : factors) set_factor(checked, where, key, number, shortest(number));
}

}  // namespace

bool BodyShape::is_default() const {
  return height == 1 && arms == 1 && legs == 1 && shoulders == 1 && girth == 1;
}

std::string BodyShape::text() const {
  return "height=" + shortest(height) + ",arms=" + shortest(arms) + ",legs=" + shortest(legs) +
         ",shoulders=" + shortest(shoulders) + ",girth=" + shortest(girth);
}

BodyShape parse_body_shape(const std::string& spec_or_path) {
  if (spec_or_path.empty()) return {};
  const bool json_name = spec_or_path.size() > 5 && spec_or_path.compare(spec_or_path.size() - 5, 5, ".json") == 0;
  if (json_name || spec_or_path.find('=') == std::string::npos) return parse_json_file(spec_or_path);
  BodyShape shape;
  for (const KeyNumber& item : parse_key_numbers(spec_or_path, "body shape")) {
    set_factor(shape, "body shape '" + spec_or_path + "'", item.key, item.number, item.value);
  }
  return shape;
}

void write_body_shape_json(const std::string& path, const BodyShape& shape) {
  const nlohmann::ordered_json json = {{"height", shape.height}, {"arms", shape.arms}, {"legs", shape.legs},
                                       {"shoulders", shape.shoulders}, {"girth", shape.girth}};
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial);
    out << json.dump(2) << "\n";
    if (!out) {
      std::remove(partial.c_str());
      throw error_at(path, 0, "cannot write the body shape file");
    }
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) {
    std::remove(partial.c_str());
    throw error_at(path, 0, "cannot rename the body shape file into place");
  }
}

double body_stature_m(const Body& body) {
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (const Eigen::Vector3f& v : body.rest_positions_m) lo = std::min(lo, v.y()), hi = std::max(hi, v.y());
  return static_cast<double>(hi) - static_cast<double>(lo);
}

Body shape_body(const Body& body, const BodyShape& shape) {
  check_range(shape);
  const Skeleton& sk = body.skeleton;
  const size_t joint_count = static_cast<size_t>(sk.joint_count());
  std::vector<Segment> segment(joint_count, Segment::kTorso);
  std::vector<bool> anchored(joint_count, false);
  for (const SegmentAnchor& anchor : k_segment_anchors) {
    const int32_t j = sk.find(anchor.joint);
    if (j >= 0) segment[static_cast<size_t>(j)] = anchor.segment, anchored[static_cast<size_t>(j)] = true;
  }
  for (size_t j = 0; j < joint_count; ++j) {
    if (!anchored[j] && sk.parent[j] >= 0) segment[j] = segment[static_cast<size_t>(sk.parent[j])];
  }

  // Every map is written as identity + a part that is exactly zero at factors of exactly 1, so the
  // shipped body comes back bit for bit.
  const double h = shape.height;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d lateral = Eigen::Vector3d(1, 0, 0).asDiagonal();
  const Eigen::Matrix3d horizontal = Eigen::Vector3d(1, 0, 1).asDiagonal();
  const std::vector<Eigen::Vector3d> heads = rest_heads_m(sk);
  // The skin's rest map of joint j about its head, minus identity, before the height: a limb bone
  // stretches along its axis and thickens across it; a hand or foot scales uniformly.
  const auto skin_change = [&](size_t j) -> Eigen::Matrix3d {
    const Eigen::Vector3d bone = body.rest_tail_m[j] - heads[j];
    const double length_factor = segment[j] == Segment::kArm || segment[j] == Segment::kHand ? shape.arms : shape.legs;
    switch (segment[j]) {
      case Segment::kTorso: return (shape.girth - 1) * horizontal;
      case Segment::kHead: return Eigen::Matrix3d::Zero();
      case Segment::kShoulder: return (shape.shoulders - 1) * lateral;
      case Segment::kHand:
      case Segment::kFoot: return (length_factor - 1) * I;
      case Segment::kArm:
      case Segment::kLeg: {
        if (!(bone.norm() > 1e-9)) return (length_factor - 1) * I;
        const Eigen::Vector3d a = bone.normalized();
        const Eigen::Matrix3d along = a * a.transpose();
        return (length_factor - 1) * along + (shape.girth - 1) * (I - along);
      }
    }
    return Eigen::Matrix3d::Zero();
  };
  // The change of joint j's rest offset from its parent, before the height: the bone it ends
  // belongs to its parent's segment; a shoulder joint's own offset is lateral like its bone.
  const auto offset_change = [&](size_t j) -> Eigen::Matrix3d {
    const Segment parent = segment[static_cast<size_t>(sk.parent[j])];
    if (segment[j] == Segment::kShoulder || parent == Segment::kShoulder) return (shape.shoulders - 1) * lateral;
    if (parent == Segment::kArm || parent == Segment::kHand) return (shape.arms - 1) * I;
    if (parent == Segment::kLeg || parent == Segment::kFoot) return (shape.legs - 1) * I;
    return Eigen::Matrix3d::Zero();
  };

  float floor_y = std::numeric_limits<float>::infinity();
  for (const Eigen::Vector3f& v : body.rest_positions_m) floor_y = std::min(floor_y, v.y());
  const Eigen::Vector3d floor_centre(0, static_cast<double>(floor_y), 0);

  Body out = body;
  Skeleton& shaped = out.skeleton;
  // Height scales about the floor centre; each offset by its segment's factor, times the height.
  shaped.rest_offset_m[0] = heads[0] + (h - 1) * (heads[0] - floor_centre);
  for (size_t j = 1; j < joint_count; ++j) {
    const Eigen::Vector3d& offset = sk.rest_offset_m[j];
    shaped.rest_offset_m[j] = offset + (h * offset_change(j) + (h - 1) * I) * offset;
  }
  std::vector<Eigen::Vector3d> moved(joint_count);
  std::vector<Eigen::Matrix3d> change(joint_count);
  {
    const std::vector<Eigen::Vector3d> new_heads = rest_heads_m(shaped);
    for (size_t j = 0; j < joint_count; ++j) {
      moved[j] = new_heads[j] - heads[j];
      change[j] = h * skin_change(j) + (h - 1) * I;
    }
  }

  std::vector<Eigen::Vector3d> vertices(body.rest_positions_m.size());
  double lowest = std::numeric_limits<double>::infinity();
  for (size_t v = 0; v < vertices.size(); ++v) {
    const Eigen::Vector3d rest = body.rest_positions_m[v].cast<double>();
    Eigen::Vector3d delta = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < 4; ++k) {
      const double w = body.skin_weights[v][k];
      if (w == 0) continue;
      const size_t j = body.skin_joints[v][k];
      delta += w * (moved[j] + change[j] * (rest - heads[j]));
    }
    vertices[v] = rest + delta;
    lowest = std::min(lowest, static_cast<double>(static_cast<float>(vertices[v].y())));
  }
  // Longer or shorter legs lift or sink the body: put its lowest point back on the floor.
  const Eigen::Vector3d lift(0, static_cast<double>(floor_y) - lowest, 0);
  shaped.rest_offset_m[0] += lift;
  for (size_t v = 0; v < vertices.size(); ++v) out.rest_positions_m[v] = (vertices[v] + lift).cast<float>();
  for (size_t j = 0; j < joint_count; ++j) {
    const Eigen::Vector3d& tail = body.rest_tail_m[j];
    out.rest_tail_m[j] = tail + (moved[j] + lift) + change[j] * (tail - heads[j]);
    // The bind matrix maps the mesh into the joint's rest frame: its head moved by moved + lift.
    out.joint_from_mesh[j].pretranslate(-(moved[j] + lift));
  }
  return out;
}

}  // namespace mocap::sim
