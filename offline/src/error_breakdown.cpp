#include "mocap/offline/error_breakdown.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "mocap/knn.h"
#include "mocap/offline/report_file.h"
#include "mocap/offline/training_parts.h"
#include "mocap/pose.h"
#include "mocap/preprocess.h"
#include "mocap/sim/error.h"
#include "mocap/sim/renderer.h"
#include "mocap/sim/skinning.h"

namespace mocap::offline {
namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

// Mean geodesic (deg) between two pose vectors over joints [first, end).
double part_geodesic_deg(const float* a, const double* b, int32_t first, int32_t end) {
  double sum = 0;
  for (int32_t j = first; j < end; ++j) {
    float ra[9], rb[9], b6[6];
    for (int32_t c = 0; c < 6; ++c) b6[c] = static_cast<float>(b[6 * j + c]);
    if (!rotation_from_rot6d(a + 6 * j, ra) || !rotation_from_rot6d(b6, rb)) throw sim::Error("error breakdown: degenerate rotation");
    sum += geodesic_angle_rad(ra, rb) * kDegPerRad;
  }
  return sum / (end - first);
}

// The error a limb's estimate may have and count as what the training set allows.
double bound_deg(double oracle_deg) { return std::max(kBreakdownBoundRatio * oracle_deg, kBreakdownFloorDeg); }

}  // namespace

const char* error_cause_name(ErrorCause cause) {
  switch (cause) {
    case ErrorCause::kBound: return "bound";
    case ErrorCause::kBlend: return "blend";
    case ErrorCause::kSearch: return "search";
    case ErrorCause::kImage: return "image";
  }
  return "?";
}

std::vector<float> limb_end_outside_shares(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& poses,
                                           const std::vector<int32_t>& active_joints,
                                           const std::vector<TrainingPart>& parts, int32_t threads, bool progress) {
  const int32_t n = static_cast<int32_t>(poses.poses.size()), m = static_cast<int32_t>(rig.cameras.size());
  const size_t per_pose = parts.size() * static_cast<size_t>(m);
  std::vector<float> out(static_cast<size_t>(n) * per_pose, std::nanf(""));
  const sim::PositionsFn positions = [&](int32_t frame, std::vector<Eigen::Vector3f>& p) {
    sim::skin(body, poses.poses[static_cast<size_t>(frame)], p);
  };
  sim::RenderRunOptions run;
  run.threads = threads;
  run.progress = progress;
  for (size_t g = 0; g < parts.size(); ++g) {
    const TrainingPart& part = parts[g];
    const int32_t last = active_joints.at(static_cast<size_t>(part.first_joint + part.joint_count - 1));
    const std::vector<uint8_t> end = body_parts_below(body, last);
    std::vector<std::array<uint32_t, 3>> limb_triangles, rest_triangles;
    std::vector<uint8_t> limb_triangle_part;
    for (size_t t = 0; t < body.triangles.size(); ++t) {
      const uint8_t id = body.triangle_part[t];
      if (std::find(part.body_parts.begin(), part.body_parts.end(), id) == part.body_parts.end()) {
        rest_triangles.push_back(body.triangles[t]);
      } else {
        limb_triangles.push_back(body.triangles[t]);
        limb_triangle_part.push_back(id);
      }
    }
    // First the limb alone, with part ids: the end's pixels (frame-sized indices) per pose and
    // camera; then the body without it: how many of those pixels it leaves uncovered.
    std::vector<std::vector<uint32_t>> end_pixels(static_cast<size_t>(n) * m);
    sim::RenderOptions with_parts;
    with_parts.parts = true;
    run.label = "breakdown: part " + std::to_string(g) + " alone";
    sim::render_frames(rig, limb_triangles, static_cast<uint32_t>(body.vertex_count()), limb_triangle_part, with_parts, n,
                       positions,
                       [&](int32_t frame, std::vector<sim::CameraImage>& images) {
                         for (int32_t c = 0; c < m; ++c) {
                           const sim::CameraImage& im = images[static_cast<size_t>(c)];
                           std::vector<uint32_t>& pixels = end_pixels[static_cast<size_t>(frame) * m + c];
                           const sim::PixelBox& b = im.rendered_box;
                           for (int32_t y = b.y0; y < b.y1; ++y)
                             for (int32_t x = b.x0; x < b.x1; ++x) {
                               const uint32_t at = static_cast<uint32_t>(y) * static_cast<uint32_t>(im.width_px) + static_cast<uint32_t>(x);
                               if (im.mask[at] && std::find(end.begin(), end.end(), im.part[at]) != end.end()) pixels.push_back(at);
                             }
                         }
                       },
                       {}, run);
    run.label = "breakdown: body without part " + std::to_string(g);
    sim::render_frames(rig, rest_triangles, static_cast<uint32_t>(body.vertex_count()), {}, sim::RenderOptions{}, n,
                       positions,
                       [&](int32_t frame, std::vector<sim::CameraImage>& images) {
                         for (int32_t c = 0; c < m; ++c) {
                           const std::vector<uint32_t>& pixels = end_pixels[static_cast<size_t>(frame) * m + c];
                           if (pixels.empty()) continue;
                           const std::vector<uint8_t>& mask = images[static_cast<size_t>(c)].mask;
                           size_t outside = 0;
                           for (uint32_t at : pixels) outside += mask[at] == 0 ? 1 : 0;
                           out[static_cast<size_t>(frame) * per_pose + g * static_cast<size_t>(m) + static_cast<size_t>(c)] =
                               static_cast<float>(static_cast<double>(outside) / static_cast<double>(pixels.size()));
                         }
                       },
                       {}, run);
  }
  return out;
}

