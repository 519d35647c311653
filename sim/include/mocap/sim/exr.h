// One camera's rendered frame as an OpenEXR file, with the camera and the pose in its header.
//
// Channels (scanline, ZIP): `mask` HALF (1 = person, 0 = background), optional `depth` FLOAT
// (camera-frame z in metres, 0 = background), optional `part` UINT (body-part id, 0 = background).
// Header attributes:
//   camera_name        string
//   sequence           int      frame sequence number
//   timestamp_ns       double   simulated CLOCK_MONOTONIC time of the frame (ns)
//   camera_from_world  m44d     in Imath's row-vector convention (p_camera = p_world · M, i.e. the
//                               transpose of the column-vector matrix; translation in the last row)
//   intrinsics         m33d     K, in the same (transposed) convention as camera_from_world
//   distortion         floatvector  k1 k2 p1 p2 k3
//   pose               floatvector  the pose_floats() layout (frame_stream_writer.h)
//   pose_joints        stringvector the joints whose rotations `pose` holds, in order
//   part_names         stringvector index = part id (only with the part channel)
// Files are written to "<path>.partial" and renamed, so a file under its final name is complete.
#pragma once
#include <mocap/sim/camera.h>
#include <mocap/sim/renderer.h>

#include <cstdint>
#include <string>
#include <vector>

namespace mocap::sim {

struct ExrFrame {
  Camera camera;                     ///< name, size, intrinsics, distortion, camera_from_world
  int32_t sequence = 0;
  double timestamp_ns = 0;
  std::vector<float> pose;
  std::vector<std::string> pose_joints;
  std::vector<std::string> part_names;
  CameraImage image;                 ///< mask 0/255; depth_m and part empty when absent from the file
};

/// Writes `frame` to `path` atomically (temp file + rename). Throws Error "PATH: what".
void write_exr(const std::string& path, const ExrFrame& frame);

/// The file of camera `camera` (rig order) for frame `frame` in a directory of frames:
/// DIR/frame_NNNNNN_camC.exr. mocap-sim writes it; mocap-train --frames reads it.
std::string exr_frame_path(const std::string& dir, int32_t frame, size_t camera);

/// Reads a file written by write_exr. Throws Error "PATH: what" for a missing, corrupt, truncated
/// or foreign file (one without the mask channel or the camera attributes).
ExrFrame read_exr(const std::string& path);

}  // namespace mocap::sim
