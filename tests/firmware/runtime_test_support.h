// Test support for the runtime (mocapd) tests: frame streams and PGM files in memory and on disk,
// a temporary directory, a scripted camera source for the sync, and running the mocapd binary.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mocap/runtime/camera.h"
#include "synthetic_model.h"

namespace mocap::test {

/// One record of a frame stream: sequence, timestamp, optional ground-truth pose, m masks.
struct StreamRecord {
  uint64_t sequence = 0;
  uint64_t timestamp_ns = 0;
  std::vector<float> pose;
  std::vector<Mask> masks;
};

/// The bytes of a whole frame stream (frame_stream.h): header from the first record's masks.
std::vector<uint8_t> frame_stream_bytes(const std::vector<StreamRecord>& records);
/// The bar scene (synthetic_model.h) at `angle_rad` as a stream record.
StreamRecord bar_record(uint64_t sequence, double angle_rad);

/// The bytes of a binary PGM (P5, maxval 255) of a mask.
std::vector<uint8_t> pgm_bytes(const Mask& mask, const char* comment = nullptr);

/// A fresh directory under $TMPDIR (or /tmp), removed with its files by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  /// Writes `bytes` to path()/name and returns the full path.
  std::string write(const std::string& name, const std::vector<uint8_t>& bytes) const;
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/// Writes `bytes` to `path`; throws std::runtime_error when it cannot.
void write_file_bytes(const std::string& path, const std::vector<uint8_t>& bytes);
/// `count` frame sets of the two-bar scene (synthetic_model.h), both angles sweeping inside
/// 0.1..1.5 rad for up to 50 frames, as PGM files DIR/frame_%06d_cam%d.pgm.
void write_two_bar_frames(const std::string& dir, int32_t count);
std::vector<uint8_t> read_file_bytes(const std::string& path);
std::vector<std::string> read_lines(const std::string& path);

/// A camera source that replays a script: per camera, a queue of frames (sequence, timestamp,
/// size). Each frame's pixels are one byte buffer per camera. For testing the sync, which must
/// not care where frames come from.
class ScriptedSource final : public CameraSource {
 public:
  struct Entry {
    uint64_t sequence = 0;
    uint64_t timestamp_ns = 0;
    int32_t width = 4;
    int32_t height = 4;
  };
  explicit ScriptedSource(std::vector<std::vector<Entry>> per_camera);
  const char* name() const override { return "script"; }
  int32_t camera_count() const override { return static_cast<int32_t>(script_.size()); }
  PullResult next_frames(const bool* advance, FrameSet& frames) override;
  const char* error() const override { return ""; }
  uint64_t frames_delivered() const override { return delivered_; }
  bool frame_size(int32_t, int32_t&, int32_t&) const override { return false; }  // varies by entry
  /// Frames camera c has delivered.
  size_t position(int32_t camera) const { return cursor_[camera]; }

 private:
  std::vector<std::vector<Entry>> script_;
  std::vector<size_t> cursor_;
  std::vector<uint8_t> pixels_;
  uint64_t delivered_ = 0;
};

/// A UDP socket bound to 127.0.0.1 on a free port, the other end of `--output udp:`. Throws
/// std::runtime_error when the socket cannot be set up.
class UdpReceiver {
 public:
  UdpReceiver();
  ~UdpReceiver();
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;
  uint16_t port() const { return port_; }
  /// The next datagram, or "" after timeout_ms.
  std::string next(int timeout_ms = 2000) const;

 private:
  int fd_ = -1;
  uint16_t port_ = 0;
};

/// The result of running a program to completion.
struct ProcessResult {
  int exit_code = -1;  ///< -1 when it did not exit normally
  std::string out, err;
};
/// Runs mocapd (MOCAPD_PATH, through MOCAPD_EMULATOR when cross-compiled) with `args`, feeding
/// `stdin_bytes` (may be empty: /dev/null), and captures stdout and stderr.
ProcessResult run_mocapd(const std::vector<std::string>& args,
                         const std::vector<uint8_t>& stdin_bytes = {});
/// The argv prefix that runs mocapd (emulator words, then the binary).
std::vector<std::string> mocapd_command();

/// Splits text into lines without the '\n'.
std::vector<std::string> split_lines(const std::string& text);
/// The number after "\"key\":" in a JSON line (first occurrence), or NaN when absent.
double json_number(const std::string& line, const std::string& key);
/// The string value of "\"key\":\"…\"" (first occurrence), or "" when absent.
std::string json_string(const std::string& line, const std::string& key);
/// The numbers of the array after "\"key\":[" (first occurrence).
std::vector<double> json_array(const std::string& line, const std::string& key);

}  // namespace mocap::test
