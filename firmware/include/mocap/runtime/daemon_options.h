// mocapd's options (DESIGN §7): one plain record, filled from the command line and from a config
// file through one table of options (daemon_options.cpp), which also writes the --help text.
// Start-up code only: parsing allocates (std::string).
#pragma once
#include <cstdint>
#include <string>

#include "mocap/kalman.h"

namespace mocap {

enum class TriggerKind : uint8_t { kSoft, kGpioIn, kGpioOut };

/// Every mocapd option as a plain record. Each field is set by one key — the option's long name
/// without dashes — through set_daemon_option(), so a config file maps onto the same keys as the
/// command line.
struct DaemonOptions {
  std::string blob;                ///< key "blob": model file (required)
  bool check = false;              ///< key "check": validate the blob, print its summary, exit
  std::string trigger = "soft";    ///< key "trigger": soft[:RATE_HZ] | gpio-in:LINE | gpio-out:LINE
  TriggerKind trigger_kind = TriggerKind::kSoft;  ///< parsed from trigger
  std::string trigger_line;        ///< parsed from trigger: gpio CHIP:LINE or a line name
  double trigger_rate_hz = 0;      ///< from soft:RATE_HZ or key "trigger-rate-hz"; soft: 0 =
                                   ///< free-running; gpio-out: required
  uint32_t pulse_us = 1000;        ///< key "pulse-us": gpio-out pulse width
  std::string camera = "stdin";    ///< key "camera": stdin | files:DIR[:PATTERN] | v4l2:DEV,...
  std::string camera_directory;    ///< parsed from camera "files:DIR"
  std::string camera_pattern;      ///< parsed from camera; "" = detect frame_%06d_cam%d.{pgm,exr}
  std::string camera_devices;      ///< parsed from camera "v4l2:DEV0,DEV1,..." (v4l2_camera.h)
  uint32_t background_threshold = 30;  ///< key "background-threshold": v4l2 luminance difference
  uint32_t background_frames = 10;     ///< key "background-frames": v4l2 frames averaged at start
  uint32_t camera_timeout_ms = 1000;   ///< key "camera-timeout-ms": v4l2 stall = camera stopped
  uint64_t frames = 0;             ///< key "frames": stop after N triggers; 0 = until input ends
  bool filter = true;              ///< key "filter": on | off
  bool continuity = true;          ///< key "continuity": on | off, part-knn's continuity prior
                                   ///< (EstimatorConfig::continuity_bits; off = 0)
  /// key "smoothing-lag": frames of delay of the smoothed pose each line also carries
  /// (KalmanConfig::smoothing_lag; 0 = none), over --filter-config's; -1 = not given (the filter
  /// config's, by default 1); only with the filter on
  int32_t smoothing_lag = -1;
  /// key "filter-config": the filter's settings, read from FILE when the option is parsed
  /// (field=value items as mocap-eval and mocap-tune-filter take them: kalman.h's
  /// parse_kalman_line); the defaults without it
  KalmanConfig kalman;
  std::string output = "stdout";   ///< key "output": stdout | udp:HOST:PORT | vmc:HOST:PORT (VMC
                                   ///< bundles; the JSON lines on stdout)
  double sync_window_ms = -1;      ///< key "sync-window-ms": late-frame window; <0 = auto
                                   ///< (one trigger period; 100 ms for gpio-in; no time check
                                   ///< when free-running)
  std::string method;  ///< key "method": oos | image-knn | part-knn (method.h); "" = the blob's default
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
/// Parses argv ("--key value", "--key=value", flags "--check" / "--list" / "--help";
/// "--config FILE" loads FILE at that point). False with `error`.
[[nodiscard]] bool parse_daemon_args(int argc, const char* const* argv, DaemonOptions& options,
                                     std::string& error);
/// The --help text: every option, its values and default.
std::string daemon_usage();

}  // namespace mocap
