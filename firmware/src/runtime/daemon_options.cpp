#include "mocap/runtime/daemon_options.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <type_traits>

#include "mocap/method.h"
#include "mocap/runtime/udp_output.h"

namespace mocap {

namespace {

bool parse_on_off(const std::string& key, const std::string& value, bool& out,
                  std::string& error) {
  if (value == "on" || value == "true" || value == "1") {
    out = true;
    return true;
  }
  if (value == "off" || value == "false" || value == "0") {
    out = false;
    return true;
  }
  error = "--" + key + " " + value + ": expected on or off";
  return false;
}

bool parse_double(const std::string& text, double& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (errno != 0 || end == text.c_str() || *end != '\0' || !std::isfinite(v)) return false;
  out = v;
  return true;
}

bool parse_u64(const std::string& text, uint64_t& out) {
  if (text.empty() || text[0] < '0' || text[0] > '9') return false;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
  if (errno != 0 || *end != '\0') return false;
  out = v;
  return true;
}

/// An integer option in lo..hi; the error names the key, the value and the range.
bool parse_integer_in(const std::string& key, const std::string& value, uint64_t lo, uint64_t hi,
                      uint64_t& out, std::string& error) {
  if (!parse_u64(value, out) || out < lo || out > hi) {
    error = "--" + key + " " + value + ": expected an integer in " + std::to_string(lo) + ".." +
            std::to_string(hi);
    return false;
  }
  return true;
}

/// A non-empty text option (a file name, a list of lines).
bool parse_text(const std::string& key, const std::string& value, const char* what,
                std::string& out, std::string& error) {
  if (value.empty()) {
    error = "--" + key + ": needs " + what;
    return false;
  }
  out = value;
  return true;
}

/// The row functions of the plain options: an on|off switch, an integer in Lo..Hi.
template <bool DaemonOptions::*Field>
bool set_on_off(DaemonOptions& o, const std::string& key, const std::string& value, std::string& error) {
  return parse_on_off(key, value, o.*Field, error);
}

template <auto Field, uint64_t Lo, uint64_t Hi>
bool set_integer(DaemonOptions& o, const std::string& key, const std::string& value, std::string& error) {
  uint64_t v = 0;
  if (!parse_integer_in(key, value, Lo, Hi, v, error)) return false;
  o.*Field = static_cast<std::remove_reference_t<decltype(o.*Field)>>(v);
  return true;
}

bool set_trigger(DaemonOptions& o, const std::string&, const std::string& value, std::string& error) {
  if (value == "soft") {
    o.trigger_kind = TriggerKind::kSoft;  // the rate stays: 0 (free-run) or --trigger-rate-hz
  } else if (value.rfind("soft:", 0) == 0) {
    double rate = 0;
    if (!parse_double(value.substr(5), rate) || rate < 0 || rate > 1e6) {
      error = "--trigger " + value + ": RATE_HZ must be a number in 0..1000000 (0 = free-run)";
      return false;
    }
    o.trigger_kind = TriggerKind::kSoft;
    o.trigger_rate_hz = rate;
  } else if (value.rfind("gpio-in:", 0) == 0 || value.rfind("gpio-out:", 0) == 0) {
    const bool in = value.rfind("gpio-in:", 0) == 0;
    o.trigger_line = value.substr(in ? 8 : 9);
    if (o.trigger_line.empty()) {
      error = "--trigger " + value + ": needs a line, CHIP:LINE or a line name";
      return false;
    }
    o.trigger_kind = in ? TriggerKind::kGpioIn : TriggerKind::kGpioOut;
  } else {
    error = "--trigger " + value + ": unknown trigger (soft[:RATE_HZ] | gpio-in:LINE | gpio-out:LINE)";
    return false;
  }
  o.trigger = value;
  return true;
}

bool set_camera(DaemonOptions& o, const std::string&, const std::string& value, std::string& error) {
  o.camera_devices.clear();
  if (value == "stdin") {
    o.camera_directory.clear();
    o.camera_pattern.clear();
  } else if (value.rfind("v4l2:", 0) == 0) {
    if (value.size() == 5 || value.back() == ',' || value.find(",,") != std::string::npos) {
      error = "--camera " + value + ": v4l2:DEV[,DEV...] needs one device per camera";
      return false;
    }
    o.camera_directory.clear();
    o.camera_pattern.clear();
    o.camera_devices = value.substr(5);
  } else if (value.rfind("files:", 0) == 0) {
    std::string rest = value.substr(6);
    std::string pattern;
    const size_t colon = rest.rfind(':');
    if (colon != std::string::npos && rest.find('%', colon) != std::string::npos) {
      pattern = rest.substr(colon + 1);
      rest = rest.substr(0, colon);
    }
    if (rest.empty()) {
      error = "--camera " + value + ": files:DIR needs a directory";
      return false;
    }
    o.camera_directory = rest;
    o.camera_pattern = pattern;
  } else {
    error = "--camera " + value + ": unknown camera source (stdin | files:DIR[:PATTERN] | v4l2:DEV,...)";
    return false;
  }
  o.camera = value;
  return true;
}

bool set_output(DaemonOptions& o, const std::string&, const std::string& value, std::string& error) {
  const bool udp = value.rfind("udp:", 0) == 0, vmc = value.rfind("vmc:", 0) == 0;
  if (udp || vmc) {
    std::string host;
    uint16_t port = 0;
    if (!parse_udp_destination(value.substr(4), host, port, error, udp ? "udp" : "vmc")) {
      error = "--output " + error;
      return false;
    }
  } else if (value != "stdout") {
    error = "--output " + value + ": unknown output (stdout | udp:HOST:PORT | vmc:HOST:PORT)";
    return false;
  }
  o.output = value;
  return true;
}

using SetOption = bool (*)(DaemonOptions& options, const std::string& key, const std::string& value,
                           std::string& error);

/// One row per option: its key (the long name without "--", also the config file's key), its
/// value as --help shows it (null: a flag, given on the command line without a value), its
/// --help text (lines separated by '\n'), and how it sets the record (null: --config, which only
/// parse_daemon_args handles).
struct OptionRow {
  const char* key;
  const char* value;
  const char* help;
  SetOption set;
};

const OptionRow kOptions[] = {
    {"blob", "FILE", "model blob (required)",
     [](DaemonOptions& o, const std::string& key, const std::string& v, std::string& e) {
       return parse_text(key, v, "a file name", o.blob, e);
     }},
    {"check", nullptr, "validate the blob, print its summary, exit 0 (valid) or 1",
     set_on_off<&DaemonOptions::check>},
    {"list", nullptr,
     "print the GPIO chips and lines (offset, name, direction,\n"
     "consumer) and the V4L2 devices found, exit (no --blob needed)",
     set_on_off<&DaemonOptions::list>},
    {"trigger", "soft[:RATE_HZ]|gpio-in:LINE|gpio-out:LINE",
     "what starts each exposure of the cameras (default soft):\n"
     "soft[:RATE_HZ]: a soft timer at RATE_HZ (CLOCK_MONOTONIC,\n"
     "  absolute deadlines); soft or soft:0 = free-run, one trigger\n"
     "  per frame set as fast as frames arrive\n"
     "gpio-in:LINE: slave, one trigger per rising edge on LINE from\n"
     "  an external generator, timed by the kernel (libgpiod builds)\n"
     "gpio-out:LINE: master, pulse LINE high at --trigger-rate-hz\n"
     "  for --pulse-us (libgpiod builds)\n"
     "LINE is CHIP:OFFSET, CHIP:NAME or a line NAME on any chip",
     set_trigger},
    {"trigger-rate-hz", "HZ",
     "gpio-out rate (required there); overrides soft's rate;\n"
     "gpio-in: the generator's nominal rate, so that edges more\n"
     "than 1.5 periods apart count the triggers between as missed",
     [](DaemonOptions& o, const std::string&, const std::string& v, std::string& e) {
       double rate = 0;
       if (!parse_double(v, rate) || rate <= 0 || rate > 1e6) {
         e = "--trigger-rate-hz " + v + ": expected a rate in (0, 1000000]";
         return false;
       }
       o.trigger_rate_hz = rate;
       return true;
     }},
    {"pulse-us", "US", "gpio-out pulse width (default 1000)",
     set_integer<&DaemonOptions::pulse_us, 1, 1000000>},
    {"camera", "stdin|files:DIR[:PATTERN]|v4l2:DEV[,DEV...]",
     "where the frames come from (default stdin):\n"
     "stdin: the frame stream on stdin (mocap-sim --stream;\n"
     "  firmware/include/mocap/frame_stream.h)\n"
     "files:DIR[:PATTERN]: mask files DIR/PATTERN, PATTERN with the\n"
     "  frame index then the camera index (default:\n"
     "  frame_%06d_cam%d.pgm, else .exr when this build has\n"
     "  OpenEXR); PGM is binary P5, 8 bit\n"
     "v4l2:DEV[,DEV...]: V4L2 cameras, one device per camera (GREY\n"
     "  or YUYV at the rig's size, mmap streaming); the first\n"
     "  --background-frames of the empty scene are the background,\n"
     "  a pixel differing by more than --background-threshold is\n"
     "  person; no frame for --camera-timeout-ms stops mocapd with\n"
     "  an error",
     set_camera},
    {"background-frames", "N", "v4l2: frames of the empty scene averaged (default 10)",
     set_integer<&DaemonOptions::background_frames, 1, 1000>},
    {"background-threshold", "T", "v4l2: luminance difference that is person (default 30)",
     set_integer<&DaemonOptions::background_threshold, 0, 254>},
    {"camera-timeout-ms", "MS", "v4l2: a camera silent this long has stopped (default 1000)",
     set_integer<&DaemonOptions::camera_timeout_ms, 1, 600000>},
    {"frames", "N", "stop after N triggers (default 0 = until the input ends)",
     [](DaemonOptions& o, const std::string&, const std::string& v, std::string& e) {
       if (!parse_u64(v, o.frames)) {
         e = "--frames " + v + ": expected a non-negative integer";
         return false;
       }
       return true;
     }},
    {"filter", "on|off", "constant-velocity Kalman filter on the pose (default on)",
     set_on_off<&DaemonOptions::filter>},
    {"continuity", "on|off",
     "part-knn: among silhouettes that match about alike, prefer the\n"
     "pose nearer the previous trigger's (default on)",
     set_on_off<&DaemonOptions::continuity>},
    {"smoothing-lag", "N",
     "with the filter on, each line also carries the pose of the\n"
     "trigger N before, smoothed with the frames since (\"smoothed\";\n"
     "more accurate and steadier than the live pose, N frames later;\n"
     "default 1, 0 = none)",
     [](DaemonOptions& o, const std::string&, const std::string& v, std::string& e) {
       uint64_t lag = 0;
       if (!parse_u64(v, lag) || lag > static_cast<uint64_t>(kMaxSmoothingLag)) {
         e = "--smoothing-lag " + v + ": expected 0.." + std::to_string(kMaxSmoothingLag) + " frames";
         return false;
       }
       o.smoothing_lag = static_cast<int32_t>(lag);
       return true;
     }},
    {"filter-config", "FILE",
     "the filter's settings: field=value items, comma-separated or\n"
     "one a line, # comments (measurement_std, acceleration_psd,\n"
     "max_gap_ms, smoothing_lag, smoothing_acceleration_psd; as\n"
     "mocap-tune-filter chooses them; default the firmware's)",
     [](DaemonOptions& o, const std::string&, const std::string& v, std::string& e) {
       std::ifstream in(v);
       if (!in) {
         e = "--filter-config " + v + ": cannot read the file";
         return false;
       }
       KalmanConfig c;
       std::string line;
       char reason[256];
       for (int32_t number = 1; std::getline(in, line); ++number) {
         if (!parse_kalman_line(line.c_str(), c, reason, static_cast<int32_t>(sizeof reason))) {
           e = v + ":" + std::to_string(number) + ": " + reason;
           return false;
         }
       }
       o.kalman = c;
       return true;
     }},
    {"method", "oos|image-knn|part-knn",
     "estimator (default: the blob's, chosen by the trainer;\n"
     "part-knn needs a blob with parts, e.g. mocap-train --protocol B)",
     [](DaemonOptions& o, const std::string&, const std::string& v, std::string& e) {
       EstimateMethod method = EstimateMethod::kOutOfSample;
       if (!parse_estimate_method(v.c_str(), method)) {
         e = "--method " + v + ": expected " + estimate_method_names();
         return false;
       }
       o.method = v;
       return true;
     }},
    {"sync-window-ms", "MS",
     "a frame arriving more than MS after its trigger is late\n"
     "(default: one trigger period; 100 ms for gpio-in; no time\n"
     "check when free-running)",
     [](DaemonOptions& o, const std::string&, const std::string& v, std::string& e) {
       double ms = 0;
       if (!parse_double(v, ms) || ms < 0 || ms > 1e6) {
         e = "--sync-window-ms " + v + ": expected milliseconds in 0..1000000";
         return false;
       }
       o.sync_window_ms = ms;
       return true;
     }},
    {"strobe-lines", "L0,L1,...",
     "exposure (strobe) input per camera, CHIP:LINE or NAME: a\n"
     "trigger where a camera's strobe did not rise between 1 ms\n"
     "before it and the sync window after is dropped (no_strobe)",
     [](DaemonOptions& o, const std::string& key, const std::string& v, std::string& e) {
       return parse_text(key, v, "one GPIO line per camera, comma-separated", o.strobe_lines, e);
     }},
    {"cpu", "N", "pin mocapd to CPU N (keep other work off it, e.g. isolcpus)",
     set_integer<&DaemonOptions::cpu, 0, 1023>},
    {"rt-priority", "P",
     "run the trigger loop at SCHED_FIFO priority P (1..99) with all\n"
     "memory locked (mlockall): a sleeping process otherwise wakes\n"
     "late now and then (needs root or CAP_SYS_NICE and a memlock\n"
     "limit; default 0 = the normal scheduler)",
     set_integer<&DaemonOptions::rt_priority, 0, 99>},
    {"bvh", "FILE",
     "also record the poses as a BVH file (Blender imports it;\n"
     "offsets in cm, ZXY rotations; frame time = the trigger period\n"
     "or 1/30 s), its frame count written when mocapd stops;\n"
     "with the filter on, the smoothed poses (--smoothing-lag)",
     [](DaemonOptions& o, const std::string& key, const std::string& v, std::string& e) {
       return parse_text(key, v, "a file name", o.bvh, e);
     }},
    {"output", "stdout|udp:HOST:PORT|vmc:HOST:PORT",
     "where the poses go (default stdout):\n"
     "stdout: the JSON lines\n"
     "udp:HOST:PORT: the JSON lines, one UDP datagram per line\n"
     "  (lines sent while nobody listens are lost)\n"
     "vmc:HOST:PORT: the live pose as a VMC protocol bundle (OSC over\n"
     "  UDP) per pose, in Unity's humanoid bones, for VSeeFace, Unity\n"
     "  (EVMC4U) or Blender (VMC4B), which listen on port 39539 by\n"
     "  default; the JSON lines stay on stdout. One --output only:\n"
     "  the last one given counts",
     set_output},
    {"config", "FILE",
     "options from FILE, one \"key = value\" per line (the long\n"
     "option without --; blank lines and #-comment lines ignored);\n"
     "applied where --config stands: later options override it",
     nullptr},
    {"help", nullptr, "this text",
     set_on_off<&DaemonOptions::help>},
};

const OptionRow* find_option(const std::string& key) {
  for (const OptionRow& row : kOptions)
    if (key == row.key) return &row;
  return nullptr;
}

}  // namespace

bool set_daemon_option(DaemonOptions& o, const std::string& key, const std::string& value,
                       std::string& error) {
  const OptionRow* row = find_option(key);
  if (row == nullptr) {
    error = "--" + key + ": unknown option (see mocapd --help)";
    return false;
  }
  if (row->set == nullptr) {
    error = "--" + key + ": only on the command line";
    return false;
  }
  return row->set(o, key, value, error);
}

bool load_daemon_config(const std::string& path, DaemonOptions& options, std::string& error) {
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (f == nullptr) {
    error = path + ": cannot open config file: " + std::strerror(errno);
    return false;
  }
  char buf[4096];
  int line_no = 0;
  bool ok = true;
  while (ok && std::fgets(buf, sizeof buf, f) != nullptr) {
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no) + ": ";
    std::string line = buf;
    if (!line.empty() && line.back() != '\n' && !std::feof(f)) {
      error = where + "line longer than " + std::to_string(sizeof buf - 2) + " characters";
      ok = false;
      break;
    }
    // '#' starts a comment only at the start of a line (after blanks): values such as
    // files:DIR:frame_%06d_cam%d.pgm may contain any character but a newline.
    auto trim = [](std::string s) {
      const size_t b = s.find_first_not_of(" \t\r\n");
      if (b == std::string::npos) return std::string();
      const size_t e = s.find_last_not_of(" \t\r\n");
      return s.substr(b, e - b + 1);
    };
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const size_t eq = line.find('=');
    if (eq == std::string::npos) {
      error = where + "expected key = value, got \"" + line + "\"";
      ok = false;
      break;
    }
    const std::string key = trim(line.substr(0, eq));
    const std::string value = trim(line.substr(eq + 1));
    if (key.empty()) {
      error = where + "missing key before '='";
      ok = false;
    } else if (key == "config") {
      error = where + "config: a config file cannot include another";
      ok = false;
    } else if (!set_daemon_option(options, key, value, error)) {
      error = where + error;
      ok = false;
    }
  }
  if (ok && std::ferror(f)) {
    error = path + ": read error";
    ok = false;
  }
  std::fclose(f);
  return ok;
}

