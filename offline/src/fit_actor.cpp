// The search of mocap-fit-actor (fit_actor.h).
#include "mocap/offline/fit_actor.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include "mocap/offline/silhouette_agreement.h"
#include "mocap/sim/error.h"
#include "mocap/sim/noise.h"
#include "mocap/sim/placement.h"
#include "mocap/sim/pose_set.h"
#include "mocap/sim/renderer.h"
#include "mocap/sim/skinning.h"

namespace mocap::offline {
namespace {

constexpr int kParameters = 8;  // height, arms, legs, shoulders, girth, x (m), z (m), yaw (deg)
using Point = std::array<double, kParameters>;
constexpr Point kStart = {1, 1, 1, 1, 1, 0, 0, 0};
// The first step on each axis; a level's steps are multiples of it.
constexpr Point kFirstStep = {0.04, 0.04, 0.04, 0.04, 0.04, 0.03, 0.03, 3.0};
// The coarse scan's half-span around the start on each axis, in kScanSteps steps each way.
constexpr Point kScanSpan = {0.2, 0.2, 0.2, 0.2, 0.2, 0.25, 0.25, 15.0};
constexpr int32_t kScanSteps = 5;

sim::BodyShape shape_of(const Point& p) {
  sim::BodyShape s;
  s.height = p[0], s.arms = p[1], s.legs = p[2], s.shoulders = p[3], s.girth = p[4];
  return s;
}

bool in_range(const Point& p) {
  for (int i = 0; i < 5; ++i)
    if (!(p[static_cast<size_t>(i)] >= sim::k_body_shape_min && p[static_cast<size_t>(i)] <= sim::k_body_shape_max)) return false;
  return std::abs(p[7]) <= 180;
}

// The skinned reference pose of the body shaped and placed by p.
std::vector<Eigen::Vector3f> posed_vertices(const sim::Body& body, const Point& p) {
  const sim::Body shaped = sim::shape_body(body, shape_of(p));
  sim::PoseSet set;
  set.poses = {sim::reference_pose(shaped)};
  sim::PlacementSpec placement;
  placement.kind = sim::PlacementSpec::Kind::kFixed;
  placement.x_m = p[5], placement.z_m = p[6], placement.yaw_deg = p[7];
  sim::apply_placement(placement, shaped, set);
  std::vector<Eigen::Vector3f> positions;
  sim::skin(shaped, set.poses[0], positions);
  return positions;
}

// The captured masks of some frames at 1/scale, as one vote map per camera: how many of the
// frames show the person at each pixel. Against a render, the XOR and union summed over the frames
// are then one pass over the image, however many frames there are.
// Frames as the levels read them: per frame, per camera, a mask.
using Frames = std::vector<const std::vector<std::vector<uint8_t>>*>;

// The segmenter's outline offsets tried (pixels either way) and the IoU an offset must gain over
// the unmorphed fit: above the sway's noise between refits, below a pixel's worth on the arms.
constexpr int32_t kMaxOutlinePx = 2;
constexpr double kOutlineGain = 0.002;

struct Level {
  int32_t scale = 1;
  int32_t frames = 0;
  sim::Rig rig;                              // cameras scaled
  std::vector<std::vector<uint8_t>> votes;   // [camera][pixel], 0..frames
  std::vector<int64_t> votes_total;          // [camera]: sum of its votes
};

Level make_level(const sim::Rig& rig, const Frames& frames,
                 const std::vector<int32_t>& chosen, int32_t scale) {
  Level level;
  level.scale = scale;
  level.frames = static_cast<int32_t>(chosen.size());
  level.rig = rig;
  for (sim::Camera& camera : level.rig.cameras) camera = scaled_camera(camera, scale);
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    std::vector<uint8_t> votes(static_cast<size_t>(level.rig.cameras[c].width_px) * static_cast<size_t>(level.rig.cameras[c].height_px), 0);
    for (int32_t f : chosen) {
      const std::vector<uint8_t> mask =
          scaled_mask((*frames[static_cast<size_t>(f)])[c], rig.cameras[c].width_px, rig.cameras[c].height_px, scale);
      for (size_t i = 0; i < votes.size(); ++i) votes[i] = static_cast<uint8_t>(votes[i] + (mask[i] != 0));
    }
    int64_t sum = 0;
    for (uint8_t v : votes) sum += v;
    level.votes.push_back(std::move(votes));
    level.votes_total.push_back(sum);
  }
  return level;
}

// The render against every frame of the level at once: a person pixel disagrees with the frames
// that do not show the person there, a background pixel with those that do.
Agreement vote_agreement(const sim::CameraImage& image, const std::vector<uint8_t>& votes, int64_t votes_total, int32_t frames) {
  int64_t xor_px = votes_total, union_px = votes_total;
  const sim::PixelBox& box = image.rendered_box;
  for (int32_t y = box.y0; y < box.y1; ++y) {
    const size_t row = static_cast<size_t>(y) * static_cast<size_t>(image.width_px);
    for (int32_t x = box.x0; x < box.x1; ++x) {
      const size_t i = row + static_cast<size_t>(x);
      if (image.mask[i] == 0) continue;
      xor_px += frames - 2 * votes[i];
      union_px += frames - votes[i];
    }
  }
  return {xor_px, union_px};
}

// Renders candidates on a level, one per thread at a time; result[k][c] sums camera c over the frames.
class Scorer {
 public:
  Scorer(const sim::Body& body, int32_t threads) : body_(body), threads_(threads) {}

