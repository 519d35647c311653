// Renderer benchmark (JSON on stdout; not a test).
//  1. Rays/s of the silhouette renderer (rtcOccluded16 on 4×4 tiles inside the projected box)
//     against bare Embree (rtcOccluded1 per pixel over the same box, same scene, same rays), in
//     the same run, interleaved. Goal: ratio >= 0.8.
//  2. Poses/s for the paper rig at 640×480 on 2 threads, skinning and acceleration-structure
//     update included, for refit and for low-quality rebuild. Goal: >= 300 poses/s.
#include <mocap/sim/body.h>
#include <mocap/sim/pose_set.h>
#include <mocap/sim/renderer.h>
#include <mocap/sim/rig.h>
#include <mocap/sim/skinning.h>

#include <embree3/rtcore.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>

using namespace mocap::sim;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// CPU time of the calling thread: the machine is shared, so stage costs are measured in CPU time.
double thread_cpu_s() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct StageCost {
  double skin_ms = 0, update_ms = 0, rays_ms = 0;
};

// Per-pose CPU cost of each stage on one thread.
StageCost stage_cost(const Rig& rig, const Body& body, const PoseSet& set, int32_t poses, AccelUpdate update) {
  RenderOptions options;
  options.accel_update = update;
  Renderer renderer(rig, body.triangles, static_cast<uint32_t>(body.vertex_count()), {}, options);
  std::vector<Eigen::Vector3f> positions;
  std::vector<CameraImage> images(rig.cameras.size());
  StageCost cost;
  for (int32_t i = 0; i < poses; ++i) {
    double t0 = thread_cpu_s();
    skin(body, set.poses[static_cast<size_t>(i) % set.poses.size()], positions);
    double t1 = thread_cpu_s();
    renderer.update_geometry(positions);
    double t2 = thread_cpu_s();
    for (int32_t c = 0; c < renderer.camera_count(); ++c) renderer.render_camera(c, images[static_cast<size_t>(c)]);
    double t3 = thread_cpu_s();
    cost.skin_ms += 1e3 * (t1 - t0) / poses;
    cost.update_ms += 1e3 * (t2 - t1) / poses;
    cost.rays_ms += 1e3 * (t3 - t2) / poses;
  }
  return cost;
}

// Bare Embree: one rtcOccluded1 per pixel of the box, reading the renderer's own ray table.
uint64_t bare_occluded1(const Renderer& renderer, int32_t camera, std::vector<uint8_t>& mask) {
  const Camera& cam = renderer.rig().cameras[static_cast<size_t>(camera)];
  const PixelBox box = renderer.projected_box(camera);
  const Eigen::Vector3f origin = renderer.ray_origin_world(camera);
  const std::vector<float>& directions = renderer.ray_table_world(camera);
  RTCScene scene = renderer.embree_scene();
  mask.assign(static_cast<size_t>(cam.width_px) * static_cast<size_t>(cam.height_px), 0);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  for (int32_t y = box.y0; y < box.y1; ++y) {
    for (int32_t x = box.x0; x < box.x1; ++x) {
      const size_t p = static_cast<size_t>(y) * static_cast<size_t>(cam.width_px) + static_cast<size_t>(x);
      RTCRay ray;
      ray.org_x = origin.x();
      ray.org_y = origin.y();
      ray.org_z = origin.z();
      ray.dir_x = directions[3 * p];
      ray.dir_y = directions[3 * p + 1];
      ray.dir_z = directions[3 * p + 2];
      ray.tnear = 0.0f;
      ray.tfar = std::numeric_limits<float>::infinity();
      ray.time = 0.0f;
      ray.mask = 0xFFFFFFFFu;
      ray.id = 0;
      ray.flags = 0;
      rtcOccluded1(scene, &context, &ray);
      if (ray.tfar < 0.0f) mask[p] = 255;
    }
  }
  return static_cast<uint64_t>(box.area());
}

double process_cpu_s() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct PoseRate {
  double poses_per_s;     ///< wall clock, on whatever share of the cores the machine gives
  double cpu_ms_per_pose;  ///< process CPU time per pose, all threads
};

PoseRate poses_per_second(const Rig& rig, const Body& body, const PoseSet& set, int32_t frames, int32_t threads,
                          AccelUpdate update) {
  RenderOptions options;
  options.accel_update = update;
  RenderRunOptions run;
  run.threads = threads;
  run.progress = false;
  const double cpu0 = process_cpu_s();
  const double wall_s = render_frames(
      rig, body.triangles, static_cast<uint32_t>(body.vertex_count()), body.triangle_part, options, frames,
      [&](int32_t frame, std::vector<Eigen::Vector3f>& out) {
        skin(body, set.poses[static_cast<size_t>(frame) % set.poses.size()], out);
      },
      {}, {}, run);
  return {frames / wall_s, 1e3 * (process_cpu_s() - cpu0) / frames};
}

}  // namespace

