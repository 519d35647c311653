#include "mocap/offline/training_set.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <regex>
#include <thread>

#include "mocap/capacity.h"
#include "mocap/pose.h"
#include "mocap/preprocess.h"
#include "mocap/offline/progress.h"
#include "mocap/sim/error.h"
#include "mocap/sim/exr.h"
#include "mocap/sim/renderer.h"
#include "mocap/sim/skinning.h"

namespace mocap::offline {

Eigen::VectorXd pose_vector(const sim::Pose& pose, const std::vector<int32_t>& active_joints) {
  Eigen::VectorXd v(6 * static_cast<Eigen::Index>(active_joints.size()));
  for (size_t a = 0; a < active_joints.size(); ++a) {
    const Eigen::Matrix3d r = pose.local_rotation.at(static_cast<size_t>(active_joints[a])).toRotationMatrix();
    const Eigen::Index o = 6 * static_cast<Eigen::Index>(a);
    v.segment<3>(o) = r.col(0);
    v.segment<3>(o + 3) = r.col(1);
  }
  return v;
}

std::vector<Eigen::Vector3d> segment_ends_in_joint(const sim::Body& body, const std::vector<int32_t>& active_joints) {
  const std::vector<Eigen::Isometry3d> rest = sim::world_from_joint(body.skeleton, sim::rest_pose(body.skeleton));
  const auto stem = [](const std::string& name) { return name.substr(0, name.find_first_of("0123456789.")); };
  const auto first_child = [&](int32_t j) {
    for (int32_t c = 0; c < body.skeleton.joint_count(); ++c)
      if (body.skeleton.parent[static_cast<size_t>(c)] == j) return c;
    return int32_t{-1};
  };
  std::vector<Eigen::Vector3d> ends;
  for (int32_t j : active_joints) {
    const std::string own = stem(body.skeleton.names[static_cast<size_t>(j)]);
    Eigen::Vector3d end_m = body.rest_tail_m[static_cast<size_t>(j)];
    for (int32_t c = first_child(j); c >= 0; c = first_child(c)) {
      const bool active = std::find(active_joints.begin(), active_joints.end(), c) != active_joints.end();
      end_m = rest[static_cast<size_t>(c)].translation();
      if (active || stem(body.skeleton.names[static_cast<size_t>(c)]) != own) break;
      end_m = body.rest_tail_m[static_cast<size_t>(c)];  // a leaf of the same stem ends at its tail
    }
    ends.push_back(rest[static_cast<size_t>(j)].inverse() * end_m);
  }
  return ends;
}

Eigen::MatrixXd segment_end_features(const sim::Body& body, const std::vector<int32_t>& active_joints,
                                     const Eigen::MatrixXd& poses) {
  const size_t joints = active_joints.size();
  if (poses.cols() != static_cast<Eigen::Index>(6 * joints))
    throw sim::Error("segment_end_features: " + std::to_string(poses.cols()) + " pose columns for " +
                     std::to_string(joints) + " joints");
  const std::vector<Eigen::Vector3d> ends = segment_ends_in_joint(body, active_joints);
  Eigen::MatrixXd features(poses.rows(), 3 * static_cast<Eigen::Index>(joints));
  sim::Pose pose = sim::rest_pose(body.skeleton);
  for (Eigen::Index i = 0; i < poses.rows(); ++i) {
    for (size_t a = 0; a < joints; ++a) {
      float six[6], r[9];
      for (int c = 0; c < 6; ++c) six[c] = static_cast<float>(poses(i, static_cast<Eigen::Index>(6 * a) + c));
      if (!rotation_from_rot6d(six, r)) throw sim::Error("segment_end_features: degenerate rotation in pose " + std::to_string(i));
      Eigen::Matrix3d m;
      for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 3; ++col) m(row, col) = r[3 * row + col];
      pose.local_rotation[static_cast<size_t>(active_joints[a])] = Eigen::Quaterniond(m);
    }
    const std::vector<Eigen::Isometry3d> world = sim::world_from_joint(body.skeleton, pose);
    for (size_t a = 0; a < joints; ++a)
      features.row(i).segment<3>(static_cast<Eigen::Index>(3 * a)) =
          (world[static_cast<size_t>(active_joints[a])] * ends[a]).transpose();
  }
  return features;
}

