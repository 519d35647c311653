#include "mocap/offline/training_parts.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "mocap/capacity.h"
#include "mocap/sim/error.h"
#include "mocap/sim/skinning.h"

namespace mocap::offline {

void order_bits_by_part(TrainingSet& set) {
  const size_t bits = static_cast<size_t>(set.cameras) * kTileBits, words = static_cast<size_t>(set.words_per_image);
  const auto bit = [](const uint64_t* v, size_t b) { return (v[b >> 6] >> (b & 63)) & 1u; };
  if (!set.bit_order.empty()) throw sim::Error("order_bits_by_part: the set is already reordered");
  // Tile order -> new position: each part's mask bits in turn, then every bit of no part.
  std::vector<uint16_t> order(bits, 0);
  std::vector<uint8_t> placed(bits, 0);
  size_t next = 0;
  for (const TrainingPart& part : set.parts)
    for (size_t b = 0; b < bits; ++b)
      if (!placed[b] && bit(part.mask.data(), b)) {
        order[b] = static_cast<uint16_t>(next++);
        placed[b] = 1;
      }
  for (size_t b = 0; b < bits; ++b)
    if (!placed[b]) order[b] = static_cast<uint16_t>(next++);
  const auto permute = [&](uint64_t* v) {
    std::vector<uint64_t> out(words, 0);
    for (size_t b = 0; b < bits; ++b)
      if (bit(v, b)) out[order[b] >> 6] |= uint64_t{1} << (order[b] & 63);
    std::copy(out.begin(), out.end(), v);
  };
  for (int32_t i = 0; i < set.n; ++i) permute(set.images.data() + static_cast<size_t>(i) * words);
  for (TrainingPart& part : set.parts) permute(part.mask.data());
  set.bit_order = order;
}

std::vector<PixelBox> upper_body_crops(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& pose_set,
                                       int32_t threads) {
  std::vector<uint8_t> leg(body.part_names.size(), 0);
  for (size_t p = 0; p < body.part_names.size(); ++p) {
    const std::string& name = body.part_names[p];
    leg[p] = name.rfind("thigh", 0) == 0 || name.rfind("shin", 0) == 0 || name.rfind("foot", 0) == 0;
  }
  const std::vector<uint8_t> vertex_part = body.vertex_part();
  const size_t m = rig.cameras.size();
  if (threads <= 0) threads = static_cast<int32_t>(std::max(1u, std::thread::hardware_concurrency()));
  // Per thread and camera: min x, min y, max x, max y of the projected upper-body vertices.
  std::vector<std::vector<Eigen::Vector4d>> boxes(static_cast<size_t>(threads),
      std::vector<Eigen::Vector4d>(m, Eigen::Vector4d(HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL)));
  std::vector<std::thread> workers;
  for (int32_t t = 0; t < threads; ++t)
    workers.emplace_back([&, t] {
      std::vector<Eigen::Vector3f> positions;
      for (size_t i = static_cast<size_t>(t); i < pose_set.poses.size(); i += static_cast<size_t>(threads)) {
        sim::skin(body, pose_set.poses[i], positions);
        for (size_t c = 0; c < m; ++c) {
          Eigen::Vector4d& b = boxes[static_cast<size_t>(t)][c];
          for (size_t v = 0; v < positions.size(); ++v) {
            if (leg[vertex_part[v]]) continue;
            Eigen::Vector2d px;
            if (!rig.cameras[c].project(positions[v].cast<double>(), px)) continue;
            b = Eigen::Vector4d(std::min(b[0], px.x()), std::min(b[1], px.y()), std::max(b[2], px.x()), std::max(b[3], px.y()));
          }
        }
      }
    });
  for (std::thread& w : workers) w.join();
  std::vector<PixelBox> crops(m);
  for (size_t c = 0; c < m; ++c) {
    Eigen::Vector4d b = boxes[0][c];
    for (int32_t t = 1; t < threads; ++t) {
      const Eigen::Vector4d& o = boxes[static_cast<size_t>(t)][c];
      b = Eigen::Vector4d(std::min(b[0], o[0]), std::min(b[1], o[1]), std::max(b[2], o[2]), std::max(b[3], o[3]));
    }
    const sim::Camera& cam = rig.cameras[c];
    if (!(b[2] >= b[0] && b[3] >= b[1]))
      throw sim::error_at(rig.source_path, 0, "camera '" + cam.name + "' sees no upper-body vertex of '" + pose_set.spec + "'");
    const double gx = 0.05 * (b[2] - b[0]), gy = 0.05 * (b[3] - b[1]);
    const auto clamp = [](double v, int32_t hi) { return std::clamp(static_cast<int32_t>(std::floor(v)), 0, hi); };
    crops[c] = PixelBox{clamp(b[0] - gx, cam.width_px - 1), clamp(b[1] - gy, cam.height_px - 1),
                        clamp(b[2] + gx, cam.width_px - 1), clamp(b[3] + gy, cam.height_px - 1)};
    if (crops[c].x1 <= crops[c].x0 || crops[c].y1 <= crops[c].y0)
      throw sim::error_at(rig.source_path, 0, "camera '" + cam.name + "': the upper body is outside the image");
  }
  return crops;
}

std::vector<uint8_t> body_parts_below(const sim::Body& body, int32_t joint) {
  const sim::Skeleton& sk = body.skeleton;
  std::vector<uint8_t> below(static_cast<size_t>(sk.joint_count()), 0), ids;
  below[static_cast<size_t>(joint)] = 1;
  for (int32_t j = joint + 1; j < sk.joint_count(); ++j)  // parents come before children
    if (sk.parent[static_cast<size_t>(j)] >= 0 && below[static_cast<size_t>(sk.parent[static_cast<size_t>(j)])])
      below[static_cast<size_t>(j)] = 1;
  for (int32_t j = 0; j < sk.joint_count(); ++j) {
    const uint8_t id = body.joint_part_id[static_cast<size_t>(j)];
    if (below[static_cast<size_t>(j)] && std::find(ids.begin(), ids.end(), id) == ids.end()) ids.push_back(id);
  }
  return ids;
}

std::vector<TrainingPart> side_parts(const sim::Body& body, const std::vector<int32_t>& active_joints) {
  const sim::Skeleton& sk = body.skeleton;
  const auto side_of = [&](int32_t j) {
    const std::string& name = sk.names[static_cast<size_t>(j)];
    if (name.size() >= 2 && name.compare(name.size() - 2, 2, ".L") == 0) return 0;
    if (name.size() >= 2 && name.compare(name.size() - 2, 2, ".R") == 0) return 1;
    return -1;
  };
  std::vector<TrainingPart> parts;
  int32_t part_side[2] = {-1, -1};
  for (size_t a = 0; a < active_joints.size(); ++a) {
    const int32_t side = side_of(active_joints[a]);
    if (side < 0) continue;
    if (part_side[side] < 0) {
      part_side[side] = static_cast<int32_t>(parts.size());
      TrainingPart p;
      p.first_joint = static_cast<int32_t>(a);
      parts.push_back(p);
    }
    TrainingPart& p = parts[static_cast<size_t>(part_side[side])];
    if (p.first_joint + p.joint_count != static_cast<int32_t>(a))
      throw sim::Error("--parts sides: the active joints of side " + std::string(side == 0 ? ".L" : ".R") +
                       " are not consecutive in the pose vector (joint '" + sk.names[static_cast<size_t>(active_joints[a])] + "')");
    ++p.joint_count;
    for (const uint8_t id : body_parts_below(body, active_joints[a]))
      if (std::find(p.body_parts.begin(), p.body_parts.end(), id) == p.body_parts.end()) p.body_parts.push_back(id);
  }
  if (parts.size() < 2) return {};
  return parts;
}

void part_masks_from_coverage(TrainingSet& set, double min_share) {
  const size_t bits = static_cast<size_t>(set.cameras) * kTileBits;
  if (set.part_coverage.size() != set.parts.size() * bits)
    throw sim::Error("part_masks_from_coverage: the set was rendered without part coverage");
  for (size_t g = 0; g < set.parts.size(); ++g) {
    TrainingPart& part = set.parts[g];
    part.mask.assign(static_cast<size_t>(set.words_per_image), 0);
    int64_t count = 0;
    for (size_t b = 0; b < bits; ++b) {
      const uint32_t own = set.part_coverage[g * bits + b];
      bool dominant = static_cast<double>(own) >= min_share * set.n && own > 0;
      // Each bit to one part only (a tie to the first), so that ordering by part makes every mask one run.
      for (size_t o = 0; o < set.parts.size() && dominant; ++o) {
        const uint32_t other = set.part_coverage[o * bits + b];
        if (o != g && (other > own || (other == own && o < g))) dominant = false;
      }
      if (!dominant) continue;
      part.mask[b / 64] |= uint64_t{1} << (b % 64);
      ++count;
    }
    if (count == 0) throw sim::Error("part " + std::to_string(g) + ": no tile bit shows it in the training set");
  }
}

}  // namespace mocap::offline
