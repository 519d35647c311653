// The EXR mask reader for `mocapd --camera files:DIR` on the host (target mocap_runtime_exr, built
// only when OpenEXR is found and MOCAP_FIRMWARE_ONLY is off: OpenEXR is not a firmware dependency).
// Reads the files mocap-sim writes (sim/include/mocap/sim/exr.h): scanline, a HALF channel named
// "mask", 1 = person; a value >= 0.5 becomes 255. It does not depend on sim/.
//
// Unlike the PGM reader, OpenEXR allocates inside every read (decompression, header parsing): the
// EXR source is a host simulation convenience and outside the zero-allocation guarantee.
#pragma once
#include <memory>

#include "mocap/runtime/camera.h"

namespace mocap {

class ExrFrameReader final : public FrameFileReader {
 public:
  [[nodiscard]] const char* extension() const override { return ".exr"; }
  [[nodiscard]] bool read_size(const char* path, int32_t& width, int32_t& height,
                               ErrorLine& error) override;
  [[nodiscard]] bool read_mask(const char* path, int32_t width, int32_t height, uint8_t* pixels,
                               ErrorLine& error) override;

 private:
  std::unique_ptr<float[]> mask_;  ///< the largest frame read so far
  size_t mask_pixels_ = 0;
};

}  // namespace mocap