namespace {

struct Box {
  int32_t x0, y0, x1, y1;  // inclusive
};

// Copies the box of `mask` out, runs `f` on the crop, writes it back.
template <class F>
void on_crop(std::vector<uint8_t>& mask, int32_t width, const Box& b, F&& f) {
  const int32_t w = b.x1 - b.x0 + 1, h = b.y1 - b.y0 + 1;
  std::vector<uint8_t> crop(static_cast<size_t>(w) * h);
  for (int32_t y = 0; y < h; ++y)
    std::copy_n(mask.begin() + (static_cast<ptrdiff_t>(b.y0 + y) * width + b.x0), w, crop.begin() + static_cast<ptrdiff_t>(y) * w);
  f(crop, w, h);
  for (int32_t y = 0; y < h; ++y)
    std::copy_n(crop.begin() + static_cast<ptrdiff_t>(y) * w, w, mask.begin() + (static_cast<ptrdiff_t>(b.y0 + y) * width + b.x0));
}

}  // namespace

void apply_silhouette_noise(const sim::NoiseSpec& noise, std::vector<uint8_t>& mask, int32_t width, int32_t height,
                            std::mt19937_64& rng) {
  Box box{width, height, -1, -1};
  for (int32_t y = 0; y < height; ++y)
    for (int32_t x = 0; x < width; ++x)
      if (mask[static_cast<size_t>(y) * width + x]) {
        box.x0 = std::min(box.x0, x);
        box.y0 = std::min(box.y0, y);
        box.x1 = std::max(box.x1, x);
        box.y1 = std::max(box.y1, y);
      }
  if (box.x1 < 0) return;  // empty: preprocessing reports it
  const int32_t grow = noise.dilate_px;
  const Box grown{std::max(0, box.x0 - grow), std::max(0, box.y0 - grow), std::min(width - 1, box.x1 + grow),
                  std::min(height - 1, box.y1 + grow)};
  on_crop(mask, width, grown, [&](std::vector<uint8_t>& crop, int32_t w, int32_t h) {
    if (noise.blob_count > 0) sim::remove_blobs(crop, w, h, noise.blob_count, noise.blob_radius_px, rng);
    if (noise.erode_px > 0) sim::erode(crop, w, h, noise.erode_px);
    if (noise.dilate_px > 0) sim::dilate(crop, w, h, noise.dilate_px);
  });
  if (noise.flip_fraction > 0)
    on_crop(mask, width, box, [&](std::vector<uint8_t>& crop, int32_t, int32_t) {
      sim::flip_pixels(crop, noise.flip_fraction, rng);
    });
}

void flip_tile_bits(uint64_t* packed, int32_t bits, double fraction, std::mt19937_64& rng) {
  std::bernoulli_distribution flip(fraction);
  for (int32_t b = 0; b < bits; ++b)
    if (flip(rng)) packed[b / 64] ^= uint64_t{1} << (b % 64);
}