ErrorBreakdown error_breakdown(const BlobView& blob, const TrainingSet& test, const EvaluationResult& r,
                               const sim::Body& body, const sim::Rig& rig, const sim::PoseSet& poses, int32_t threads,
                               bool progress) {
  const ModelView& mv = blob.model;
  if (r.method != EvalMethod::kPartKnn || r.part_count != mv.part_count || r.part_k <= 0 || r.n_test != test.n ||
      r.part_neighbours.size() != static_cast<size_t>(test.n) * r.part_count * r.part_k)
    throw sim::Error("error breakdown: needs a part-knn evaluation of the test set");
  if (static_cast<int32_t>(poses.poses.size()) != test.n || static_cast<int32_t>(rig.cameras.size()) != test.cameras)
    throw sim::Error("error breakdown: the pose set or rig is not the test set's");
  std::vector<TrainingPart> parts = side_parts(body, test.active_joints);
  bool same = static_cast<int32_t>(parts.size()) == mv.part_count;
  for (int32_t p = 0; same && p < mv.part_count; ++p)
    same = parts[static_cast<size_t>(p)].first_joint == static_cast<int32_t>(mv.parts[p].first_joint) &&
           parts[static_cast<size_t>(p)].joint_count == static_cast<int32_t>(mv.parts[p].joint_count);
  if (!same) throw sim::Error("error breakdown: the blob's parts are not the body's sides (--parts sides)");
  const int32_t m = test.cameras, joints = r.joints, k = r.part_k;
  // Each part's mask cut per camera (packed order; a tile bit's camera is its column block).
  std::vector<uint64_t> view_masks(static_cast<size_t>(mv.part_count) * m * mv.words_per_image, 0);
  for (int32_t p = 0; p < mv.part_count; ++p)
    for (int32_t b = 0; b < m * kTileBits; ++b) {
      const int32_t packed = mv.bit_order != nullptr ? mv.bit_order[b] : b;
      const int32_t c = (b / kTileSide) % m;
      if ((mv.part_masks[static_cast<size_t>(p) * mv.words_per_image + packed / 64] >> (packed % 64)) & 1u)
        view_masks[(static_cast<size_t>(p) * m + c) * mv.words_per_image + packed / 64] |= uint64_t{1} << (packed % 64);
    }
  const auto view_bits = [&](const uint64_t* image, int32_t training, int32_t p, std::array<uint32_t, kMaxCameras>& out) {
    for (int32_t c = 0; c < m && c < kMaxCameras; ++c)
      out[static_cast<size_t>(c)] = hamming_masked(image, mv.packed_images + static_cast<size_t>(training) * mv.words_per_image,
                                                   view_masks.data() + (static_cast<size_t>(p) * m + c) * mv.words_per_image,
                                                   mv.words_per_image);
  };
  const std::vector<int32_t> oracle = nearest_training_part_index(mv, test);
  const std::vector<float> outside = limb_end_outside_shares(rig, body, poses, test.active_joints, parts, threads, progress);

  ErrorBreakdown out;
  out.cameras = m;
  out.n_test = test.n;
  for (const TrainingPart& part : parts)
    out.part_names.push_back(body.skeleton.names[static_cast<size_t>(test.active_joints[static_cast<size_t>(part.first_joint)])]);
  for (int32_t q = 0; q < test.n; ++q) {
    std::vector<double> row(static_cast<size_t>(test.poses.cols()));
    for (Eigen::Index c = 0; c < test.poses.cols(); ++c) row[static_cast<size_t>(c)] = test.poses(q, c);
    const uint64_t* image = test.images.data() + static_cast<size_t>(q) * test.words_per_image;
    for (int32_t p = 0; p < mv.part_count; ++p) {
      const int32_t first = static_cast<int32_t>(mv.parts[p].first_joint);
      const int32_t end = first + static_cast<int32_t>(mv.parts[p].joint_count);
      LimbBreakdown b;
      b.pose = q;
      b.part = p;
      for (int32_t j = first; j < end; ++j) b.error_deg += r.joint_geodesic_error_deg[static_cast<size_t>(q * joints + j)];
      b.error_deg /= end - first;
      b.upper_direction_deg = r.joint_direction_error_deg[static_cast<size_t>(q * joints + first)];
      b.upper_twist_deg = r.joint_twist_error_deg[static_cast<size_t>(q * joints + first)];
      b.end_direction_deg = r.joint_direction_error_deg[static_cast<size_t>(q * joints + end - 1)];
      const int32_t o = oracle[static_cast<size_t>(q) * mv.part_count + p];
      b.oracle_deg = part_geodesic_deg(mv.training_poses + static_cast<size_t>(o) * mv.pose_dim, row.data(), first, end);
      b.best_neighbour_deg = HUGE_VAL;
      bool oracle_chosen = false;
      int32_t best = -1;
      const size_t at = (static_cast<size_t>(q) * mv.part_count + p) * k;
      for (int32_t j = 0; j < k; ++j) {
        const int32_t i = r.part_neighbours[at + j];
        oracle_chosen = oracle_chosen || i == o;
        b.farthest_chosen_bits = std::max(b.farthest_chosen_bits, r.part_neighbour_bits[at + j]);
        const double deg = part_geodesic_deg(mv.training_poses + static_cast<size_t>(i) * mv.pose_dim, row.data(), first, end);
        if (j == 0) b.first_neighbour_deg = deg;
        if (deg < b.best_neighbour_deg) {
          b.best_neighbour_deg = deg;
          best = i;
        }
      }
      view_bits(image, o, p, b.nearest_view_bits);
      for (int32_t c = 0; c < m && c < kMaxCameras; ++c) b.oracle_bits += b.nearest_view_bits[static_cast<size_t>(c)];  // the views cut the mask
      view_bits(image, r.part_neighbours[at], p, b.first_view_bits);
      view_bits(image, best, p, b.best_view_bits);
      for (int32_t c = 0; c < m && c < kMaxCameras; ++c) {
        const float share = outside[(static_cast<size_t>(q) * mv.part_count + p) * m + c];
        b.end_outside[static_cast<size_t>(c)] = share;
        b.views_out += share >= kBreakdownOutsideShare ? 1 : 0;
      }
      const double bound = bound_deg(b.oracle_deg);
      if (b.error_deg <= bound) b.cause = ErrorCause::kBound;
      else if (b.best_neighbour_deg <= bound) b.cause = ErrorCause::kBlend;
      else if (!oracle_chosen && b.oracle_bits <= b.farthest_chosen_bits) b.cause = ErrorCause::kSearch;
      else b.cause = ErrorCause::kImage;
      out.rows.push_back(b);
    }
  }
  return out;
}