  void set_level(const Level* level) {
    level_ = level;
    renderers_.clear();
    renderers_.resize(static_cast<size_t>(threads_));
    images_.assign(static_cast<size_t>(threads_), sim::CameraImage{});
  }

  std::vector<std::vector<Agreement>> score(const std::vector<Point>& candidates) {
    const Level& level = *level_;
    const size_t m = level.rig.cameras.size();
    std::vector<std::vector<Agreement>> out(candidates.size(), std::vector<Agreement>(m));
    parallel_for(threads_, static_cast<int32_t>(candidates.size()), [&](int32_t thread, int32_t k) {
      std::unique_ptr<sim::Renderer>& renderer = renderers_[static_cast<size_t>(thread)];
      if (!renderer)
        renderer = std::make_unique<sim::Renderer>(level.rig, body_.triangles, static_cast<uint32_t>(body_.vertex_count()),
                                                   body_.triangle_part, sim::RenderOptions{});
      renderer->update_geometry(posed_vertices(body_, candidates[static_cast<size_t>(k)]));
      sim::CameraImage& image = images_[static_cast<size_t>(thread)];
      for (size_t c = 0; c < m; ++c) {
        renderer->render_camera(static_cast<int32_t>(c), image);
        out[static_cast<size_t>(k)][c] = vote_agreement(image, level.votes[c], level.votes_total[c], level.frames);
      }
    });
    evaluations_ += static_cast<int32_t>(candidates.size());
    return out;
  }

  int32_t evaluations() const { return evaluations_; }

 private:
  const sim::Body& body_;
  int32_t threads_;
  const Level* level_ = nullptr;
  std::vector<std::unique_ptr<sim::Renderer>> renderers_;
  std::vector<sim::CameraImage> images_;
  int32_t evaluations_ = 0;
};

Agreement total(const std::vector<Agreement>& cameras) {
  Agreement sum;
  for (const Agreement& a : cameras) sum += a;
  return sum;
}

// The frames in which every camera sees the person; throws naming the source if there is none.
Frames usable_frames(const CapturedFrames& frames) {
  Frames usable;
  for (const auto& row : frames.masks) {
    const bool everywhere = std::all_of(row.begin(), row.end(), [](const std::vector<uint8_t>& mask) {
      return std::any_of(mask.begin(), mask.end(), [](uint8_t v) { return v != 0; });
    });
    if (everywhere) usable.push_back(&row);
  }
  if (usable.empty())
    throw sim::error_at(frames.source, 0, "no frame shows the person in every camera (of " +
                                              std::to_string(frames.frames()) + " frames)");
  return usable;
}

}  // namespace

