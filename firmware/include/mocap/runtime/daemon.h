// The mocapd daemon (DESIGN §7): options, start-up, and the per-trigger loop
//   trigger → frames (sync) → estimator → one JSON line,
// plus `--check` for a blob. Start-up (option parsing, opening the blob and the sources) may
// allocate and use std::string; from the first trigger on, the loop allocates nothing — proved by
// tests/firmware/test_runtime_alloc.cpp.
#pragma once
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "mocap/estimator.h"
#include "mocap/runtime/bvh_recorder.h"
#include "mocap/runtime/camera.h"
#include "mocap/runtime/counters.h"
#include "mocap/runtime/output.h"
#include "mocap/runtime/strobe_gpio.h"
#include "mocap/runtime/sync.h"
#include "mocap/runtime/trigger.h"

namespace mocap {

enum class TriggerKind : uint8_t { kSoft, kGpioIn, kGpioOut };

/// Every mocapd option as a plain record. Each field is set by one key — the option's long name
/// without dashes — through set_daemon_option(), so a config file (issue 5) maps onto the same
/// keys as the command line.
struct DaemonOptions {
  std::string blob;                ///< key "blob": model file (required)
  bool check = false;              ///< key "check": validate the blob, print its summary, exit
  std::string trigger = "soft";    ///< key "trigger": soft[:RATE_HZ] | gpio-in:LINE | gpio-out:LINE
  TriggerKind trigger_kind = TriggerKind::kSoft;  ///< parsed from trigger
  std::string trigger_line;        ///< parsed from trigger: gpio CHIP:LINE or a line name
  double trigger_rate_hz = 0;      ///< from soft:RATE_HZ or key "trigger-rate-hz"; soft: 0 =
                                   ///< free-running; gpio-out: required
  uint32_t pulse_us = 1000;        ///< key "pulse-us": gpio-out pulse width
  std::string camera = "stdin";    ///< key "camera": stdin | files:DIR[:PATTERN]
  std::string camera_directory;    ///< parsed from camera "files:DIR"
  std::string camera_pattern;      ///< parsed from camera; "" = detect frame_%06d_cam%d.{pgm,exr}
  std::string camera_devices;      ///< parsed from camera "v4l2:DEV0,DEV1,..." (v4l2_camera.h)
  uint32_t background_threshold = 30;  ///< key "background-threshold": v4l2 luminance difference
  uint32_t background_frames = 10;     ///< key "background-frames": v4l2 frames averaged at start
  uint32_t camera_timeout_ms = 1000;   ///< key "camera-timeout-ms": v4l2 stall = camera stopped
  uint64_t frames = 0;             ///< key "frames": stop after N triggers; 0 = until input ends
  bool filter = true;              ///< key "filter": on | off
  bool continuity = true;          ///< key "continuity": on | off, part-knn's continuity prior
  /// key "smoothing-lag": frames of delay of the smoothed pose each line also carries
  /// (KalmanConfig::smoothing_lag; 0 = none); only with the filter on
  int32_t smoothing_lag = KalmanConfig{}.smoothing_lag;
                                   ///< (EstimatorConfig::continuity_bits; off = 0)
  std::string output = "stdout";   ///< key "output": stdout | udp:HOST:PORT
  double sync_window_ms = -1;      ///< key "sync-window-ms": late-frame window; <0 = auto
                                   ///< (one trigger period; 100 ms for gpio-in; no time check
                                   ///< when free-running)
  std::string method;  ///< key "method": out-of-sample | image-knn | part-knn; empty = the blob's default
  std::string bvh;                 ///< key "bvh": record the poses as a BVH file; "" = none
  std::string strobe_lines;        ///< key "strobe-lines": exposure inputs L0,L1,... one per
                                   ///< camera (strobe_gpio.h); "" = not checked
  int32_t cpu = -1;                ///< key "cpu": pin mocapd to this CPU; -1 = not pinned
  int32_t rt_priority = 0;         ///< key "rt-priority": SCHED_FIFO priority 1..99 and all memory
                                   ///< locked (mlockall); 0 = the normal scheduler
  bool help = false;               ///< key "help"
  bool list = false;               ///< key "list": print GPIO chips/lines and video devices, exit
};

/// Sets one option by key. False with a one-line `error` naming the key and the value.
[[nodiscard]] bool set_daemon_option(DaemonOptions& options, const std::string& key,
                                     const std::string& value, std::string& error);
/// Reads a config file: "key = value" lines with the keys of set_daemon_option (blank lines and
/// lines starting with '#' are skipped), applied in order. False with `error` = "FILE:LINE: ...".
[[nodiscard]] bool load_daemon_config(const std::string& path, DaemonOptions& options,
                                      std::string& error);
/// Parses argv ("--key value", "--key=value", flags "--check" / "--help"; "--config FILE" loads
/// FILE at that point). False with `error`.
[[nodiscard]] bool parse_daemon_args(int argc, const char* const* argv, DaemonOptions& options,
                                     std::string& error);
/// The --help text: every option, its values and default.
std::string daemon_usage();

/// Validates the blob at `path` (read-only mmap) and writes its summary to `out`, or the one-line
/// reason to `err`. Returns the process exit code: 0 valid, 1 invalid or unreadable.
int check_blob(const char* path, std::FILE* out, std::FILE* err);

/// Why run() returned.
enum class DaemonExit : uint8_t {
  kInputEnded,     ///< the camera source (or trigger) is exhausted
  kFrameLimit,     ///< the configured number of triggers was handled
  kStopRequested,  ///< the stop flag was set (SIGINT/SIGTERM)
  kError,          ///< a source, trigger or output failed: error() says why
};

struct DaemonLoopConfig {
  uint64_t max_triggers = 0;  ///< 0 = no limit
  SyncConfig sync;
};

/// The loop. Every collaborator is built at start-up by the caller and not owned; the Estimator
/// must be initialised. The object itself holds the frame set, the estimate, the line buffer and
/// the counters (~30 kB): allocate it once at start-up, not on a small stack.
class Daemon {
 public:
  Daemon(Trigger& trigger, CameraSource& source, Estimator& estimator, const PoseLayout& layout,
         PoseOutput& output, const DaemonLoopConfig& config);