namespace {

// The error over the nearest training pose's distance, that distance floored so that the ratio is
// at most kBreakdownBoundRatio exactly when the limb is within the bound.
double bound_ratio(const LimbBreakdown& b) {
  return b.error_deg / std::max(b.oracle_deg, kBreakdownFloorDeg / kBreakdownBoundRatio);
}

// The error above the bound (deg): what the cause carries.
double excess_deg(const LimbBreakdown& b) {
  return std::max(0.0, b.error_deg - bound_deg(b.oracle_deg));
}

// One part's rows summed up: mean error, mean nearest, median error / nearest, mean excess, and
// per cause the share of the rows and of the excess.
struct PartSummary {
  int32_t rows = 0;
  double error = 0, nearest = 0, median_ratio = 0, excess = 0;
  double share[kErrorCauses] = {}, excess_share[kErrorCauses] = {};
};

PartSummary summarize(const ErrorBreakdown& e, int32_t p) {
  PartSummary s;
  std::vector<double> ratio;
  for (const LimbBreakdown& b : e.rows) {
    if (b.part != p) continue;
    ++s.rows;
    s.error += b.error_deg;
    s.nearest += b.oracle_deg;
    s.excess += excess_deg(b);
    s.share[static_cast<int32_t>(b.cause)] += 1;
    s.excess_share[static_cast<int32_t>(b.cause)] += excess_deg(b);
    ratio.push_back(bound_ratio(b));
  }
  if (s.rows == 0) return s;
  std::nth_element(ratio.begin(), ratio.begin() + static_cast<ptrdiff_t>(ratio.size() / 2), ratio.end());
  s.median_ratio = ratio[ratio.size() / 2];
  for (int32_t c = 0; c < kErrorCauses; ++c) {
    s.share[c] /= s.rows;
    s.excess_share[c] = s.excess > 0 ? s.excess_share[c] / s.excess : 0.0;
  }
  s.error /= s.rows;
  s.nearest /= s.rows;
  s.excess /= s.rows;
  return s;
}

}  // namespace