TrainingSet render_training_set(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& pose_set,
                                int32_t threads, bool progress, const sim::NoiseSpec* noise, NoiseTarget flips_on,
                                const RenderSetOptions& options) {
  TrainingSet set;
  set.crops = options.crops;
  set.bit_order = options.bit_order;
  set.n = static_cast<int32_t>(pose_set.poses.size());
  set.cameras = static_cast<int32_t>(rig.cameras.size());
  if (set.n < 1) throw sim::Error("pose set '" + pose_set.spec + "' is empty");
  if (set.cameras < 1 || set.cameras > kMaxCameras)
    throw sim::error_at(rig.source_path, 0, "the rig has " + std::to_string(set.cameras) +
                                                " cameras; the firmware takes 1.." + std::to_string(kMaxCameras));
  set.words_per_image = words_per_image(set.cameras);
  if (!set.crops.empty() && set.crops.size() != rig.cameras.size())
    throw sim::Error("render_training_set: " + std::to_string(set.crops.size()) + " crops for " +
                     std::to_string(rig.cameras.size()) + " cameras");
  if (!set.bit_order.empty() && set.bit_order.size() != rig.cameras.size() * kTileBits)
    throw sim::Error("render_training_set: a bit order of " + std::to_string(set.bit_order.size()) + " bits for " +
                     std::to_string(rig.cameras.size()) + " cameras");
  if (!options.coverage_parts.empty() && set.crops.empty())
    throw sim::Error("render_training_set: part coverage needs fixed crops");
  set.parts = options.coverage_parts;
  const size_t bits = static_cast<size_t>(set.cameras) * kTileBits;
  set.part_coverage.assign(set.parts.size() * bits, 0);
  // Body part id -> part index (or -1).
  std::vector<int32_t> part_of(256, -1);
  for (size_t g = 0; g < set.parts.size(); ++g)
    for (uint8_t id : set.parts[g].body_parts) part_of[id] = static_cast<int32_t>(g);
  std::mutex coverage_mutex;
  for (const std::string& name : pose_set.active_joints)
    set.active_joints.push_back(body.skeleton.require(name, pose_set.spec));
  if (set.active_joints.empty()) throw sim::Error("pose set '" + pose_set.spec + "' has no active joint");
  set.images.assign(static_cast<size_t>(set.n) * set.words_per_image, 0);
  set.poses.resize(set.n, 6 * static_cast<Eigen::Index>(set.active_joints.size()));
  for (int32_t i = 0; i < set.n; ++i)
    set.poses.row(i) = pose_vector(pose_set.poses[static_cast<size_t>(i)], set.active_joints).transpose();
  set.pose_features = segment_end_features(body, set.active_joints, set.poses);

  const sim::PositionsFn positions = [&](int32_t frame, std::vector<Eigen::Vector3f>& out) {
    sim::skin(body, pose_set.poses[static_cast<size_t>(frame)], out);
  };
  const sim::FrameFn preprocess = [&](int32_t frame, std::vector<sim::CameraImage>& images) {
    FrameView views[kMaxCameras];
    sim::NoiseSpec frame_noise = noise ? *noise : sim::NoiseSpec{};
    if (flips_on == NoiseTarget::kTile) frame_noise.flip_fraction = 0;
    if (frame_noise.any_image_noise())
      for (int32_t c = 0; c < set.cameras; ++c) {
        std::mt19937_64 rng = sim::noise_rng(frame_noise.seed, static_cast<uint64_t>(frame), static_cast<uint64_t>(c));
        sim::CameraImage& im = images[static_cast<size_t>(c)];
        apply_silhouette_noise(frame_noise, im.mask, im.width_px, im.height_px, rng);
      }
    for (int32_t c = 0; c < set.cameras; ++c)
      views[c] = FrameView{images[static_cast<size_t>(c)].mask.data(), images[static_cast<size_t>(c)].width_px,
                           images[static_cast<size_t>(c)].height_px, images[static_cast<size_t>(c)].width_px};
    const Status status = preprocess_frames(views, set.cameras, 1,
                                            set.images.data() + static_cast<size_t>(frame) * set.words_per_image,
                                            set.crops.empty() ? nullptr : set.crops.data(),
                                            set.bit_order.empty() ? nullptr : set.bit_order.data());
    if (!status.ok()) {
      char message[160];
      throw sim::Error("pose " + std::to_string(frame) + " of '" + pose_set.spec +
                       "': preprocessing failed: " + status.format(message, sizeof message));
    }
    if (noise && flips_on == NoiseTarget::kTile && noise->flip_fraction > 0) {
      // A stream of its own (camera index m), so box noise and tile flips never share draws.
      std::mt19937_64 rng = sim::noise_rng(noise->seed, static_cast<uint64_t>(frame), static_cast<uint64_t>(set.cameras));
      flip_tile_bits(set.images.data() + static_cast<size_t>(frame) * set.words_per_image, set.cameras * kTileBits,
                     noise->flip_fraction, rng);
    }
  };
  // Which tile bits each part covers in this frame: a pixel belongs to the cell its left/top edge
  // falls in (the area resize of preprocess_tile, to the pixel).
  const sim::FrameFn coverage = [&](int32_t frame, std::vector<sim::CameraImage>& images) {
    preprocess(frame, images);
    if (set.parts.empty()) return;
    std::vector<uint8_t> hit(set.parts.size() * bits, 0);
    for (int32_t c = 0; c < set.cameras; ++c) {
      const sim::CameraImage& im = images[static_cast<size_t>(c)];
      const PixelBox& b = set.crops[static_cast<size_t>(c)];
      const int32_t bw = b.x1 - b.x0 + 1, bh = b.y1 - b.y0 + 1;
      for (int32_t y = b.y0; y <= b.y1; ++y)
        for (int32_t x = b.x0; x <= b.x1; ++x) {
          const int32_t g = part_of[im.part[static_cast<size_t>(y) * im.width_px + x]];
          if (g < 0) continue;
          const int32_t r = (y - b.y0) * kTileSide / bh, col = (x - b.x0) * kTileSide / bw;
          hit[static_cast<size_t>(g) * bits + (static_cast<size_t>(r) * set.cameras + c) * kTileSide + col] = 1;
        }
    }
    std::lock_guard<std::mutex> lock(coverage_mutex);
    for (size_t i = 0; i < hit.size(); ++i) set.part_coverage[i] += hit[i];
  };
  sim::RenderOptions render_options;
  render_options.parts = !set.parts.empty();
  sim::RenderRunOptions run;
  run.threads = threads;
  run.progress = progress;
  run.label = "render";
  set.render_s = sim::render_frames(rig, body.triangles, static_cast<uint32_t>(body.vertex_count()), body.triangle_part,
                                    render_options, set.n, positions, coverage, {}, run);
  return set;
}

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
    // The joint and every joint below it (parents come before children).
    std::vector<uint8_t> below(static_cast<size_t>(sk.joint_count()), 0);
    below[static_cast<size_t>(active_joints[a])] = 1;
    for (int32_t j = active_joints[a] + 1; j < sk.joint_count(); ++j)
      if (sk.parent[static_cast<size_t>(j)] >= 0 && below[static_cast<size_t>(sk.parent[static_cast<size_t>(j)])]) below[static_cast<size_t>(j)] = 1;
    for (int32_t j = 0; j < sk.joint_count(); ++j) {
      const uint8_t id = body.joint_part_id[static_cast<size_t>(j)];
      if (below[static_cast<size_t>(j)] && std::find(p.body_parts.begin(), p.body_parts.end(), id) == p.body_parts.end())
        p.body_parts.push_back(id);
    }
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