double actor_iou(const sim::Rig& rig, const sim::Body& body, const CapturedFrames& frames, const sim::BodyShape& shape,
                 double x_m, double z_m, double yaw_deg) {
  const auto usable = usable_frames(frames);
  const Level full = make_level(rig, usable, spread(static_cast<int32_t>(usable.size()), 0), 1);
  Scorer scorer(body, 1);
  scorer.set_level(&full);
  const Point p = {shape.height, shape.arms, shape.legs, shape.shoulders, shape.girth, x_m, z_m, yaw_deg};
  return total(scorer.score({p})[0]).iou();
}

ActorFit fit_actor(const sim::Rig& rig, const sim::Body& body, const CapturedFrames& frames, const FitActorOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const int32_t threads =
      std::max<int32_t>(1, options.threads > 0 ? options.threads : static_cast<int32_t>(std::thread::hardware_concurrency()));
  const auto usable = usable_frames(frames);
  const int32_t n = static_cast<int32_t>(usable.size());
  Scorer scorer(body, threads);
  const Level full = make_level(rig, usable, spread(n, 0), 1);
  const auto agreement_on = [&](const Level& level, const Point& p) {
    scorer.set_level(&level);
    return scorer.score({p})[0];
  };
  const auto full_agreement = [&](const Point& p) { return agreement_on(full, p); };
  ActorFit fit;
  fit.frames_used = n;
  fit.iou_before = total(full_agreement(kStart)).iou();
  if (options.progress)
    std::fprintf(stderr, "fit: %d of %d frames show the person in every camera; IoU of the shipped body at the centre %.4f\n",
                 n, frames.frames(), fit.iou_before);

  // Nelder-Mead (the adaptive coefficients for 8 dimensions) on each level, restarted once from
  // its best vertex: the silhouettes leave long oblique valleys (taller with shorter legs, longer
  // arms with narrower shoulders) that a simplex follows where axis steps zigzag.
  struct LevelPlan {
    int32_t scale, frames;  // frames 0: all
    double first_step, last_step;  // simplex size, in units of kFirstStep
    int32_t runs;
  };
  const LevelPlan plans[] = {{4, 0, 1.0, 0.05, 2}, {2, 0, 0.25, 0.03, 1}, {1, 0, 0.1, 0.015, 1}};
  constexpr double kReflect = 1.0, kExpand = 1.0 + 2.0 / kParameters, kContract = 0.75 - 0.5 / kParameters,
                   kShrink = 1.0 - 1.0 / kParameters;
  constexpr int32_t kMaxIterations = 150;
  // Two searches, from the shipped body and from a scan of each parameter over its plausible span
  // (a factor far from 1 can sit behind a local minimum of the pixel counts, and the scan on the
  // coarsest images can as well land in the wrong valley); the one that agrees best at full
  // resolution wins.
  // `frames` are the captured masks the levels are cut from; from `start`, levels first_level on.
  const auto search = [&](const Point& start, bool scan, size_t first_level, const Frames& frames) {
    Point x = start;
    for (size_t l = first_level; l < std::size(plans); ++l) {
      const LevelPlan& plan = plans[l];
      const Level level = make_level(rig, frames, spread(n, plan.frames), plan.scale);
      scorer.set_level(&level);
      const auto level_t0 = std::chrono::steady_clock::now();
      const int32_t evaluations0 = scorer.evaluations();
      // Out of range costs more than any silhouette can.
      const auto cost = [&](const std::vector<Point>& points) {
        std::vector<Point> inside;
        for (const Point& p : points)
          if (in_range(p)) inside.push_back(p);
        const std::vector<std::vector<Agreement>> scores = scorer.score(inside);
        std::vector<Agreement> out;
        size_t k = 0;
        for (const Point& p : points)
          out.push_back(in_range(p) ? total(scores[k++]) : Agreement{std::numeric_limits<int64_t>::max(), 1});
        return out;
      };
      if (l == 0 && scan) {
        for (int32_t sweep = 0; sweep < 2; ++sweep)
          for (size_t i = 0; i < kParameters; ++i) {
            std::vector<Point> line;
            for (int32_t k = -kScanSteps; k <= kScanSteps; ++k) {
              Point p = x;
              p[i] = kStart[i] + k * kScanSpan[i] / kScanSteps;
              line.push_back(p);
            }
            const std::vector<Agreement> values = cost(line);
            size_t best = 0;
            for (size_t k = 1; k < values.size(); ++k)
              if (values[k].xor_px < values[best].xor_px) best = k;
            x = line[best];
          }
      }
      for (int32_t run = 0; run < plan.runs; ++run) {
        std::vector<Point> simplex(kParameters + 1, x);
        for (size_t i = 0; i < kParameters; ++i) simplex[i + 1][i] += plan.first_step * kFirstStep[i];
        std::vector<Agreement> value = cost(simplex);
        for (int32_t iteration = 1; iteration <= kMaxIterations; ++iteration) {
          std::vector<size_t> order(simplex.size());
          for (size_t i = 0; i < order.size(); ++i) order[i] = i;
          std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return value[a].xor_px < value[b].xor_px; });
          std::vector<Point> sorted;
          std::vector<Agreement> sorted_value;
          for (size_t i : order) sorted.push_back(simplex[i]), sorted_value.push_back(value[i]);
          simplex.swap(sorted);
          value.swap(sorted_value);
          double size = 0;
          for (size_t v = 1; v < simplex.size(); ++v)
            for (size_t i = 0; i < kParameters; ++i)
              size = std::max(size, std::abs(simplex[v][i] - simplex[0][i]) / kFirstStep[i]);
          if (options.progress) {
            const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - level_t0).count();
            const double rate = elapsed > 0 ? (scorer.evaluations() - evaluations0) / elapsed : 0;
            const Point& b = simplex[0];
            std::fprintf(stderr,
                         "\rfit level %zu/%zu (1/%d, %zu frames) run %d iteration %d: IoU %.4f, height %.3f arms %.3f legs "
                         "%.3f shoulders %.3f girth %.3f x %.3f z %.3f yaw %.1f, size %.3f, %.0f renders/s   ",
                         l + 1, std::size(plans), plan.scale, static_cast<size_t>(level.frames), run + 1, iteration, value[0].iou(), b[0], b[1],
                         b[2], b[3], b[4], b[5], b[6], b[7], size, rate);
          }
          if (size < plan.last_step) break;
          Point centroid{};
          for (size_t v = 0; v < kParameters; ++v)
            for (size_t i = 0; i < kParameters; ++i) centroid[i] += simplex[v][i] / kParameters;
          const Point& worst = simplex[kParameters];
          const auto along = [&](double t) {
            Point p;
            for (size_t i = 0; i < kParameters; ++i) p[i] = centroid[i] + t * (centroid[i] - worst[i]);
            return p;
          };
          // Reflection, expansion and both contractions at once: two threads render them together.
          const std::vector<Point> tried = {along(kReflect), along(kReflect * kExpand), along(kReflect * kContract),
                                            along(-kContract)};
          const std::vector<Agreement> tried_value = cost(tried);
          std::array<int64_t, 4> c;
          for (size_t k = 0; k < 4; ++k) c[k] = tried_value[k].xor_px;
          int32_t accept = -1;
          if (c[0] < value[0].xor_px) accept = c[1] < c[0] ? 1 : 0;
          else if (c[0] < value[kParameters - 1].xor_px) accept = 0;
          else if (c[0] < value[kParameters].xor_px) accept = c[2] <= c[0] ? 2 : -1;
          else accept = c[3] < value[kParameters].xor_px ? 3 : -1;
          if (accept >= 0) {
            simplex[kParameters] = tried[static_cast<size_t>(accept)];
            value[kParameters] = tried_value[static_cast<size_t>(accept)];
            continue;
          }
          std::vector<Point> shrunk;
          for (size_t v = 1; v < simplex.size(); ++v) {
            Point p;
            for (size_t i = 0; i < kParameters; ++i) p[i] = simplex[0][i] + kShrink * (simplex[v][i] - simplex[0][i]);
            shrunk.push_back(p);
          }
          const std::vector<Agreement> shrunk_value = cost(shrunk);
          for (size_t v = 1; v < simplex.size(); ++v) simplex[v] = shrunk[v - 1], value[v] = shrunk_value[v - 1];
        }
        x = simplex[static_cast<size_t>(std::min_element(value.begin(), value.end(), [](const Agreement& a, const Agreement& b) { return a.xor_px < b.xor_px; }) - value.begin())];
        if (options.progress) std::fprintf(stderr, "\n");
      }
    }
    return x;
  };
  Point x = search(kStart, false, 0, usable);
  const Point scanned = search(kStart, true, 0, usable);
  if (total(full_agreement(scanned)).xor_px < total(full_agreement(x)).xor_px) x = scanned;
  std::vector<Agreement> after = full_agreement(x);
  // The segmenter's outline: a strict or loose one puts every edge a pixel or two in or out, which
  // the girth alone cannot explain (a pixel is a larger share of an arm than of the torso). Each
  // offset's captured masks are grown or shrunk back by it and the body re-fitted at full
  // resolution from the fit above; an offset is taken when it agrees better by kOutlineGain.
  const auto frames_of = [](const std::vector<std::vector<std::vector<uint8_t>>>& masks) {
    Frames frames;
    for (const auto& row : masks) frames.push_back(&row);
    return frames;
  };
  const Point unmorphed = x;
  double best_iou = total(after).iou();
  std::vector<std::vector<std::vector<uint8_t>>> best_morphed;
  for (int32_t offset = -kMaxOutlinePx; offset <= kMaxOutlinePx; ++offset) {
    if (offset == 0) continue;
    std::vector<std::vector<std::vector<uint8_t>>> morphed;
    for (const auto* row : usable) {
      morphed.push_back(*row);
      for (size_t c = 0; c < morphed.back().size(); ++c) {
        std::vector<uint8_t>& mask = morphed.back()[c];
        if (offset < 0) sim::dilate(mask, rig.cameras[c].width_px, rig.cameras[c].height_px, -offset);
        else sim::erode(mask, rig.cameras[c].width_px, rig.cameras[c].height_px, offset);
      }
    }
    const Frames frames_back = frames_of(morphed);
    const Point candidate = search(unmorphed, false, std::size(plans) - 1, frames_back);
    const Level level = make_level(rig, frames_back, spread(n, 0), 1);
    const std::vector<Agreement> agreement = agreement_on(level, candidate);
    const double iou = total(agreement).iou();
    if (options.progress) std::fprintf(stderr, "fit: outline %+d px: IoU %.4f\n", offset, iou);
    if (iou > best_iou + kOutlineGain) {
      best_iou = iou;
      x = candidate;
      after = agreement;
      fit.outline_px = offset;
      best_morphed = std::move(morphed);
    }
  }
  if (fit.outline_px != 0) {
    // The girth took up part of the outline in the first fit: the whole fit again on the masks
    // with the outline taken back.
    const Frames frames_back = frames_of(best_morphed);
    const Level level = make_level(rig, frames_back, spread(n, 0), 1);
    for (const Point& start : {search(kStart, false, 0, frames_back), search(kStart, true, 0, frames_back)}) {
      const std::vector<Agreement> a = agreement_on(level, start);
      if (total(a).xor_px < total(after).xor_px) x = start, after = a;
    }
  }
  fit.shape = shape_of(x);
  fit.x_m = x[5], fit.z_m = x[6], fit.yaw_deg = x[7];
  fit.iou_after = total(after).iou();
  for (const Agreement& a : after) fit.camera_iou.push_back(a.iou());
  fit.evaluations = scorer.evaluations();
  fit.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return fit;
}

CapturedFrames render_captured_frames(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& set,
                                      const std::string& source) {
  CapturedFrames frames;
  frames.source = source;
  frames.cameras = static_cast<int32_t>(rig.cameras.size());
  for (const sim::Camera& camera : rig.cameras) {
    frames.width_px.push_back(camera.width_px);
    frames.height_px.push_back(camera.height_px);
  }
  sim::Renderer renderer(rig, body.triangles, static_cast<uint32_t>(body.vertex_count()), body.triangle_part, sim::RenderOptions{});
  std::vector<Eigen::Vector3f> positions;
  std::vector<sim::CameraImage> images;
  for (const sim::Pose& pose : set.poses) {
    sim::skin(body, pose, positions);
    renderer.render(positions, images);
    frames.masks.emplace_back();
    for (const sim::CameraImage& image : images) frames.masks.back().push_back(image.mask);
  }
  return frames;
}

}  // namespace mocap::offline