std::string error_breakdown_table(const ErrorBreakdown& e) {
  std::string out;
  char line[400];
  std::snprintf(line, sizeof line,
                "  error breakdown (part-knn; bound = max(%.1f x the nearest training pose, %.0f deg); excess = error "
                "above it), deg:\n  %-14s %7s %7s %7s %7s | share of limbs: bound  blend  search image | share of "
                "excess: bound  blend  search image\n",
                kBreakdownBoundRatio, kBreakdownFloorDeg, "part", "error", "nearest", "ratio50", "excess");
  out += line;
  for (int32_t p = 0; p < static_cast<int32_t>(e.part_names.size()); ++p) {
    const PartSummary s = summarize(e, p);
    if (s.rows == 0) continue;
    std::snprintf(line, sizeof line,
                  "  %-14s %7.2f %7.2f %7.2f %7.2f |                 %5.3f  %5.3f  %5.3f  %5.3f |                  %5.3f  "
                  "%5.3f  %5.3f  %5.3f\n",
                  e.part_names[static_cast<size_t>(p)].c_str(), s.error, s.nearest, s.median_ratio, s.excess, s.share[0],
                  s.share[1], s.share[2], s.share[3], s.excess_share[0], s.excess_share[1], s.excess_share[2],
                  s.excess_share[3]);
    out += line;
  }
  out += "  views showing the limb's end (forearm and hand mostly outside the rest of the silhouette): share of limbs, "
         "mean error, mean nearest, share of the excess\n";
  double total_excess = 0;
  for (const LimbBreakdown& b : e.rows) total_excess += excess_deg(b);
  for (int32_t v = 0; v <= e.cameras; ++v) {
    int32_t rows = 0;
    double error = 0, nearest = 0, excess = 0;
    for (const LimbBreakdown& b : e.rows)
      if (b.views_out == v) {
        ++rows;
        error += b.error_deg;
        nearest += b.oracle_deg;
        excess += excess_deg(b);
      }
    std::snprintf(line, sizeof line, "    %d of %d views: %6.3f, %6.2f, %6.2f, %6.3f\n", v, e.cameras,
                  static_cast<double>(rows) / static_cast<double>(std::max<size_t>(1, e.rows.size())), rows ? error / rows : 0.0,
                  rows ? nearest / rows : 0.0, total_excess > 0 ? excess / total_excess : 0.0);
    out += line;
  }
  return out;
}

