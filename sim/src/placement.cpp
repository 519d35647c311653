#include <mocap/sim/error.h>
#include <mocap/sim/key_numbers.h>
#include <mocap/sim/placement.h>

#include <cmath>
#include <random>

namespace mocap::sim {
namespace {
constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;
}  // namespace

PlacementSpec parse_placement(const std::string& text) {
  PlacementSpec spec;
  spec.text = text;
  if (text.empty() || text == "none") return spec;
  const auto fail = [&](const std::string& what) { return Error("placement '" + text + "': " + what); };
  bool has_area = false, has_xz = false, has_seed = false;
  for (const KeyNumber& item : parse_key_numbers(text, "placement")) {
    const std::string& key = item.key;
    const std::string& value = item.value;
    const double number = item.number;
    if (key == "x") {
      spec.x_m = number, has_xz = true;
    } else if (key == "z") {
      spec.z_m = number, has_xz = true;
    } else if (key == "yaw") {
      if (!(std::abs(number) <= 180)) throw fail("'yaw' is in [-180, 180] degrees, found '" + value + "'");
      spec.yaw_deg = number;
    } else if (key == "area") {
      if (!(number >= 0 && number <= 10)) throw fail("'area' is the side of the square in metres, 0..10, found '" + value + "'");
      spec.area_m = number, has_area = true;
    } else if (key == "seed") {
      if (number < 0 || number != std::floor(number) || number > 1e15) throw fail("'seed' needs a whole number >= 0");
      spec.seed = static_cast<uint64_t>(number), has_seed = true;
    } else {
      throw fail("unknown key '" + key + "' (x, z, yaw; or area, yaw, seed)");
    }
  }
  if (has_area && has_xz) throw fail("'area' (random placement) with 'x' or 'z' (fixed placement)");
  if (has_seed && !has_area) throw fail("'seed' needs 'area' (a random placement)");
  if (has_area) {
    spec.kind = PlacementSpec::Kind::kRandom;
    if (spec.yaw_deg < 0) throw fail("'yaw' with 'area' is a range, >= 0");
    spec.yaw_range_deg = spec.yaw_deg;
    spec.yaw_deg = 0;
  } else {
    spec.kind = PlacementSpec::Kind::kFixed;
  }
  return spec;
}

void placement_of(const PlacementSpec& spec, uint64_t index, double& x_m, double& z_m, double& yaw_rad) {
  x_m = z_m = yaw_rad = 0;
  if (spec.kind == PlacementSpec::Kind::kFixed) {
    x_m = spec.x_m, z_m = spec.z_m, yaw_rad = spec.yaw_deg * kRadPerDeg;
  } else if (spec.kind == PlacementSpec::Kind::kRandom) {
    std::seed_seq sequence{static_cast<uint32_t>(spec.seed), static_cast<uint32_t>(spec.seed >> 32),
                           static_cast<uint32_t>(index), static_cast<uint32_t>(index >> 32), 0x706c6163u};
    std::mt19937_64 rng(sequence);
    std::uniform_real_distribution<double> unit(-0.5, 0.5);
    x_m = spec.area_m * unit(rng);
    z_m = spec.area_m * unit(rng);
    yaw_rad = 2.0 * spec.yaw_range_deg * kRadPerDeg * unit(rng);
  }
}

PlacementTruth placement_truth(const Body& body, const Pose& pose) {
  PlacementTruth truth;
  const Eigen::Vector3d head = body.skeleton.rest_offset_m[0] + pose.root_translation_m;
  truth.root_position_m = head;
  const Eigen::Vector3d facing = pose.local_rotation[0].normalized() * Eigen::Vector3d::UnitZ();
  truth.root_yaw_rad = std::atan2(facing.x(), facing.z());
  return truth;
}

std::vector<PlacementTruth> apply_placement(const PlacementSpec& spec, const Body& body, PoseSet& set) {
  if (body.skeleton.joint_count() < 1) throw Error("placement: the body has no skeleton");
  std::vector<PlacementTruth> truths;
  truths.reserve(set.poses.size());
  for (size_t i = 0; i < set.poses.size(); ++i) {
    Pose& pose = set.poses[i];
    if (pose.local_rotation.empty()) throw Error("placement: pose " + std::to_string(i) + " has no joints");
    double x = 0, z = 0, yaw = 0;
    placement_of(spec, i, x, z, yaw);
    // A turn about +Y through the root head keeps the head where it is: only the root rotation changes.
    const Eigen::Quaterniond turn(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()));
    pose.local_rotation[0] = (turn * pose.local_rotation[0].normalized()).normalized();
    pose.root_translation_m += Eigen::Vector3d(x, 0, z);
    PlacementTruth truth = placement_truth(body, pose);
    truth.x_m = x, truth.z_m = z, truth.yaw_rad = yaw;
    truths.push_back(truth);
  }
  return truths;
}

}  // namespace mocap::sim