namespace {

// The frame count and camera count of a directory of EXR frames (exr_frame_path names), checked
// to be a full n × m grid without gaps.
std::pair<int32_t, int32_t> frame_grid(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw sim::error_at(dir, 0, "not a directory of EXR frames");
  const std::regex name(R"(frame_(\d{6})_cam(\d+)\.exr)");
  int32_t frames = 0, cameras = 0;
  int64_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string file = entry.path().filename().string();
    if (!std::regex_match(file, m, name)) continue;
    frames = std::max(frames, std::stoi(m[1].str()) + 1);
    cameras = std::max(cameras, std::stoi(m[2].str()) + 1);
    ++files;
  }
  if (ec) throw sim::error_at(dir, 0, "cannot list: " + ec.message());
  if (files == 0) throw sim::error_at(dir, 0, "no frame_NNNNNN_camC.exr files");
  if (cameras > kMaxCameras)
    throw sim::error_at(dir, 0, std::to_string(cameras) + " cameras; the firmware takes 1.." + std::to_string(kMaxCameras));
  if (files != int64_t(frames) * cameras)
    for (int32_t f = 0; f < frames; ++f)
      for (int32_t c = 0; c < cameras; ++c)
        if (!std::filesystem::exists(sim::exr_frame_path(dir, f, static_cast<size_t>(c))))
          throw sim::error_at(sim::exr_frame_path(dir, f, static_cast<size_t>(c)), 0,
                              "missing (the directory holds " + std::to_string(frames) + " frames x " +
                                  std::to_string(cameras) + " cameras)");
  return {frames, cameras};
}

