// mocapd's start-up (private to mocap_runtime): everything the options ask for, built before the
// first trigger and owned by one record, so that mocapd_main (daemon_main.cpp) only runs the
// loop and reports. Start-up may allocate; the loop it builds does not.
#pragma once
#include <memory>
#include <string>

#include "mocap/blob.h"
#include "mocap/estimator.h"
#include "mocap/runtime/daemon.h"
#include "mocap/runtime/vmc_output.h"

namespace mocap {

/// What start_daemon builds. Members are destroyed in reverse order, so the loop goes first and
/// the mapped blob, which the estimator reads in place, last.
struct DaemonStartup {
  MappedFile file;
  BlobView blob;
  EstimatorConfig estimator_config;
  std::unique_ptr<Estimator> estimator;
  PoseLayout layout;
  PgmFrameReader pgm_reader;
  std::unique_ptr<CameraSource> source;
  std::unique_ptr<Trigger> trigger;
  std::unique_ptr<PoseOutput> output;
  std::unique_ptr<ExposureCheck> strobes;
  BvhRecorder bvh;
  VmcOutput vmc;
  std::unique_ptr<Daemon> daemon;
};

/// Opens the blob, the estimator, the camera source, the trigger, the output (and the VMC
/// stream), the strobe check and the BVH recording of `options`, checks them against each other (camera count, frame size),
/// prints the one-line summary to stderr, and applies the real-time settings (--cpu,
/// --rt-priority) last, so that a page fault or a late wake-up cannot land in the loop. False with
/// a one-line `error` (without the "mocapd: " prefix).
[[nodiscard]] bool start_daemon(const DaemonOptions& options, const MocapdExtensions& extensions,
                                DaemonStartup& out, std::string& error);

}  // namespace mocap