bool parse_daemon_args(int argc, const char* const* argv, DaemonOptions& options,
                       std::string& error) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.size() < 3 || arg.compare(0, 2, "--") != 0) {
      error = arg + ": unexpected argument (options are --key value; see mocapd --help)";
      return false;
    }
    std::string key = arg.substr(2);
    std::string value;
    const size_t eq = key.find('=');
    const OptionRow* row = eq == std::string::npos ? find_option(key) : nullptr;
    if (eq != std::string::npos) {
      value = key.substr(eq + 1);
      key = key.substr(0, eq);
    } else if (row != nullptr && row->value == nullptr) {
      value = "on";
    } else if (i + 1 < argc) {
      value = argv[++i];
    } else {
      error = "--" + key + ": needs a value";
      return false;
    }
    // --config FILE: its keys apply at this point, so later options override the file's.
    if (key == "config") {
      if (!load_daemon_config(value, options, error)) return false;
      continue;
    }
    if (!set_daemon_option(options, key, value, error)) return false;
  }
  return true;
}

std::string daemon_usage() {
  constexpr size_t kHelpColumn = 25;  // where the help text starts, after "  --key VALUE"
  std::string text =
      "usage: mocapd --blob FILE [options]\n"
      "       mocapd --blob FILE --check\n"
      "\n"
      "Turns m silhouettes per trigger into a pose and writes one JSON line per trigger to\n"
      "stdout; at the end (input ended, --frames reached, SIGINT/SIGTERM) the counters go to\n"
      "stderr as one JSON line.\n"
      "\n";
  for (const OptionRow& row : kOptions) {
    std::string head = std::string("  --") + row.key;
    if (row.value != nullptr) head += std::string(" ") + row.value;
    text += head;
    // A long head takes a line of its own; the help then starts on the next one.
    size_t column = head.size();
    if (column + 1 > kHelpColumn) {
      text += "\n";
      column = 0;
    }
    for (const char* line = row.help; *line != '\0';) {
      const char* end = std::strchr(line, '\n');
      const size_t length = end != nullptr ? static_cast<size_t>(end - line) : std::strlen(line);
      text += std::string(kHelpColumn - column, ' ');
      text.append(line, length);
      text += "\n";
      column = 0;
      line += length + (end != nullptr ? 1 : 0);
    }
  }
  text +=
      "\n"
      "Every option may also be written --key=value; the keys are those of a config file.\n"
      "Exit codes: 0 ok, 1 runtime or blob error, 2 usage error.\n";
  return text;
}

}  // namespace mocap