// The first field in which camera `b` differs from `a`, or "" when they are the same camera.
std::string camera_difference(const sim::Camera& a, const sim::Camera& b) {
  if (a.name != b.name) return "camera_name '" + b.name + "' (frame 0: '" + a.name + "')";
  if (a.width_px != b.width_px || a.height_px != b.height_px) return "image size";
  if (!a.intrinsics.isApprox(b.intrinsics, 1e-9)) return "intrinsics";
  for (size_t i = 0; i < a.distortion.size(); ++i)
    if (a.distortion[i] != b.distortion[i]) return "distortion";
  if (!a.camera_from_world.matrix().isApprox(b.camera_from_world.matrix(), 1e-9)) return "camera_from_world";
  return "";
}

// The pose of an EXR header (pose_floats layout: root translation, then one w x y z quaternion per
// joint of `joints`) on the body's skeleton.
sim::Pose pose_from_floats(const sim::Skeleton& skeleton, const std::vector<float>& floats,
                           const std::vector<int32_t>& joints, const std::string& path) {
  if (floats.size() != 3 + 4 * joints.size())
    throw sim::error_at(path, 0, "pose: " + std::to_string(floats.size()) + " floats for " + std::to_string(joints.size()) +
                                     " joints (expected 3 + 4 per joint)");
  sim::Pose pose = sim::rest_pose(skeleton);
  pose.root_translation_m = Eigen::Vector3d(floats[0], floats[1], floats[2]);
  for (size_t j = 0; j < joints.size(); ++j) {
    Eigen::Quaterniond q(floats[3 + 4 * j], floats[4 + 4 * j], floats[5 + 4 * j], floats[6 + 4 * j]);
    if (!(std::abs(q.norm() - 1.0) < 1e-3)) throw sim::error_at(path, 0, "pose: joint " + std::to_string(j) + " quaternion is not unit");
    pose.local_rotation[static_cast<size_t>(joints[j])] = q.normalized();
  }
  return pose;
}

}  // namespace