int main() {
  const std::string data = MOCAP_DATA_DIR;
  const Rig rig = load_rig(data + "/rigs/paper_2cam.toml");
  const Body body = load_body(default_body_path());
  const PoseSet set = make_pose_set("bvh:" + data + "/bvh/train/cmu_02_01_from_amc.bvh:1", body);

  // 1. Rays/s on one posed mesh.
  std::vector<Eigen::Vector3f> positions;
  skin(body, set.poses[set.poses.size() / 2], positions);
  Renderer renderer(rig, body.triangles, static_cast<uint32_t>(body.vertex_count()));
  renderer.update_geometry(positions);
  std::vector<CameraImage> images(rig.cameras.size());
  std::vector<uint8_t> bare_mask;
  for (int32_t c = 0; c < renderer.camera_count(); ++c) {  // warm-up, and check both agree
    renderer.render_camera(c, images[static_cast<size_t>(c)]);
    bare_occluded1(renderer, c, bare_mask);
    if (bare_mask != images[static_cast<size_t>(c)].mask) {
      std::fprintf(stderr, "bench_renderer: bare and packet masks differ in camera %d\n", c);
      return 1;
    }
  }
  const int32_t rounds = 20, reps = 10;
  double ours_s = 0, bare_s = 0;
  uint64_t ours_rays = 0, bare_rays = 0, ours_box_pixels = 0;
  for (int32_t round = 0; round < rounds; ++round) {
    const uint64_t before = renderer.rays_cast();
    auto start = Clock::now();
    for (int32_t r = 0; r < reps; ++r) {
      for (int32_t c = 0; c < renderer.camera_count(); ++c) renderer.render_camera(c, images[static_cast<size_t>(c)]);
    }
    ours_s += seconds_since(start);
    ours_rays += renderer.rays_cast() - before;
    for (int32_t c = 0; c < renderer.camera_count(); ++c) ours_box_pixels += reps * static_cast<uint64_t>(renderer.projected_box(c).area());
    start = Clock::now();
    for (int32_t r = 0; r < reps; ++r) {
      for (int32_t c = 0; c < renderer.camera_count(); ++c) bare_rays += bare_occluded1(renderer, c, bare_mask);
    }
    bare_s += seconds_since(start);
  }
  const double ours_rate = ours_rays / ours_s, bare_rate = bare_rays / bare_s;
  const double ours_pixel_rate = ours_box_pixels / ours_s;
  const double rays_per_pose = static_cast<double>(renderer.projected_box(0).area() + renderer.projected_box(1).area());

  // 2. Poses/s, everything per pose included.
  const int32_t frames = 1500;
  const PoseRate refit2 = poses_per_second(rig, body, set, frames, 2, AccelUpdate::kRefit);
  const PoseRate rebuild2 = poses_per_second(rig, body, set, frames, 2, AccelUpdate::kRebuildLow);
  const PoseRate refit1 = poses_per_second(rig, body, set, frames / 2, 1, AccelUpdate::kRefit);
  const PoseRate rebuild1 = poses_per_second(rig, body, set, frames / 2, 1, AccelUpdate::kRebuildLow);

  const StageCost refit_cost = stage_cost(rig, body, set, 300, AccelUpdate::kRefit);
  const StageCost rebuild_cost = stage_cost(rig, body, set, 300, AccelUpdate::kRebuildLow);

  std::printf("{\n");
  std::printf("  \"mesh\": {\"vertices\": %d, \"triangles\": %zu},\n", body.vertex_count(), body.triangles.size());
  std::printf("  \"rig\": \"paper_2cam 640x480\",\n");
  std::printf("  \"box_pixels_per_pose\": %.0f,\n", rays_per_pose);
  // Two ratios: cast rays per second (packet efficiency alone), and box pixels resolved per second
  // (what a user gets: the renderer also skips tiles no triangle's projection touches).
  std::printf("  \"rays\": {\"renderer_cast_rays_per_pose\": %.0f, \"renderer_occluded16_mrays_per_s\": %.2f, "
              "\"bare_occluded1_mrays_per_s\": %.2f, \"ratio_cast_rays\": %.3f,\n"
              "    \"renderer_box_mpixels_per_s\": %.2f, \"ratio_box_pixels\": %.3f, \"goal_ratio\": 0.8},\n",
              static_cast<double>(ours_rays) / (rounds * reps), ours_rate / 1e6, bare_rate / 1e6, ours_rate / bare_rate,
              ours_pixel_rate / 1e6, ours_pixel_rate / bare_rate);
  // The machine is shared: besides wall-clock rates, the CPU time per pose gives the rate two
  // otherwise idle cores would reach (2 threads / CPU time per pose).
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) < 1) load[0] = -1;
  std::printf("  \"poses\": {\"clip\": \"cmu_02_01_from_amc\", \"frames\": %d, \"load_average_1min\": %.2f,\n", frames, load[0]);
  std::printf("    \"refit_2_threads_per_s\": %.1f, \"rebuild_low_2_threads_per_s\": %.1f,\n", refit2.poses_per_s,
              rebuild2.poses_per_s);
  std::printf("    \"refit_1_thread_per_s\": %.1f, \"rebuild_low_1_thread_per_s\": %.1f,\n", refit1.poses_per_s,
              rebuild1.poses_per_s);
  std::printf("    \"refit_2_threads_cpu_ms_per_pose\": %.3f, \"refit_2_threads_per_s_on_2_idle_cores\": %.1f,\n",
              refit2.cpu_ms_per_pose, 2e3 / refit2.cpu_ms_per_pose);
  std::printf("    \"rebuild_low_2_threads_cpu_ms_per_pose\": %.3f, \"rebuild_low_2_threads_per_s_on_2_idle_cores\": %.1f,\n",
              rebuild2.cpu_ms_per_pose, 2e3 / rebuild2.cpu_ms_per_pose);
  std::printf("    \"goal_2_threads_per_s\": 300},\n");
  std::printf("  \"cpu_ms_per_pose_1_thread\": {\"refit\": {\"skin\": %.3f, \"accel_update\": %.3f, \"rays\": %.3f},\n",
              refit_cost.skin_ms, refit_cost.update_ms, refit_cost.rays_ms);
  std::printf("    \"rebuild_low\": {\"skin\": %.3f, \"accel_update\": %.3f, \"rays\": %.3f}}\n", rebuild_cost.skin_ms,
              rebuild_cost.update_ms, rebuild_cost.rays_ms);
  std::printf("}\n");
  return 0;
}
