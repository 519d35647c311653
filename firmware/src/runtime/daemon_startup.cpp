#include "daemon_startup.h"

#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "mocap/runtime/udp_output.h"
#include "mocap/runtime/v4l2_camera.h"

namespace mocap {

namespace {

/// Sets `error` from a printf format and returns false, for `return fail(error, ...)`.
__attribute__((format(printf, 2, 3))) bool fail(std::string& error, const char* format, ...) {
  char text[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  error = text;
  return false;
}

bool open_model(const DaemonOptions& options, DaemonStartup& s, std::string& error) {
  char reason[320];
  Status status = s.file.open(options.blob.c_str());
  if (!status.ok()) return fail(error, "%s", status.format(reason, sizeof reason));  // names the path
  status = open_blob(s.file.data(), s.file.size(), s.blob);
  if (!status.ok())
    return fail(error, "%s: invalid blob: %s", options.blob.c_str(), status.format(reason, sizeof reason));
  s.estimator_config.filter = options.filter;
  if (!options.continuity) s.estimator_config.continuity_bits = 0.0f;
  s.estimator_config.kalman = options.kalman;  // --filter-config's, else the defaults
  if (options.smoothing_lag >= 0) s.estimator_config.kalman.smoothing_lag = options.smoothing_lag;
  // Unless told otherwise, the method the trainer chose for this blob.
  s.estimator_config.method = Estimator::default_method(s.blob);
  if (!options.method.empty()) parse_estimate_method(options.method.c_str(), s.estimator_config.method);
  s.estimator = std::make_unique<Estimator>();
  status = s.estimator->init(s.blob, s.estimator_config);
  if (!status.ok())
    return fail(error, "%s: estimator: %s", options.blob.c_str(), status.format(reason, sizeof reason));
  if (!pose_layout_from_blob(s.blob, s.layout))
    return fail(error, "%s: more active joints than the capacity %d", options.blob.c_str(), kMaxActiveJoints);
  return true;
}

bool open_v4l2_cameras(const DaemonOptions& options, DaemonStartup& s, std::string& error) {
  std::string devices[kMaxCameras];
  int32_t count = 0;
  std::string rest = options.camera_devices;
  for (;;) {
    const size_t comma = rest.find(',');
    if (count == kMaxCameras)
      return fail(error, "--camera %s: more than %d devices", options.camera.c_str(), kMaxCameras);
    devices[count++] = rest.substr(0, comma);
    if (comma == std::string::npos) break;
    rest = rest.substr(comma + 1);
  }
  if (count != s.blob.model.m)
    return fail(error, "--camera %s: %d devices, the blob %s was trained for %d cameras",
                options.camera.c_str(), count, options.blob.c_str(), s.blob.model.m);
  V4l2Config config;
  config.width = static_cast<int32_t>(s.blob.cameras[0].width_px);
  config.height = static_cast<int32_t>(s.blob.cameras[0].height_px);
  config.threshold = static_cast<uint8_t>(options.background_threshold);
  config.background_frames = static_cast<int32_t>(options.background_frames);
  config.stall_timeout_ms = static_cast<int32_t>(options.camera_timeout_ms);
  auto v4l2 = std::make_unique<V4l2CameraSource>(devices, count, config);
  if (!v4l2->open()) return fail(error, "%s", v4l2->error());
  s.source = std::move(v4l2);
  return true;
}

bool open_frame_files(const DaemonOptions& options, const MocapdExtensions& extensions,
                      DaemonStartup& s, std::string& error) {
  FrameFileReader* readers[4] = {&s.pgm_reader};
  int32_t reader_count = 1;
  for (int32_t r = 0; r < extensions.reader_count && reader_count < 4; ++r)
    readers[reader_count++] = extensions.readers[r];
  FramePattern pattern;
  int32_t reader_index = 0;
  ErrorLine line;
  if (options.camera_pattern.empty()) {
    if (!detect_frame_pattern(options.camera_directory, readers, reader_count, pattern,
                              reader_index, line))
      return fail(error, "%s", line.text);
  } else {
    if (!pattern.parse(options.camera_pattern, line)) return fail(error, "--camera: %s", line.text);
    reader_index = -1;
    for (int32_t r = 0; r < reader_count; ++r) {
      const std::string ext = readers[r]->extension();
      if (pattern.suffix.size() >= ext.size() &&
          pattern.suffix.compare(pattern.suffix.size() - ext.size(), ext.size(), ext) == 0)
        reader_index = r;
    }
    if (reader_index < 0) {
      std::string known;
      for (int32_t r = 0; r < reader_count; ++r) known += std::string(" ") + readers[r]->extension();
      return fail(error, "--camera: pattern %s: no reader for its extension (this build reads%s)",
                  options.camera_pattern.c_str(), known.c_str());
    }
  }
  auto files = std::make_unique<FileSequenceSource>(options.camera_directory, pattern,
                                                    *readers[reader_index]);
  if (!files->open()) return fail(error, "%s", files->error());
  s.source = std::move(files);
  return true;
}

/// The camera source of --camera, checked against the blob's rig (camera count, frame size).
bool open_camera_source(const DaemonOptions& options, const MocapdExtensions& extensions,
                        DaemonStartup& s, std::string& error) {
  if (!options.camera_devices.empty()) {
    if (!open_v4l2_cameras(options, s, error)) return false;
  } else if (options.camera_directory.empty()) {
    auto stream = std::make_unique<StreamCameraSource>(STDIN_FILENO, "stdin");
    if (!stream->open()) return fail(error, "%s", stream->error());
    s.source = std::move(stream);
  } else if (!open_frame_files(options, extensions, s, error)) {
    return false;
  }
  const BlobView& blob = s.blob;
  CameraSource& source = *s.source;
  if (source.camera_count() != blob.model.m)
    return fail(error, "camera source %s has %d cameras, the blob %s was trained for %d",
                source.name(), source.camera_count(), options.blob.c_str(), blob.model.m);
  for (int32_t c = 0; c < blob.model.m; ++c) {
    const int32_t rig_w = static_cast<int32_t>(blob.cameras[c].width_px);
    const int32_t rig_h = static_cast<int32_t>(blob.cameras[c].height_px);
    int32_t w = 0, h = 0;
    if (rig_w > 0 && rig_h > 0 && source.frame_size(c, w, h) && (w != rig_w || h != rig_h))
      return fail(error, "camera source %s: camera %d delivers %dx%d frames, the blob's rig camera %s is %dx%d",
                  source.name(), c, w, h, blob.cameras[c].name, rig_w, rig_h);
  }
  return true;
}

bool make_trigger(const DaemonOptions& options, const MocapdExtensions& extensions,
                  DaemonStartup& s, std::string& error) {
  if (options.trigger_kind == TriggerKind::kSoft) {
    s.trigger = std::make_unique<SoftTrigger>(options.trigger_rate_hz);
    return true;
  }
  if (extensions.make_gpio_trigger == nullptr)
    return fail(error, "--trigger %s: this mocapd was built without libgpiod", options.trigger.c_str());
  GpioTriggerConfig config;
  config.mode = options.trigger_kind == TriggerKind::kGpioOut ? GpioTriggerConfig::Mode::kOut
                                                              : GpioTriggerConfig::Mode::kIn;
  config.line = options.trigger_line;
  config.rate_hz = options.trigger_rate_hz;
  config.pulse_us = options.pulse_us;
  std::string reason;
  s.trigger = extensions.make_gpio_trigger(config, reason);
  if (!s.trigger) return fail(error, "--trigger %s: %s", options.trigger.c_str(), reason.c_str());
  return true;
}

DaemonLoopConfig loop_config(const DaemonOptions& options, const BlobView& blob) {
  DaemonLoopConfig loop;
  loop.max_triggers = options.frames;
  loop.sync.camera_count = blob.model.m;
  if (options.sync_window_ms >= 0) {
    loop.sync.window_ns = static_cast<uint64_t>(std::llround(options.sync_window_ms * 1e6));
  } else if (options.trigger_kind == TriggerKind::kGpioIn) {
    loop.sync.window_ns = 100'000'000;  // the external rate is unknown here
  } else {
    loop.sync.window_ns = period_ns_from_rate(options.trigger_rate_hz);  // 0 = free-running
  }
  for (int32_t c = 0; c < blob.model.m; ++c) {
    loop.sync.width[c] = static_cast<int32_t>(blob.cameras[c].width_px);
    loop.sync.height[c] = static_cast<int32_t>(blob.cameras[c].height_px);
  }
  return loop;
}

bool is_vmc_output(const DaemonOptions& options) { return options.output.rfind("vmc:", 0) == 0; }

bool make_output(const DaemonOptions& options, DaemonStartup& s, std::string& error) {
  if (options.output.rfind("udp:", 0) != 0) {  // stdout, also beside the VMC stream
    s.output = std::make_unique<FdPoseOutput>(STDOUT_FILENO);
    return true;
  }
  std::string host;
  uint16_t port = 0;
  std::string reason;
  auto udp = std::make_unique<UdpPoseOutput>();
  if (!parse_udp_destination(options.output.substr(4), host, port, reason) || !udp->open(host, port))
    return fail(error, "%s", reason.empty() ? udp->error() : reason.c_str());
  s.output = std::move(udp);
  return true;
}

bool add_strobe_check(const DaemonOptions& options, const MocapdExtensions& extensions,
                      uint64_t sync_window_ns, DaemonStartup& s, std::string& error) {
  if (options.strobe_lines.empty()) return true;
  if (extensions.make_strobe_check == nullptr)
    return fail(error, "--strobe-lines: this mocapd was built without libgpiod");
  GpioStrobeConfig config;
  config.lines = options.strobe_lines;
  config.camera_count = s.blob.model.m;
  config.window_ns = sync_window_ns > 0 ? sync_window_ns : 100'000'000;
  s.strobes = extensions.make_strobe_check(config, error);
  if (!s.strobes) return false;
  s.daemon->set_exposure_check(s.strobes.get());
  return true;
}

bool add_vmc_stream(const DaemonOptions& options, DaemonStartup& s, std::string& error) {
  if (!is_vmc_output(options)) return true;
  std::string host, reason;
  uint16_t port = 0;
  if (!parse_udp_destination(options.output.substr(4), host, port, reason, "vmc"))
    return fail(error, "--output %s", reason.c_str());
  if (!s.vmc.open(s.blob, host, port)) return fail(error, "%s", s.vmc.error());
  if (!s.daemon->add_pose_recorder(&s.vmc)) return fail(error, "--output %s: no recorder slot left", options.output.c_str());
  return true;
}

bool add_bvh_recording(const DaemonOptions& options, DaemonStartup& s, std::string& error) {
  if (options.bvh.empty()) return true;
  const double frame_time_s = options.trigger_rate_hz > 0 ? 1.0 / options.trigger_rate_hz : 1.0 / 30;
  // With the filter's smoothing on, a recording takes the smoothed poses (it can wait).
  if (!s.bvh.open(options.bvh.c_str(), s.blob, frame_time_s, options.filter ? s.estimator_config.kalman.smoothing_lag : 0))
    return fail(error, "%s", s.bvh.error());
  if (!s.daemon->add_pose_recorder(&s.bvh)) return fail(error, "--bvh %s: no recorder slot left", options.bvh.c_str());
  return true;
}

void print_summary(const DaemonOptions& options, const DaemonStartup& s) {
  const ModelView& model = s.blob.model;
  char vmc_note[64] = "";
  if (is_vmc_output(options))
    std::snprintf(vmc_note, sizeof vmc_note, " (%zu-byte bundles, JSON lines on stdout)", s.vmc.bundle_size());
  std::fprintf(stderr,
               "mocapd: blob %s (n=%d m=%d d=%d P=%d k=%d k_out=%d), method %s%s, camera %s, trigger %s, "
               "filter %s, continuity %s, smoothing lag %d, output %s%s\n",
               options.blob.c_str(), model.n, model.m, model.d, model.pose_dim, model.k, model.k_out,
               estimate_method_name(s.estimator_config.method),
               options.method.empty() ? " (the blob's default)" : "", options.camera.c_str(),
               options.trigger.c_str(), options.filter ? "on" : "off",
               s.estimator_config.continuity_bits > 0.0f ? "on" : "off",
               options.filter ? static_cast<int>(s.estimator_config.kalman.smoothing_lag) : 0,
               options.output.c_str(), vmc_note);
}

bool apply_realtime(const DaemonOptions& options, std::string& error) {
  if (options.cpu >= 0) {
    cpu_set_t cpus;
    CPU_ZERO(&cpus);
    CPU_SET(options.cpu, &cpus);
    if (sched_setaffinity(0, sizeof cpus, &cpus) != 0)
      return fail(error, "--cpu %d: sched_setaffinity: %s", options.cpu, std::strerror(errno));
  }
  if (options.rt_priority > 0) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
      return fail(error, "--rt-priority %d: mlockall: %s (raise the memlock limit)", options.rt_priority,
                  std::strerror(errno));
    sched_param param{};
    param.sched_priority = options.rt_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &param) != 0)
      return fail(error, "--rt-priority %d: sched_setscheduler: %s (needs root or CAP_SYS_NICE)",
                  options.rt_priority, std::strerror(errno));
  }
  return true;
}

}  // namespace

bool start_daemon(const DaemonOptions& options, const MocapdExtensions& extensions,
                  DaemonStartup& s, std::string& error) {
  if (!open_model(options, s, error) || !open_camera_source(options, extensions, s, error) ||
      !make_trigger(options, extensions, s, error) || !make_output(options, s, error))
    return false;
  const DaemonLoopConfig loop = loop_config(options, s.blob);
  s.daemon = std::make_unique<Daemon>(*s.trigger, *s.source, *s.estimator, s.layout, *s.output, loop);
  if (!add_strobe_check(options, extensions, loop.sync.window_ns, s, error) ||
      !add_vmc_stream(options, s, error) || !add_bvh_recording(options, s, error))
    return false;
  print_summary(options, s);
  return apply_realtime(options, error);
}

}  // namespace mocap