TrainingSet load_training_set(const std::string& dir, const sim::Body& body, const sim::PoseSet* poses,
                              int32_t threads, bool progress, sim::Rig& rig_out) {
  const auto [n, m] = frame_grid(dir);
  if (poses != nullptr && static_cast<int64_t>(poses->poses.size()) != n)
    throw sim::error_at(dir, 0, std::to_string(n) + " frames, but the pose set '" + poses->spec + "' has " +
                                    std::to_string(poses->poses.size()) + " poses");
  // Frame 0 defines the rig and, without a pose set, the active joints.
  std::vector<sim::ExrFrame> first(static_cast<size_t>(m));
  rig_out = sim::Rig{};
  rig_out.source_path = dir;
  for (int32_t c = 0; c < m; ++c) {
    first[static_cast<size_t>(c)] = sim::read_exr(sim::exr_frame_path(dir, 0, static_cast<size_t>(c)));
    rig_out.cameras.push_back(first[static_cast<size_t>(c)].camera);
  }
  std::vector<std::string> joint_names = poses ? poses->active_joints : first[0].pose_joints;
  if (joint_names.empty())
    throw sim::error_at(sim::exr_frame_path(dir, 0, 0), 0, "pose_joints: none (give the poses with --poses)");
  TrainingSet set;
  set.n = n;
  set.cameras = m;
  set.words_per_image = words_per_image(m);
  for (const std::string& name : joint_names) set.active_joints.push_back(body.skeleton.require(name, dir));
  set.images.assign(static_cast<size_t>(n) * set.words_per_image, 0);
  set.poses.resize(n, 6 * static_cast<Eigen::Index>(set.active_joints.size()));
  if (poses != nullptr)
    for (int32_t i = 0; i < n; ++i)
      set.poses.row(i) = pose_vector(poses->poses[static_cast<size_t>(i)], set.active_joints).transpose();

  const auto t0 = std::chrono::steady_clock::now();
  Progress bar("read + preprocess", n, progress);
  std::atomic<int32_t> next{0};
  std::mutex error_mutex;
  std::string first_error;
  const auto worker = [&] {
    for (int32_t f = next++; f < n; f = next++) {
      try {
        FrameView views[kMaxCameras];
        std::vector<sim::ExrFrame> frames(static_cast<size_t>(m));
        for (int32_t c = 0; c < m; ++c) {
          const std::string path = sim::exr_frame_path(dir, f, static_cast<size_t>(c));
          sim::ExrFrame& frame = frames[static_cast<size_t>(c)];
          frame = sim::read_exr(path);
          const std::string diff = camera_difference(rig_out.cameras[static_cast<size_t>(c)], frame.camera);
          if (!diff.empty()) throw sim::error_at(path, 0, diff + " differs from frame 0's camera " + std::to_string(c));
          views[c] = FrameView{frame.image.mask.data(), frame.image.width_px, frame.image.height_px, frame.image.width_px};
          if (poses == nullptr) {
            if (frame.pose_joints != joint_names)
              throw sim::error_at(path, 0, "pose_joints differ from frame 0's");
            if (c == 0)
              set.poses.row(f) = pose_vector(pose_from_floats(body.skeleton, frame.pose, set.active_joints, path),
                                             set.active_joints).transpose();
            else if (frame.pose != frames[0].pose)
              throw sim::error_at(path, 0, "pose differs from camera 0's file of the same frame");
          }
        }
        const Status status = preprocess_frames(views, m, 1, set.images.data() + static_cast<size_t>(f) * set.words_per_image);
        if (!status.ok()) {
          char message[160];
          throw sim::error_at(sim::exr_frame_path(dir, f, 0), 0, std::string("preprocessing failed: ") + status.format(message, sizeof message));
        }
        bar.advance();
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (first_error.empty()) first_error = e.what();
        next = n;  // stop the others: one error is enough
      }
    }
  };
  const int32_t count = std::max<int32_t>(1, threads > 0 ? threads : static_cast<int32_t>(std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (int32_t t = 0; t < count; ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  if (!first_error.empty()) throw sim::Error(first_error);
  bar.finish();
  set.pose_features = segment_end_features(body, set.active_joints, set.poses);
  set.render_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return set;
}

bool names_heldout_clip(const std::string& spec) {
  std::error_code ec;
  const std::filesystem::path heldout = std::filesystem::weakly_canonical(MOCAP_DATA_DIR "/bvh/heldout", ec);
  size_t begin = 0;
  while (begin <= spec.size()) {
    const size_t end = std::min(spec.find_first_of(":+", begin), spec.size());
    const std::string field = spec.substr(begin, end - begin);
    if (field.find('/') != std::string::npos || (field.size() > 4 && field.compare(field.size() - 4, 4, ".bvh") == 0)) {
      const std::filesystem::path dir = std::filesystem::weakly_canonical(std::filesystem::path(field).parent_path(), ec);
      if (dir.filename() == "heldout" || (!heldout.empty() && dir == heldout)) return true;
    }
    begin = end + 1;
  }
  return false;
}

LleProblem lle_problem(const TrainingSet& set) {
  LleProblem problem;
  problem.images = set.images.data();
  problem.n = set.n;
  problem.words_per_image = set.words_per_image;
  problem.cameras = set.cameras;
  problem.poses = set.poses;
  problem.pose_features = set.pose_features;
  return problem;
}

}  // namespace mocap::offline
