// The actor's root (root.h): the shin band's centroid rays met by least squares, then the learned
// yaw and pelvis offset.
#include "mocap/root.h"

#include <cmath>

namespace mocap {
namespace {

constexpr int32_t kPasses = 4;             // band placement passes: the first one's rows are those of the centre spot
constexpr int32_t kUndistortIterations = 20;
constexpr int32_t kMinBandRows = 4;        // fewer visible band rows: the camera cannot say
constexpr double kLegsHalfWidthM = 0.45;   // half-width of the column window around the legs' projection
constexpr int32_t kMinFootPixels = 2;      // a row with fewer person pixels in the legs' columns is below the feet
constexpr int32_t kFootHeightIterations = 60;
constexpr double kFootStillRows = 1;       // a feet's row this close to the calibration's moves no crop

struct CameraGeometry {
  double r[9];       // rotation of camera_from_world, row-major
  double t[3];
  double centre[3];  // camera centre, world
};

CameraGeometry geometry_of(const BlobCamera& c) {
  CameraGeometry g;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) g.r[row * 3 + col] = c.camera_from_world[row * 4 + col];
    g.t[row] = c.camera_from_world[row * 4 + 3];
  }
  for (int i = 0; i < 3; ++i) g.centre[i] = -(g.r[i] * g.t[0] + g.r[3 + i] * g.t[1] + g.r[6 + i] * g.t[2]);
  return g;
}

void camera_point(const CameraGeometry& g, const double* world, double* camera) {
  for (int row = 0; row < 3; ++row)
    camera[row] = g.r[row * 3] * world[0] + g.r[row * 3 + 1] * world[1] + g.r[row * 3 + 2] * world[2] + g.t[row];
}

void distort(const double* k, double x, double y, double& xd, double& yd) {
  const double r2 = x * x + y * y;
  const double radial = 1 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2 * r2 * r2;
  xd = x * radial + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x);
  yd = y * radial + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y;
}

// Normalised undistorted coordinates of a pixel (OpenCV's fixed-point iteration, a fixed count).
void undistort_pixel(const BlobCamera& c, double u, double v, double& x, double& y) {
  const double fx = c.matrix[0], skew = c.matrix[1], cx = c.matrix[2], fy = c.matrix[4], cy = c.matrix[5];
  const double yd = (v - cy) / fy, xd = (u - cx - skew * yd) / fx;
  x = xd, y = yd;
  const double* k = c.distortions;
  for (int32_t i = 0; i < kUndistortIterations; ++i) {
    const double r2 = x * x + y * y;
    const double radial = 1 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2 * r2 * r2;
    const double dx = 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x);
    const double dy = k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
}

// A pixel coordinate as an int32 without undefined behaviour: clamped far outside any frame; false
// for NaN or infinity (a camera record of extreme values).
bool pixel_index(double v, bool round_up, int32_t& out) {
  if (!std::isfinite(v)) return false;
  v = v < -1e6 ? -1e6 : v > 1e6 ? 1e6 : v;
  out = static_cast<int32_t>(round_up ? std::ceil(v) : std::floor(v));
  return true;
}

// A status value (mm, 0.1°) without overflow.
int64_t status_value(double v) { return static_cast<int64_t>(v < -1e15 ? -1e15 : v > 1e15 ? 1e15 : v); }

double wrap_angle(double a) { return std::remainder(a, 2 * 3.14159265358979323846); }

// A world point's pixel in a camera (distortion applied) and its camera-frame point. False (pixel
// untouched) for a point behind the camera.
bool project_point(const CameraGeometry& g, const BlobCamera& camera, const double* point_world, double* pixel,
                   double* camera_point_out) {
  double p[3];
  camera_point(g, point_world, p);
  if (camera_point_out != nullptr)
    for (int i = 0; i < 3; ++i) camera_point_out[i] = p[i];
  if (!(p[2] > 1e-9)) return false;
  double xd = 0, yd = 0;
  distort(camera.distortions, p[0] / p[2], p[1] / p[2], xd, yd);
  pixel[0] = camera.matrix[0] * xd + camera.matrix[1] * yd + camera.matrix[2];
  pixel[1] = camera.matrix[4] * yd + camera.matrix[5];
  return true;
}

}  // namespace