  /// Handles triggers until the input ends, max_triggers is reached (counting across calls),
  /// `*stop` becomes nonzero (checked between triggers and whenever a blocking call is
  /// interrupted), or something fails. May be called again to continue. Never allocates.
  [[nodiscard]] DaemonExit run(const volatile std::sig_atomic_t* stop);
  /// Every pose is also handed to `recorder` (not owned; null = none), e.g. the BVH file. A
  /// recorder that fails is counted in output_errors and not called again; the JSON lines go on.
  void set_pose_recorder(PoseRecorder* recorder) { recorder_ = recorder; }
  /// Before estimating, every matched trigger is checked by `check` (not owned; null = none):
  /// a camera whose exposure did not fire drops the trigger as "no_strobe".
  void set_exposure_check(ExposureCheck* check) { exposure_ = check; }
  [[nodiscard]] const RuntimeCounters& counters() const { return counters_; }
  [[nodiscard]] const char* error() const { return error_.text; }

 private:
  void emit(const char* line, size_t length);
  /// One trigger: sync, estimate, one line. False (with `exit`) when the run must end.
  [[nodiscard]] bool handle_trigger(const TriggerEvent& trigger,
                                    const volatile std::sig_atomic_t* stop, DaemonExit& exit);

  Trigger& trigger_;
  CameraSource& source_;
  Estimator& estimator_;
  const PoseLayout& layout_;
  PoseOutput& output_;
  DaemonLoopConfig config_;
  FrameSync sync_;
  FrameSet frames_;
  Estimate estimate_;
  RuntimeCounters counters_;
  ErrorLine error_;
  bool has_last_trigger_ = false;
  uint64_t last_trigger_sequence_ = 0;
  bool output_failed_ = false;
  PoseRecorder* recorder_ = nullptr;
  ExposureCheck* exposure_ = nullptr;
  char line_[kPoseLineCapacity] = {};
};

/// What the executable adds to the runtime library, from optional targets.
struct MocapdExtensions {
  /// File formats for `--camera files:` beside PGM (not owned): the host's EXR reader.
  FrameFileReader* const* readers = nullptr;
  int32_t reader_count = 0;
  /// Builds the gpio-in / gpio-out trigger (mocap_runtime_gpio); null where libgpiod is absent.
  /// Returns null with `error` set when the trigger cannot be set up.
  std::unique_ptr<Trigger> (*make_gpio_trigger)(const DaemonOptions& options,
                                                std::string& error) = nullptr;
  /// `--list` (mocap_runtime_gpio: mocap/runtime/device_list.h); null where libgpiod is absent.
  int (*list_devices)(std::FILE* out, std::FILE* err) = nullptr;
  /// `--strobe-lines` (mocap_runtime_gpio): opened for `camera_count` cameras; null with `error`.
  std::unique_ptr<ExposureCheck> (*make_strobe_check)(const DaemonOptions& options,
                                                      int32_t camera_count, uint64_t window_ns,
                                                      std::string& error) = nullptr;
};

/// The whole of mocapd: parse, check or start up, install SIGINT/SIGTERM handlers, run, print
/// the counters to stderr as one JSON line. Returns the exit code (0 ok, 1 runtime error,
/// 2 usage).
int mocapd_main(int argc, const char* const* argv, const MocapdExtensions& extensions = {});

}  // namespace mocap