std::string error_breakdown_json(const ErrorBreakdown& e) {
  char buf[640];
  std::snprintf(buf, sizeof buf, "{\"bound_ratio\": %.6g, \"floor_deg\": %.6g, \"outside_share\": %.6g, \"parts\": [",
                kBreakdownBoundRatio, kBreakdownFloorDeg, kBreakdownOutsideShare);
  std::string out = buf;
  for (int32_t p = 0; p < static_cast<int32_t>(e.part_names.size()); ++p) {
    const PartSummary s = summarize(e, p);
    std::snprintf(buf, sizeof buf,
                  "%s{\"part\": \"%s\", \"limbs\": %d, \"error_deg\": %.6g, \"nearest_deg\": %.6g, \"median_ratio\": %.6g, "
                  "\"excess_deg\": %.6g, \"share\": {\"bound\": %.6g, \"blend\": %.6g, \"search\": %.6g, \"image\": %.6g}, "
                  "\"excess_share\": {\"bound\": %.6g, \"blend\": %.6g, \"search\": %.6g, \"image\": %.6g}}",
                  p ? ", " : "", e.part_names[static_cast<size_t>(p)].c_str(), s.rows, s.error, s.nearest, s.median_ratio,
                  s.excess, s.share[0], s.share[1], s.share[2], s.share[3], s.excess_share[0], s.excess_share[1],
                  s.excess_share[2], s.excess_share[3]);
    out += buf;
  }
  return out + "]}";
}

void write_error_breakdown_csv(const ErrorBreakdown& e, const std::string& path) {
  std::string text = "pose,part,error_deg,upper_direction_deg,upper_twist_deg,end_direction_deg,nearest_deg,"
                     "best_neighbour_deg,first_neighbour_deg,nearest_bits,farthest_chosen_bits,views_out,cause";
  for (const char* column : {"end_outside_", "nearest_bits_", "first_bits_", "best_bits_"})
    for (int32_t c = 0; c < e.cameras; ++c) text += "," + std::string(column) + std::to_string(c);
  text += "\n";
  char buf[400];
  for (const LimbBreakdown& b : e.rows) {
    std::snprintf(buf, sizeof buf, "%d,%s,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%u,%u,%d,%s", b.pose,
                  e.part_names[static_cast<size_t>(b.part)].c_str(), b.error_deg, b.upper_direction_deg, b.upper_twist_deg,
                  b.end_direction_deg, b.oracle_deg, b.best_neighbour_deg, b.first_neighbour_deg, b.oracle_bits,
                  b.farthest_chosen_bits, b.views_out, error_cause_name(b.cause));
    text += buf;
    for (int32_t c = 0; c < e.cameras; ++c) {
      std::snprintf(buf, sizeof buf, ",%.4f", static_cast<double>(b.end_outside[static_cast<size_t>(c)]));
      text += buf;
    }
    for (const std::array<uint32_t, kMaxCameras>* bits : {&b.nearest_view_bits, &b.first_view_bits, &b.best_view_bits})
      for (int32_t c = 0; c < e.cameras; ++c) text += "," + std::to_string((*bits)[static_cast<size_t>(c)]);
    text += "\n";
  }
  write_report_file(path, text);
}

}  // namespace mocap::offline
