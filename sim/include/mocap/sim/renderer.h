// Embree 3 silhouette renderer: one ray per pixel centre, cast from each camera of a rig at a
// deforming triangle mesh, only inside the mesh's projected bounding box.
//
// Each Renderer owns its Embree device and scene (one per thread: they are not shared). The mesh
// topology is fixed at construction; render() takes new vertex positions per pose and updates the
// acceleration structure by refitting it (topology kept) or by a low-quality rebuild.
// Mask-only rendering casts occlusion rays in coherent 4×4 packets (rtcOccluded16); depth or
// part-id channels need the hit, so they cast intersection packets (rtcIntersect16) instead.
#pragma once
#include <mocap/sim/rig.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

struct RTCSceneTy;

namespace mocap::sim {

enum class AccelUpdate {
  kRefit,       ///< RTC_BUILD_QUALITY_REFIT: the BVH of the first pose, refitted per pose
  kRebuildLow,  ///< RTC_BUILD_QUALITY_LOW: a fresh (fast, lower-quality) BVH per pose
};

struct RenderOptions {
  bool depth = false;                          ///< fill CameraImage::depth_m
  bool parts = false;                          ///< fill CameraImage::part (needs triangle_part)
  int32_t bbox_margin_px = 2;                  ///< grown around the projected vertices' bbox
  AccelUpdate accel_update = AccelUpdate::kRefit;
};

/// Half-open pixel rectangle [x0, x1) × [y0, y1); empty when x0 >= x1 or y0 >= y1.
struct PixelBox {
  int32_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int64_t area() const { return x1 > x0 && y1 > y0 ? int64_t(x1 - x0) * (y1 - y0) : 0; }
};

/// One camera's output. All buffers are width × height, row-major, y down.
struct CameraImage {
  int32_t width_px = 0;
  int32_t height_px = 0;
  std::vector<uint8_t> mask;    ///< 0 = background, 255 = person
  std::vector<float> depth_m;   ///< camera-frame z of the hit (m), 0 for background; empty unless asked
  std::vector<uint8_t> part;    ///< Body part id of the hit triangle, 0 for background; empty unless asked
  PixelBox rendered_box;        ///< where rays were cast (outside it nothing can be hit)
};

class Renderer {
 public:
  /// `triangles` index `vertex_count` vertices. `triangle_part` (one id per triangle) is needed
  /// only with options.parts. Throws Error on an index out of range or an Embree error.
  Renderer(const Rig& rig, const std::vector<std::array<uint32_t, 3>>& triangles, uint32_t vertex_count,
           const std::vector<uint8_t>& triangle_part = {}, const RenderOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Copies `positions_m` (vertex_count points, actor frame) into the Embree vertex buffer and
  /// updates the acceleration structure.
  void update_geometry(const std::vector<Eigen::Vector3f>& positions_m);
  /// Replaces camera `camera` (same image size) for the renders that follow, keeping the
  /// geometry: a calibration error or a camera being refined. Throws Error on another size.
  void set_camera(int32_t camera, const Camera& replacement);
  /// Renders camera `camera` of the last geometry into `image` (resized on first use, then reused).
  void render_camera(int32_t camera, CameraImage& image);
  /// update_geometry, then every camera into `images` (resized to the camera count).
  void render(const std::vector<Eigen::Vector3f>& positions_m, std::vector<CameraImage>& images);

  int32_t camera_count() const;
  const Rig& rig() const;
  /// Rays cast since construction (the benchmark's numerator).
  uint64_t rays_cast() const { return rays_cast_; }
  /// Pixel box of the last geometry in camera `camera` (projected vertices + margin, clamped).
  PixelBox projected_box(int32_t camera) const;

  /// For the benchmark's bare-Embree baseline: the committed scene, and camera `camera`'s ray
  /// origin and per-pixel world-frame directions (3 floats per pixel, row-major).
  RTCSceneTy* embree_scene() const;
  Eigen::Vector3f ray_origin_world(int32_t camera) const;
  const std::vector<float>& ray_table_world(int32_t camera) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  uint64_t rays_cast_ = 0;
};

/// Progress of a multi-threaded run, printed on stderr as one updating line.
struct RenderRunOptions {
  int32_t threads = 0;     ///< 0 = std::thread::hardware_concurrency()
  bool progress = true;    ///< "\r<label>: 1200/5000 poses, 310 poses/s, ETA 12 s" on stderr
  std::string label = "render";
};

/// Fills `positions_out` with the vertex positions of frame `frame` (called on a worker thread;
/// must be safe to call concurrently for different frames).
using PositionsFn = std::function<void(int32_t frame, std::vector<Eigen::Vector3f>& positions_out)>;
/// Receives frame `frame`'s images; may modify them (noise) before the in-order stage.
using FrameFn = std::function<void(int32_t frame, std::vector<CameraImage>& images)>;

/// Renders frames 0..frame_count-1 on `run.threads` threads, each with its own Renderer.
/// `any_order` (may be empty) runs concurrently on the worker that rendered the frame;
/// `in_order` (may be empty) then runs for frames 0, 1, 2, ... one at a time. The first exception
/// thrown by a callback or the renderer stops the run and is rethrown here.
/// Returns the wall time in seconds.
double render_frames(const Rig& rig, const std::vector<std::array<uint32_t, 3>>& triangles, uint32_t vertex_count,
                     const std::vector<uint8_t>& triangle_part, const RenderOptions& options,
                     int32_t frame_count, const PositionsFn& positions, const FrameFn& any_order,
                     const FrameFn& in_order, const RenderRunOptions& run = {});

}  // namespace mocap::sim
