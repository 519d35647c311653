// mocapd: the motion-capture daemon. All logic is in mocap_runtime (mocap/runtime/daemon.h);
// this file only adds what the optional targets of this build bring (EXR files, GPIO triggers).
#include "mocap/runtime/daemon.h"

#ifdef MOCAP_HAVE_EXR
#include "mocap/runtime/camera_exr.h"
#endif
#ifdef MOCAP_HAVE_GPIOD
#include "mocap/runtime/device_list.h"
#include "mocap/runtime/strobe_gpio.h"
#include "mocap/runtime/trigger_gpio.h"
#endif

int main(int argc, char** argv) {
  mocap::MocapdExtensions extensions;
#ifdef MOCAP_HAVE_EXR
  mocap::ExrFrameReader exr_reader;
  mocap::FrameFileReader* readers[] = {&exr_reader};
  extensions.readers = readers;
  extensions.reader_count = 1;
#endif
#ifdef MOCAP_HAVE_GPIOD
  extensions.make_gpio_trigger = mocap::make_gpio_trigger;
  extensions.list_devices = mocap::list_devices;
  extensions.make_strobe_check = mocap::make_strobe_check;
#endif
  return mocap::mocapd_main(argc, argv, extensions);
}
