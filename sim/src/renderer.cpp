#include <mocap/sim/error.h>
#include <mocap/sim/renderer.h>

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace mocap::sim {
namespace {

constexpr int kTile = 4;  // 4×4 pixels = one 16-ray packet

struct CameraRays {
  Eigen::Vector3f origin_world;
  std::vector<float> directions_camera;  // 3 floats per pixel, z = 1 (ray_table_camera)
  std::vector<float> directions_world;   // the same in the world frame
  Eigen::Matrix3d rotation;              // camera_from_world, for projecting vertices
  Eigen::Vector3d translation;
};

bool same_lens(const Camera& a, const Camera& b) {
  return a.width_px == b.width_px && a.height_px == b.height_px && a.intrinsics == b.intrinsics &&
         a.distortion == b.distortion;
}

// The rays of `camera`; the camera-frame table of `previous` (a camera with the same lens) is
// reused, since undistorting every pixel costs far more than turning it.
CameraRays camera_rays(const Camera& camera, CameraRays* previous = nullptr) {
  CameraRays rays;
  const Eigen::Matrix3d world_from_camera = camera.camera_from_world.linear().transpose();
  rays.origin_world = camera.centre_world().cast<float>();
  rays.rotation = camera.camera_from_world.linear();
  rays.translation = camera.camera_from_world.translation();
  if (previous)
    rays.directions_camera.swap(previous->directions_camera);
  else
    rays.directions_camera = camera.ray_table_camera();
  const std::vector<float>& table = rays.directions_camera;
  rays.directions_world.resize(table.size());
  for (size_t i = 0; i < table.size(); i += 3) {
    const Eigen::Vector3d d = world_from_camera * Eigen::Vector3d(table[i], table[i + 1], table[i + 2]);
    rays.directions_world[i] = static_cast<float>(d.x());
    rays.directions_world[i + 1] = static_cast<float>(d.y());
    rays.directions_world[i + 2] = static_cast<float>(d.z());
  }
  return rays;
}

bool has_distortion(const Camera& camera) {
  return std::any_of(camera.distortion.begin(), camera.distortion.end(), [](double k) { return k != 0; });
}

}  // namespace

struct Renderer::Impl {
  Rig rig;
  RenderOptions options;
  uint32_t vertex_count = 0;
  uint32_t triangle_count = 0;
  std::vector<uint8_t> triangle_part;
  std::vector<CameraRays> cameras;
  std::vector<PixelBox> boxes;
  // Per camera: projected vertices (pixels) and which 4×4 tiles of the box some triangle's
  // projected bounding box touches; the others cannot be hit and cast no rays.
  std::vector<std::vector<Eigen::Vector2f>> projected;
  std::vector<std::vector<uint8_t>> tiles;
  std::vector<std::vector<std::array<int16_t, 4>>> vertex_tiles;  // per vertex: tile x0 x1 y0 y1
  std::vector<bool> has_distortion;
  // App-owned buffers shared with Embree. Embree loads each vertex as 16 bytes with SIMD, so a
  // FLOAT3 buffer must stay readable 4 bytes past its last vertex: vertices are x y z + unused w
  // (16-byte stride), plus one spare vertex at the end.
  std::vector<float> vertices;
  std::vector<uint32_t> indices;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  RTCGeometry geometry = nullptr;
  std::string embree_error;  // first error reported by the callback
  bool has_geometry = false;

  void mark_tiles(size_t camera, bool all);
  /// boxes[c] and tiles[c] of camera c from the current vertices.
  void project_camera(size_t c);

  static void on_error(void* user, RTCError code, const char* message) {
    Impl* self = static_cast<Impl*>(user);
    if (self->embree_error.empty()) {
      self->embree_error = "Embree error " + std::to_string(static_cast<int>(code)) + ": " + (message ? message : "");
    }
  }
  void check(const char* what) {
    if (!embree_error.empty()) {
      std::string message = std::string(what) + ": " + embree_error;
      embree_error.clear();
      throw Error(message);
    }
  }

  ~Impl() {
    if (geometry) rtcReleaseGeometry(geometry);
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

void Renderer::Impl::mark_tiles(size_t c, bool all) {
  const PixelBox box = boxes[c];
  std::vector<uint8_t>& marks = tiles[c];
  if (box.area() == 0) {
    marks.clear();
    return;
  }
  const int32_t tiles_x = (box.x1 - box.x0 + kTile - 1) / kTile, tiles_y = (box.y1 - box.y0 + kTile - 1) / kTile;
  marks.assign(static_cast<size_t>(tiles_x) * static_cast<size_t>(tiles_y), all ? 1 : 0);
  if (all) return;
  // A triangle in front of a pinhole projects inside the box of its projected corners. The margin
  // covers float rounding (0.5 px) and, with lens distortion, edges bent by it (bbox_margin_px).
  const float margin = has_distortion[c] ? static_cast<float>(options.bbox_margin_px) : 0.5f;
  const float x0 = static_cast<float>(box.x0), y0 = static_cast<float>(box.y0);
  // floor() is monotonic, so a triangle's tile range is the min/max of its corners' tile ranges:
  // compute those once per vertex, then per triangle only integer min/max.
  const std::vector<Eigen::Vector2f>& p = projected[c];
  std::vector<std::array<int16_t, 4>>& range = vertex_tiles[c];
  range.resize(p.size());
  // floor(offset / kTile) clamped to [-1, count], without a libm call: clamp in float first, then
  // shift to positive values, where truncation is floor.
  const auto tile_of = [](float offset, int32_t count) {
    const float clamped = std::min(std::max(offset, -float(kTile)), float(kTile) * static_cast<float>(count));
    return static_cast<int16_t>(static_cast<int32_t>((clamped + float(kTile)) * (1.0f / kTile)) - 1);
  };
  for (size_t i = 0; i < p.size(); ++i) {
    range[i] = {tile_of(p[i].x() - margin - x0, tiles_x), tile_of(p[i].x() + margin - x0, tiles_x),
                tile_of(p[i].y() - margin - y0, tiles_y), tile_of(p[i].y() + margin - y0, tiles_y)};
  }
  // Local pointers: the uint8_t stores below may alias anything, which would make the compiler
  // reload every member on each iteration.
  const uint32_t* index = indices.data();
  const uint32_t* const index_end = index + indices.size();
  const std::array<int16_t, 4>* const r = range.data();
  uint8_t* const grid = marks.data();
  for (; index != index_end; index += 3) {
    const std::array<int16_t, 4> a = r[index[0]], b = r[index[1]], d = r[index[2]];
    const int32_t tx0 = std::max<int32_t>(0, std::min(a[0], std::min(b[0], d[0])));
    const int32_t tx1 = std::min<int32_t>(tiles_x - 1, std::max(a[1], std::max(b[1], d[1])));
    const int32_t ty0 = std::max<int32_t>(0, std::min(a[2], std::min(b[2], d[2])));
    const int32_t ty1 = std::min<int32_t>(tiles_y - 1, std::max(a[3], std::max(b[3], d[3])));
    if (tx0 > tx1 || ty0 > ty1) continue;  // outside the image
    if (tx1 - tx0 <= 1 && ty1 - ty0 <= 1) {
      // Nearly every triangle spans at most 2×2 tiles: four unconditional stores instead of two
      // loops whose trip counts the branch predictor cannot guess.
      const ptrdiff_t dx = tx1 - tx0, dy = static_cast<ptrdiff_t>(ty1 - ty0) * tiles_x;
      uint8_t* p = grid + static_cast<ptrdiff_t>(ty0) * tiles_x + tx0;
      p[0] = 1;
      p[dx] = 1;
      p[dy] = 1;
      p[dy + dx] = 1;
      continue;
    }
    for (int32_t ty = ty0; ty <= ty1; ++ty) {
      uint8_t* row = grid + static_cast<size_t>(ty) * static_cast<size_t>(tiles_x);
      for (int32_t tx = tx0; tx <= tx1; ++tx) row[tx] = 1;
    }
  }
}

Renderer::Renderer(const Rig& rig, const std::vector<std::array<uint32_t, 3>>& triangles, uint32_t vertex_count,
                   const std::vector<uint8_t>& triangle_part, const RenderOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.rig = rig;
  s.options = options;
  s.vertex_count = vertex_count;
  s.triangle_count = static_cast<uint32_t>(triangles.size());
  if (rig.cameras.empty()) throw Error("renderer: the rig has no cameras");
  if (triangles.empty()) throw Error("renderer: the mesh has no triangles");
  if (options.parts && triangle_part.size() != triangles.size()) {
    throw Error("renderer: part ids requested but the mesh has " + std::to_string(triangle_part.size()) +
                " part ids for " + std::to_string(triangles.size()) + " triangles");
  }
  if (options.bbox_margin_px < 0) throw Error("renderer: bbox margin must not be negative");
  s.triangle_part = triangle_part;
  s.indices.reserve(triangles.size() * 3);
  for (size_t t = 0; t < triangles.size(); ++t) {
    for (uint32_t v : triangles[t]) {
      if (v >= vertex_count) {
        throw Error("renderer: triangle " + std::to_string(t) + " uses vertex " + std::to_string(v) +
                    " of " + std::to_string(vertex_count));
      }
      s.indices.push_back(v);
    }
  }
  s.vertices.assign((static_cast<size_t>(vertex_count) + 1) * 4, 0.0f);

  for (const Camera& camera : rig.cameras) {
    s.cameras.push_back(camera_rays(camera));
    s.has_distortion.push_back(has_distortion(camera));
  }
  s.boxes.resize(rig.cameras.size());
  s.projected.resize(rig.cameras.size());
  s.tiles.resize(rig.cameras.size());
  s.vertex_tiles.resize(rig.cameras.size());

  // One worker per device: each thread owns a renderer, so Embree's own threads would only compete.
  s.device = rtcNewDevice("threads=1,set_affinity=0");
  if (!s.device) throw Error("renderer: rtcNewDevice failed (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  rtcSetDeviceErrorFunction(s.device, &Impl::on_error, &s);

  s.scene = rtcNewScene(s.device);
  rtcSetSceneFlags(s.scene, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(s.scene, RTC_BUILD_QUALITY_LOW);
  s.geometry = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(s.geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, s.vertices.data(), 0,
                             4 * sizeof(float), vertex_count);
  rtcSetSharedGeometryBuffer(s.geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, s.indices.data(), 0,
                             3 * sizeof(uint32_t), s.triangle_count);
  rtcSetGeometryBuildQuality(s.geometry, options.accel_update == AccelUpdate::kRefit ? RTC_BUILD_QUALITY_REFIT
                                                                                     : RTC_BUILD_QUALITY_LOW);
  rtcCommitGeometry(s.geometry);
  rtcAttachGeometry(s.scene, s.geometry);
  s.check("renderer set-up");
}

Renderer::~Renderer() = default;

int32_t Renderer::camera_count() const { return static_cast<int32_t>(impl_->cameras.size()); }
const Rig& Renderer::rig() const { return impl_->rig; }
PixelBox Renderer::projected_box(int32_t camera) const { return impl_->boxes.at(static_cast<size_t>(camera)); }
RTCSceneTy* Renderer::embree_scene() const { return impl_->scene; }
Eigen::Vector3f Renderer::ray_origin_world(int32_t camera) const {
  return impl_->cameras.at(static_cast<size_t>(camera)).origin_world;
}
const std::vector<float>& Renderer::ray_table_world(int32_t camera) const {
  return impl_->cameras.at(static_cast<size_t>(camera)).directions_world;
}

void Renderer::Impl::project_camera(size_t c) {
  // The bounding box of the projected vertices contains the silhouette (a triangle in front of a
  // pinhole projects inside the hull of its corners; the margin absorbs the slight bending of
  // edges by lens distortion).
  const Camera& camera = rig.cameras[c];
  const CameraRays& rays = cameras[c];
  const Eigen::Matrix3f rotation = rays.rotation.cast<float>();
  const Eigen::Vector3f translation = rays.translation.cast<float>();
  std::vector<Eigen::Vector2f>& points = projected[c];
  points.resize(static_cast<size_t>(vertex_count));
  bool behind = false;
  double u_min = std::numeric_limits<double>::infinity(), v_min = u_min, u_max = -u_min, v_max = -u_min;
  for (size_t i = 0; i < static_cast<size_t>(vertex_count); ++i) {
    const Eigen::Vector3f q = rotation * Eigen::Vector3f(vertices[4 * i], vertices[4 * i + 1], vertices[4 * i + 2]) + translation;
    if (!(q.z() > 1e-6f)) {
      behind = true;
      break;
    }
    const Eigen::Vector2d n(q.x() / q.z(), q.y() / q.z());
    const Eigen::Vector2d d = has_distortion[c] ? camera.distort(n) : n;
    const double u = camera.intrinsics(0, 0) * d.x() + camera.intrinsics(0, 1) * d.y() + camera.intrinsics(0, 2);
    const double v = camera.intrinsics(1, 1) * d.y() + camera.intrinsics(1, 2);
    points[i] = Eigen::Vector2f(static_cast<float>(u), static_cast<float>(v));
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
  }
  PixelBox box;
  if (behind) {
    // Part of the mesh is behind the camera: its projection is unbounded, cast every pixel.
    box = {0, 0, camera.width_px, camera.height_px};
  } else {
    const double m = options.bbox_margin_px;
    const auto clamp = [](double x, int32_t hi) {
      return static_cast<int32_t>(std::clamp(x, 0.0, static_cast<double>(hi)));
    };
    box.x0 = clamp(std::floor(u_min - m), camera.width_px);
    box.y0 = clamp(std::floor(v_min - m), camera.height_px);
    box.x1 = clamp(std::ceil(u_max + m) + 1.0, camera.width_px);
    box.y1 = clamp(std::ceil(v_max + m) + 1.0, camera.height_px);
  }
  boxes[c] = box;
  mark_tiles(c, behind);
}

void Renderer::set_camera(int32_t camera, const Camera& replacement) {
  Impl& s = *impl_;
  if (camera < 0 || camera >= camera_count()) throw Error("renderer: no camera " + std::to_string(camera));
  const Camera& old = s.rig.cameras[static_cast<size_t>(camera)];
  if (replacement.width_px != old.width_px || replacement.height_px != old.height_px)
    throw Error("renderer: set_camera " + std::to_string(camera) + " changes the image size " +
                std::to_string(old.width_px) + "x" + std::to_string(old.height_px) + " to " +
                std::to_string(replacement.width_px) + "x" + std::to_string(replacement.height_px));
  const size_t c = static_cast<size_t>(camera);
  s.cameras[c] = camera_rays(replacement, same_lens(old, replacement) ? &s.cameras[c] : nullptr);
  s.rig.cameras[c] = replacement;
  s.has_distortion[c] = has_distortion(replacement);
  if (s.has_geometry) s.project_camera(c);
}

void Renderer::update_geometry(const std::vector<Eigen::Vector3f>& positions_m) {
  Impl& s = *impl_;
  if (positions_m.size() != s.vertex_count) {
    throw Error("renderer: " + std::to_string(positions_m.size()) + " vertex positions for a mesh of " +
                std::to_string(s.vertex_count));
  }
  for (size_t i = 0; i < positions_m.size(); ++i) {
    s.vertices[4 * i] = positions_m[i].x();
    s.vertices[4 * i + 1] = positions_m[i].y();
    s.vertices[4 * i + 2] = positions_m[i].z();
  }
  for (size_t c = 0; c < s.cameras.size(); ++c) s.project_camera(c);
  rtcUpdateGeometryBuffer(s.geometry, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(s.geometry);
  rtcCommitScene(s.scene);
  s.check("renderer geometry update");
  s.has_geometry = true;
}

void Renderer::render_camera(int32_t camera, CameraImage& image) {
  Impl& s = *impl_;
  if (camera < 0 || camera >= camera_count()) throw Error("renderer: no camera " + std::to_string(camera));
  if (!s.has_geometry) throw Error("renderer: render_camera before update_geometry");
  const Camera& cam = s.rig.cameras[static_cast<size_t>(camera)];
  const CameraRays& rays = s.cameras[static_cast<size_t>(camera)];
  const int32_t w = cam.width_px, h = cam.height_px;
  const size_t pixels = static_cast<size_t>(w) * static_cast<size_t>(h);
  image.width_px = w;
  image.height_px = h;
  image.mask.assign(pixels, 0);
  if (s.options.depth) {
    image.depth_m.assign(pixels, 0.0f);
  } else {
    image.depth_m.clear();
  }
  if (s.options.parts) {
    image.part.assign(pixels, 0);
  } else {
    image.part.clear();
  }
  const PixelBox box = s.boxes[static_cast<size_t>(camera)];
  image.rendered_box = box;
  if (box.area() == 0) return;

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  const bool need_hit = s.options.depth || s.options.parts;
  const float* directions = rays.directions_world.data();
  alignas(64) int valid[16];
  uint64_t cast = 0;

  const std::vector<uint8_t>& tiles = s.tiles[static_cast<size_t>(camera)];
  const int32_t tiles_x = (box.x1 - box.x0 + kTile - 1) / kTile;
  for (int32_t ty = box.y0; ty < box.y1; ty += kTile) {
    const uint8_t* tile_row = tiles.data() + static_cast<size_t>((ty - box.y0) / kTile) * static_cast<size_t>(tiles_x);
    for (int32_t tx = box.x0; tx < box.x1; tx += kTile) {
      if (!tile_row[(tx - box.x0) / kTile]) continue;
      if (need_hit) {
        RTCRayHit16 packet;
        for (int i = 0; i < 16; ++i) {
          const int32_t x = tx + (i & 3), y = ty + (i >> 2);
          valid[i] = (x < box.x1 && y < box.y1) ? -1 : 0;
          const size_t p = valid[i] ? static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x) : 0;
          packet.ray.org_x[i] = rays.origin_world.x();
          packet.ray.org_y[i] = rays.origin_world.y();
          packet.ray.org_z[i] = rays.origin_world.z();
          packet.ray.dir_x[i] = directions[3 * p];
          packet.ray.dir_y[i] = directions[3 * p + 1];
          packet.ray.dir_z[i] = directions[3 * p + 2];
          packet.ray.tnear[i] = 0.0f;
          packet.ray.tfar[i] = std::numeric_limits<float>::infinity();
          packet.ray.time[i] = 0.0f;
          packet.ray.mask[i] = 0xFFFFFFFFu;
          packet.ray.id[i] = static_cast<unsigned>(i);
          packet.ray.flags[i] = 0;
          packet.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
          packet.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
          cast += valid[i] ? 1 : 0;
        }
        rtcIntersect16(valid, s.scene, &context, &packet);
        for (int i = 0; i < 16; ++i) {
          if (!valid[i] || packet.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
          const size_t p = static_cast<size_t>(ty + (i >> 2)) * static_cast<size_t>(w) + static_cast<size_t>(tx + (i & 3));
          image.mask[p] = 255;
          if (s.options.depth) image.depth_m[p] = packet.ray.tfar[i];
          if (s.options.parts) image.part[p] = s.triangle_part[packet.hit.primID[i]];
        }
      } else {
        RTCRay16 packet;
        for (int i = 0; i < 16; ++i) {
          const int32_t x = tx + (i & 3), y = ty + (i >> 2);
          valid[i] = (x < box.x1 && y < box.y1) ? -1 : 0;
          const size_t p = valid[i] ? static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x) : 0;
          packet.org_x[i] = rays.origin_world.x();
          packet.org_y[i] = rays.origin_world.y();
          packet.org_z[i] = rays.origin_world.z();
          packet.dir_x[i] = directions[3 * p];
          packet.dir_y[i] = directions[3 * p + 1];
          packet.dir_z[i] = directions[3 * p + 2];
          packet.tnear[i] = 0.0f;
          packet.tfar[i] = std::numeric_limits<float>::infinity();
          packet.time[i] = 0.0f;
          packet.mask[i] = 0xFFFFFFFFu;
          packet.id[i] = static_cast<unsigned>(i);
          packet.flags[i] = 0;
          cast += valid[i] ? 1 : 0;
        }
        rtcOccluded16(valid, s.scene, &context, &packet);
        for (int i = 0; i < 16; ++i) {
          // An occluded ray comes back with tfar = -inf.
          if (!valid[i] || packet.tfar[i] >= 0.0f) continue;
          image.mask[static_cast<size_t>(ty + (i >> 2)) * static_cast<size_t>(w) + static_cast<size_t>(tx + (i & 3))] = 255;
        }
      }
    }
  }
  rays_cast_ += cast;
  s.check("renderer ray casting");
}

void Renderer::render(const std::vector<Eigen::Vector3f>& positions_m, std::vector<CameraImage>& images) {
  update_geometry(positions_m);
  images.resize(impl_->cameras.size());
  for (int32_t c = 0; c < camera_count(); ++c) render_camera(c, images[static_cast<size_t>(c)]);
}

}  // namespace mocap::sim
