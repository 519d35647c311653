// Writes the binary frame stream of firmware/include/mocap/frame_stream.h (the contract with the
// runtime's stdin camera source) to stdout or a file.
#pragma once
#include <mocap/sim/renderer.h>
#include <mocap/sim/skeleton.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace mocap::sim {

/// The ground-truth pose as floats, the layout of the stream's `pose[q]` and the EXR `pose`
/// attribute: root_translation_m x y z, then for each joint of `joints` (skeleton indices, in
/// order) its local rotation quaternion w x y z. q = 3 + 4 · joints.size().
std::vector<float> pose_floats(const Pose& pose, const std::vector<int32_t>& joints);

class FrameStreamWriter {
 public:
  /// `path` "-" is stdout; any other path is written as "<path>.partial" and renamed by finish(),
  /// so an interrupted run leaves no file that looks complete. Writes the stream header with the
  /// cameras' sizes. Throws Error for more than 4 cameras (the format's limit) or an I/O error.
  FrameStreamWriter(const std::string& path, const std::vector<Camera>& cameras);
  ~FrameStreamWriter();  ///< without finish(): closes and removes the partial file
  FrameStreamWriter(const FrameStreamWriter&) = delete;
  FrameStreamWriter& operator=(const FrameStreamWriter&) = delete;

  /// One record: the images must match the cameras' sizes (mask only, nonzero = person), `pose`
  /// at most kFrameStreamMaxPoseFloats floats. Throws Error on a mismatch or a write error.
  void write(uint64_t sequence, uint64_t timestamp_ns, const std::vector<float>& pose,
             const std::vector<CameraImage>& images);
  /// Flushes, closes and (for a file) renames into place.
  void finish();

  uint64_t records_written() const { return records_; }

 private:
  void put(const void* data, size_t size);
  std::string path_;
  std::string partial_path_;
  std::FILE* file_ = nullptr;
  std::vector<std::pair<int32_t, int32_t>> sizes_;
  std::vector<uint8_t> buffer_;
  uint64_t records_ = 0;
};

}  // namespace mocap::sim
