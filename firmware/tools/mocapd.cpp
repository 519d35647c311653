// mocapd: the motion-capture daemon. All logic is in mocap_runtime (mocap/runtime/daemon.h);
// this file only adds the file formats the build has.
#include "mocap/runtime/daemon.h"

#ifdef MOCAP_HAVE_EXR
#include "mocap/runtime/camera_exr.h"
#endif

int main(int argc, char** argv) {
#ifdef MOCAP_HAVE_EXR
  mocap::ExrFrameReader exr_reader;
  mocap::FrameFileReader* readers[] = {&exr_reader};
  return mocap::mocapd_main(argc, argv, readers, 1);
#else
  return mocap::mocapd_main(argc, argv);
#endif
}
