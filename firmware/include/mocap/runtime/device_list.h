// `mocapd --list`: what a rig's wiring can be checked against before a run — every GPIO chip
// (name, label) with its lines (offset, name, direction, used and by which consumer), through
// libgpiod v1.6, and every V4L2 device /dev/video* (driver, card, whether it captures and
// streams). Part of mocap_runtime_gpio; start-up only (allocates freely).
#pragma once
#include <cstdio>

namespace mocap {

/// Prints the list to `out`. Returns the exit code: 0, also when there is nothing to list (that is
/// reported in the text); 1 when a chip or device that exists cannot be read (named on `err`).
int list_devices(std::FILE* out, std::FILE* err);

}  // namespace mocap