Status root_crop(const BlobCamera& camera, int32_t camera_index, const PixelBox& trained_crop, const BlobRoot& root,
                 const float* anchor_m, float foot_row_px, PixelBox& out) {
  if (camera_index < 0 || camera_index >= kBlobRootMaxCameras)
    return make_status(StatusCode::kBadValue, "root crop (camera)", camera_index, kBlobRootMaxCameras - 1);
  const CameraGeometry g = geometry_of(camera);
  const double reference[3] = {root.crop_anchor_m[0], root.crop_anchor_m[1], root.crop_anchor_m[2]};
  const double anchor[3] = {anchor_m[0], root.crop_anchor_m[1], anchor_m[1]};
  double p_reference[2], p_anchor[2], c_reference[3], c_anchor[3];
  if (!project_point(g, camera, reference, p_reference, c_reference) || !project_point(g, camera, anchor, p_anchor, c_anchor) ||
      !(c_anchor[2] > 0.1))
    return make_status(StatusCode::kBadValue, "root crop (camera)", camera_index, -1);
  // The feet's row against the calibration's: what the camera's tilt off its calibration moves.
  double shift_y = 0;
  if (root.crops_follow_root == 2 && foot_row_px >= 0) {
    const double foot[3] = {anchor_m[0], root.foot_height_m[camera_index], anchor_m[1]};
    double p_foot[2];
    if (!project_point(g, camera, foot, p_foot, nullptr) || !std::isfinite(p_foot[1]))
      return make_status(StatusCode::kBadValue, "root crop (camera)", camera_index, -1);
    // Whole rows, and none for a row's difference: the feet's lowest row moves by one as the actor
    // steps or turns, which the root's projection already follows; a tilt moves it by several.
    shift_y = std::round(foot_row_px - p_foot[1]);
    if (std::fabs(shift_y) <= kFootStillRows) shift_y = 0;
  }
  const double scale = c_reference[2] / c_anchor[2];
  // Pixel edges (x0 - 0.5 .. x1 + 0.5) move, so the crop's size scales exactly with the depth ratio.
  const auto place = [&](double edge, int axis) { return p_anchor[axis] + scale * (edge - p_reference[axis]); };
  const double x0 = place(trained_crop.x0 - 0.5, 0), x1 = place(trained_crop.x1 + 0.5, 0);
  const double y0 = place(trained_crop.y0 - 0.5, 1) + shift_y, y1 = place(trained_crop.y1 + 0.5, 1) + shift_y;
  int32_t ex1 = 0, ey1 = 0;
  if (!pixel_index(x0 + 0.5, false, out.x0) || !pixel_index(y0 + 0.5, false, out.y0) || !pixel_index(x1 + 0.5, false, ex1) ||
      !pixel_index(y1 + 0.5, false, ey1))
    return make_status(StatusCode::kBadValue, "root crop (camera)", camera_index, -1);
  out.x1 = ex1 - 1;
  out.y1 = ey1 - 1;
  // Near a camera the moved crop can pass the image's edge: it is pushed back inside, keeping its
  // size (cut to the image when larger). Training and run time push it alike, so a tile still
  // means the same rays for the same placement.
  const auto keep_inside = [](int32_t& lo, int32_t& hi, int32_t size) {
    if (hi - lo + 1 > size) lo = 0, hi = size - 1;
    if (lo < 0) hi -= lo, lo = 0;
    if (hi > size - 1) lo -= hi - (size - 1), hi = size - 1;
  };
  if (out.x1 < out.x0 || out.y1 < out.y0) return make_status(StatusCode::kBadValue, "root crop (camera)", camera_index, -1);
  keep_inside(out.x0, out.x1, static_cast<int32_t>(camera.width_px));
  keep_inside(out.y0, out.y1, static_cast<int32_t>(camera.height_px));
  return ok_status();
}

