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
#include <cstdio>
#include <limits>
#include <string>

using namespace mocap::sim;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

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

struct PoseRate {
  double poses_per_s;
  double wall_s;
};

PoseRate poses_per_second(const Rig& rig, const Body& body, const PoseSet& set, int32_t frames, int32_t threads,
                          AccelUpdate update) {
  RenderOptions options;
  options.accel_update = update;
  RenderRunOptions run;
  run.threads = threads;
  run.progress = false;
  const double wall_s = render_frames(
      rig, body.triangles, static_cast<uint32_t>(body.vertex_count()), body.triangle_part, options, frames,
      [&](int32_t frame, std::vector<Eigen::Vector3f>& out) {
        skin(body, set.poses[static_cast<size_t>(frame) % set.poses.size()], out);
      },
      {}, {}, run);
  return {frames / wall_s, wall_s};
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
  uint64_t ours_rays = 0, bare_rays = 0;
  for (int32_t round = 0; round < rounds; ++round) {
    const uint64_t before = renderer.rays_cast();
    auto start = Clock::now();
    for (int32_t r = 0; r < reps; ++r) {
      for (int32_t c = 0; c < renderer.camera_count(); ++c) renderer.render_camera(c, images[static_cast<size_t>(c)]);
    }
    ours_s += seconds_since(start);
    ours_rays += renderer.rays_cast() - before;
    start = Clock::now();
    for (int32_t r = 0; r < reps; ++r) {
      for (int32_t c = 0; c < renderer.camera_count(); ++c) bare_rays += bare_occluded1(renderer, c, bare_mask);
    }
    bare_s += seconds_since(start);
  }
  const double ours_rate = ours_rays / ours_s, bare_rate = bare_rays / bare_s;
  const double rays_per_pose = static_cast<double>(renderer.projected_box(0).area() + renderer.projected_box(1).area());

  // 2. Poses/s, everything per pose included.
  const int32_t frames = 1500;
  const PoseRate refit2 = poses_per_second(rig, body, set, frames, 2, AccelUpdate::kRefit);
  const PoseRate rebuild2 = poses_per_second(rig, body, set, frames, 2, AccelUpdate::kRebuildLow);
  const PoseRate refit1 = poses_per_second(rig, body, set, frames / 2, 1, AccelUpdate::kRefit);
  const PoseRate rebuild1 = poses_per_second(rig, body, set, frames / 2, 1, AccelUpdate::kRebuildLow);

  std::printf("{\n");
  std::printf("  \"mesh\": {\"vertices\": %d, \"triangles\": %zu},\n", body.vertex_count(), body.triangles.size());
  std::printf("  \"rig\": \"paper_2cam 640x480\",\n");
  std::printf("  \"rays_per_pose\": %.0f,\n", rays_per_pose);
  std::printf("  \"rays\": {\"renderer_occluded16_mrays_per_s\": %.2f, \"bare_occluded1_mrays_per_s\": %.2f, "
              "\"ratio\": %.3f, \"goal_ratio\": 0.8},\n",
              ours_rate / 1e6, bare_rate / 1e6, ours_rate / bare_rate);
  std::printf("  \"poses\": {\"clip\": \"cmu_02_01_from_amc\", \"frames\": %d,\n", frames);
  std::printf("    \"refit_2_threads_per_s\": %.1f, \"rebuild_low_2_threads_per_s\": %.1f,\n", refit2.poses_per_s,
              rebuild2.poses_per_s);
  std::printf("    \"refit_1_thread_per_s\": %.1f, \"rebuild_low_1_thread_per_s\": %.1f, \"goal_2_threads_per_s\": 300}\n",
              refit1.poses_per_s, rebuild1.poses_per_s);
  std::printf("}\n");
  return 0;
}
