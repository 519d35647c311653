// The mocapd daemon (DESIGN §7): the per-trigger loop
//   trigger → frames (sync) → estimator → one JSON line,
// `--check` for a blob, and mocapd_main, which parses the options (daemon_options.h), starts up
// and runs the loop. The sources are split by concern: daemon_options.cpp, daemon_check.cpp,
// daemon_startup.cpp, daemon_loop.cpp and daemon_main.cpp. Start-up (option parsing, opening the
// blob and the sources) may allocate and use std::string; from the first trigger on, the loop
// allocates nothing — proved by tests/firmware/test_runtime_alloc.cpp.
#pragma once
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "mocap/estimator.h"
#include "mocap/runtime/bvh_recorder.h"
#include "mocap/runtime/camera.h"
#include "mocap/runtime/camera_moved.h"
#include "mocap/runtime/counters.h"
#include "mocap/runtime/daemon_options.h"
#include "mocap/runtime/output.h"
#include "mocap/runtime/strobe_gpio.h"
#include "mocap/runtime/sync.h"
#include "mocap/runtime/trigger.h"
#include "mocap/runtime/trigger_gpio.h"

namespace mocap {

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
  CameraMovedConfig camera_moved;
  /// Where the one-line "camera moved" warnings go (stderr); -1 = counted only.
  int warning_fd = 2;
};

/// The loop. Every collaborator is built at start-up by the caller and not owned; the Estimator
/// must be initialised. The object itself holds the frame set, the estimate, the line buffer and
/// the counters with their per-camera residual histograms (~105 kB): allocate it once at start-up,
/// not on a small stack.
class Daemon {
 public:
  Daemon(Trigger& trigger, CameraSource& source, Estimator& estimator, const PoseLayout& layout,
         PoseOutput& output, const DaemonLoopConfig& config);

  /// Handles triggers until the input ends, max_triggers is reached (counting across calls),
  /// `*stop` becomes nonzero (checked between triggers and whenever a blocking call is
  /// interrupted), or something fails. May be called again to continue. Never allocates.
  [[nodiscard]] DaemonExit run(const volatile std::sig_atomic_t* stop);
  /// Every pose is also handed to each recorder added (not owned; up to kMaxPoseRecorders: the
  /// BVH file and the VMC stream). A recorder that fails is counted in output_errors and not
  /// called again; the JSON lines go on. False when all slots are taken.
  [[nodiscard]] bool add_pose_recorder(PoseRecorder* recorder);
  /// Before estimating, every matched trigger is checked by `check` (not owned; null = none):
  /// a camera whose exposure did not fire drops the trigger as "no_strobe".
  void set_exposure_check(ExposureCheck* check) { exposure_ = check; }
  [[nodiscard]] const RuntimeCounters& counters() const { return counters_; }
  [[nodiscard]] const char* error() const { return error_.text; }

 private:
  void emit(const char* line, size_t length);
  /// A pose's per-camera residuals into the counters and the camera-moved watch (one stderr line
  /// when an episode starts).
  void watch_cameras(const TriggerEvent& trigger);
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
  CameraMovedWatch camera_moved_;
  ErrorLine error_;
  bool has_last_trigger_ = false;
  uint64_t last_trigger_sequence_ = 0;
  bool output_failed_ = false;
  static constexpr int32_t kMaxPoseRecorders = 2;
  PoseRecorder* recorders_[kMaxPoseRecorders] = {};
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
  std::unique_ptr<Trigger> (*make_gpio_trigger)(const GpioTriggerConfig& config,
                                                std::string& error) = nullptr;
  /// `--list` (mocap_runtime_gpio: mocap/runtime/device_list.h); null where libgpiod is absent.
  int (*list_devices)(std::FILE* out, std::FILE* err) = nullptr;
  /// `--strobe-lines` (mocap_runtime_gpio: mocap/runtime/strobe_gpio.h); null with `error`.
  std::unique_ptr<ExposureCheck> (*make_strobe_check)(const GpioStrobeConfig& config,
                                                      std::string& error) = nullptr;
  /// Called once start-up is done, right before the loop waits for its first trigger, and right
  /// after the loop returns (null = none): the zero-allocation tests count between the two.
  void (*before_first_trigger)() = nullptr;
  void (*after_last_trigger)() = nullptr;
};

/// The whole of mocapd: parse, check or start up, install SIGINT/SIGTERM handlers, run, print
/// the counters to stderr as one JSON line. Returns the exit code (0 ok, 1 runtime error,
/// 2 usage).
int mocapd_main(int argc, const char* const* argv, const MocapdExtensions& extensions = {});

}  // namespace mocap