Status root_foot_height(const BlobCamera& camera, int32_t camera_index, const float* anchor_m, float foot_row_px,
                        float& height_m) {
  const CameraGeometry g = geometry_of(camera);
  const auto row_at = [&](double h, double& row) {
    const double point[3] = {anchor_m[0], h, anchor_m[1]};
    double pixel[2];
    if (!project_point(g, camera, point, pixel, nullptr)) return false;
    row = pixel[1];
    return std::isfinite(row);
  };
  // The row falls as the height rises (image rows grow downwards) for a camera above the floor's
  // horizon; a bracket that does not hold the row says the camera cannot place it.
  double lo = -10, hi = 10, row_lo = 0, row_hi = 0;
  if (!row_at(lo, row_lo) || !row_at(hi, row_hi) || !(row_lo >= foot_row_px && foot_row_px >= row_hi))
    return make_status(StatusCode::kBadValue, "root foot row (camera)", camera_index, -1);
  for (int32_t i = 0; i < kFootHeightIterations; ++i) {
    const double mid = 0.5 * (lo + hi);
    double row = 0;
    if (!row_at(mid, row)) return make_status(StatusCode::kBadValue, "root foot row (camera)", camera_index, -1);
    (row >= foot_row_px ? lo : hi) = mid;
  }
  height_m = static_cast<float>(0.5 * (lo + hi));
  return ok_status();
}

void root_yaw_features(const RootMeasurement& measurement, float* features) {
  features[0] = 1.0f;
  for (int32_t c = 0; c < measurement.cameras; ++c) {
    features[1 + 3 * c] = measurement.width_m[c];
    features[2 + 3 * c] = measurement.bearing_rad[c];
    features[3 + 3 * c] = measurement.width_m[c] * measurement.width_m[c];
  }
}

Status measure_root(const FrameView* frames, int32_t m, const BlobCamera* cameras, const BlobRoot& root,
                    uint8_t threshold, RootMeasurement& out) {
  if (frames == nullptr) return make_status(StatusCode::kInvalidArgument, "frames");
  if (cameras == nullptr) return make_status(StatusCode::kInvalidArgument, "cameras");
  if (m < 1 || m > kMaxCameras) return make_status(StatusCode::kBadValue, "frame count m", m, kMaxCameras);
  if (threshold < 1) return make_status(StatusCode::kBelowMinimum, "threshold", threshold, 1);
  for (int32_t c = 0; c < m; ++c) {
    const FrameView& f = frames[c];
    if (f.pixels == nullptr) return name_camera(make_status(StatusCode::kInvalidArgument, "frame.pixels"), c);
    if (f.width != static_cast<int32_t>(cameras[c].width_px))
      return name_camera(make_status(StatusCode::kBadValue, "frame.width", f.width, cameras[c].width_px), c);
    if (f.height != static_cast<int32_t>(cameras[c].height_px))
      return name_camera(make_status(StatusCode::kBadValue, "frame.height", f.height, cameras[c].height_px), c);
    if (f.stride < f.width) return name_camera(make_status(StatusCode::kBelowMinimum, "frame.stride", f.stride, f.width), c);
  }
  CameraGeometry geometry[kMaxCameras];
  for (int32_t c = 0; c < m; ++c) geometry[c] = geometry_of(cameras[c]);
  double x = root.reference_root_m[0], z = root.reference_root_m[2];
  const double band_mid = 0.5 * (root.band_low_m + root.band_high_m);
  double width_px[kMaxCameras] = {};
  double plane[kMaxCameras][3] = {};  // the last pass's plane per camera: normal (x, z), offset
  int32_t window[kMaxCameras][2] = {};  // the last pass's band columns per camera
  out.cameras = m;
  for (int32_t pass = 0; pass < kPasses; ++pass) {
    double a00 = 0, a01 = 0, a11 = 0, b0 = 0, b1 = 0;
    for (int32_t c = 0; c < m; ++c) {
      const BlobCamera& cam = cameras[c];
      const FrameView& f = frames[c];
      const double high[3] = {x, root.band_high_m, z}, low[3] = {x, root.band_low_m, z}, mid[3] = {x, band_mid, z};
      double p_high[2], p_low[2], p_mid[2], depth_point[3];
      if (!project_point(geometry[c], cam, high, p_high, nullptr) || !project_point(geometry[c], cam, low, p_low, nullptr) ||
          !project_point(geometry[c], cam, mid, p_mid, depth_point))
        return make_status(StatusCode::kBadValue, "root band (camera)", c, -1);
      // Wide enough for the legs anywhere in the trained area: the arms never reach the band's rows.
      const double half = (kLegsHalfWidthM + root.area_half_m[0] + root.area_half_m[1] + root.area_margin_m) *
                          cam.matrix[0] / depth_point[2];
      int32_t row0 = 0, row1 = -1, col0 = 0, col1 = -1;
      if (!(depth_point[2] > 1e-9) || !pixel_index(p_high[1] < p_low[1] ? p_high[1] : p_low[1], true, row0) ||
          !pixel_index(p_high[1] < p_low[1] ? p_low[1] : p_high[1], false, row1) ||
          !pixel_index(p_mid[0] - half, true, col0) || !pixel_index(p_mid[0] + half, false, col1))
        return make_status(StatusCode::kBadValue, "root band (camera)", c, -1);
      row0 = row0 < 0 ? 0 : row0;
      row1 = row1 > f.height - 1 ? f.height - 1 : row1;
      col0 = col0 < 0 ? 0 : col0;
      col1 = col1 > f.width - 1 ? f.width - 1 : col1;
      if (row1 - row0 + 1 < kMinBandRows || col1 < col0) return make_status(StatusCode::kBadValue, "root band (camera)", c, -1);
      window[c][0] = col0, window[c][1] = col1;
      int64_t count = 0, sum_x = 0, sum_y = 0, width_sum = 0, rows = 0;
      for (int32_t y = row0; y <= row1; ++y) {
        const uint8_t* line = f.pixels + static_cast<int64_t>(y) * f.stride;
        int32_t first = -1, last = -1;
        for (int32_t px = col0; px <= col1; ++px) {
          if (line[px] < threshold) continue;
          if (first < 0) first = px;
          last = px;
          ++count;
          sum_x += px;
          sum_y += y;
        }
        if (first >= 0) {
          width_sum += last - first + 1;
          ++rows;
        }
      }
      if (count == 0) return make_status(StatusCode::kEmptySilhouette, "root band", c);
      width_px[c] = static_cast<double>(width_sum) / static_cast<double>(rows);
      out.rows[c] = static_cast<float>(rows);
      double rx = 0, ry = 0;
      undistort_pixel(cam, static_cast<double>(sum_x) / static_cast<double>(count),
                      static_cast<double>(sum_y) / static_cast<double>(count), rx, ry);
      // The ray's world direction, R^T (rx, ry, 1); its horizontal part spans the camera's plane.
      const double* r = geometry[c].r;
      const double dx = r[0] * rx + r[3] * ry + r[6], dz = r[2] * rx + r[5] * ry + r[8];
      const double norm = std::sqrt(dx * dx + dz * dz);
      if (!(norm > 1e-9)) return make_status(StatusCode::kNumericalFailure, "root ray (camera)", c);
      const double nx = -dz / norm, nz = dx / norm;
      const double b = nx * geometry[c].centre[0] + nz * geometry[c].centre[2];
      a00 += nx * nx, a01 += nx * nz, a11 += nz * nz, b0 += nx * b, b1 += nz * b;
      plane[c][0] = nx, plane[c][1] = nz, plane[c][2] = b;
    }
    const double det = a00 * a11 - a01 * a01;
    if (!(std::fabs(det) > 1e-6)) return make_status(StatusCode::kNumericalFailure, "root planes (parallel)", m);
    x = (a11 * b0 - a01 * b1) / det;
    z = (a00 * b1 - a01 * b0) / det;
    if (!std::isfinite(x) || !std::isfinite(z)) return make_status(StatusCode::kNumericalFailure, "root planes", m);
  }
  out.legs_m[0] = static_cast<float>(x);
  out.legs_m[1] = static_cast<float>(z);
  for (int32_t c = 0; c < m; ++c) {
    const double mid[3] = {x, band_mid, z};
    double p[3];
    camera_point(geometry[c], mid, p);
    out.width_m[c] = static_cast<float>(width_px[c] * p[2] / cameras[c].matrix[0]);
    const double* centre = geometry[c].centre;
    const double bearing = std::atan2(centre[0] - x, centre[2] - z);
    const double reference = std::atan2(centre[0] - root.reference_root_m[0], centre[2] - root.reference_root_m[2]);
    out.bearing_rad[c] = static_cast<float>(wrap_angle(bearing - reference));
    const double off_plane = plane[c][0] * x + plane[c][1] * z - plane[c][2];
    out.anchor_m[c][0] = static_cast<float>(x - off_plane * plane[c][0]);
    out.anchor_m[c][1] = static_cast<float>(z - off_plane * plane[c][1]);
    out.foot_row_px[c] = -1;
    // The feet: down from the band's lower edge, in the columns the band used, while a row still
    // shows the legs; a run that reaches the image's bottom does not show where they end.
    const FrameView& f = frames[c];
    const double low[3] = {x, root.band_low_m, z};
    double p_low[2];
    int32_t row = 0, col0 = window[c][0], col1 = window[c][1];
    if (!project_point(geometry[c], cameras[c], low, p_low, nullptr) || !pixel_index(p_low[1], false, row)) continue;
    row = row < 0 ? 0 : row;
    int32_t last = -1;
    for (; row < f.height; ++row) {
      const uint8_t* line = f.pixels + static_cast<int64_t>(row) * f.stride;
      int32_t count = 0;
      for (int32_t px = col0; px <= col1 && count < kMinFootPixels; ++px) count += line[px] >= threshold;
      if (count < kMinFootPixels) break;
      last = row;
    }
    if (last >= 0 && last < f.height - 1) out.foot_row_px[c] = static_cast<float>(last);
  }
  return ok_status();
}

Status estimate_root(const RootMeasurement& measurement, const BlobRoot& root, RootEstimate& out) {
  const int32_t count = root_yaw_feature_count(measurement.cameras);
  if (measurement.cameras < 1 || measurement.cameras > kMaxCameras ||
      root.yaw_feature_count != static_cast<uint32_t>(count))
    return make_status(StatusCode::kBadValue, "root.yaw_feature_count", root.yaw_feature_count, count);
  float features[kBlobRootMaxYawFeatures] = {};
  root_yaw_features(measurement, features);
  double yaw = 0;
  for (int32_t f = 0; f < count; ++f) yaw += static_cast<double>(root.yaw_coefficients[f]) * features[f];
  const double c = std::cos(yaw), s = std::sin(yaw);
  // The body's +X turns to (cos, -sin) and +Z to (sin, cos) in world (x, z) under a turn about +Y.
  const double ox = root.offset_body_m[0], oz = root.offset_body_m[1];
  const double x = measurement.legs_m[0] + c * ox + s * oz;
  const double z = measurement.legs_m[1] - s * ox + c * oz;
  const double dx = x - root.reference_root_m[0], dz = z - root.reference_root_m[2];
  const double bound_x = root.area_half_m[0] + root.area_margin_m, bound_z = root.area_half_m[1] + root.area_margin_m;
  const double bound_yaw = root.yaw_half_rad + root.yaw_margin_rad;
  if (!std::isfinite(yaw) || !std::isfinite(dx) || !std::isfinite(dz))
    return make_status(StatusCode::kNumericalFailure, "root estimate", measurement.cameras);
  if (!(std::fabs(dx) <= bound_x))
    return make_status(StatusCode::kOutsideTrainedArea, "root x (mm from the centre)", status_value(dx * 1e3),
                       status_value(bound_x * 1e3));
  if (!(std::fabs(dz) <= bound_z))
    return make_status(StatusCode::kOutsideTrainedArea, "root z (mm from the centre)", status_value(dz * 1e3),
                       status_value(bound_z * 1e3));
  if (!(std::fabs(yaw) <= bound_yaw))
    return make_status(StatusCode::kOutsideTrainedArea, "root yaw (0.1 deg)", status_value(yaw * 1800 / 3.14159265358979323846),
                       status_value(bound_yaw * 1800 / 3.14159265358979323846));
  out.position_m[0] = static_cast<float>(x);
  out.position_m[1] = root.pelvis_height_m;
  out.position_m[2] = static_cast<float>(z);
  out.yaw_rad = static_cast<float>(yaw);
  return ok_status();
}

}  // namespace mocap
