#include "mocap/runtime/camera_exr.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>

#include <exception>

namespace mocap {

// OpenEXR reports failure by exceptions; they stop here and become a false + one line.
bool ExrFrameReader::read_size(const char* path, int32_t& width, int32_t& height,
                               ErrorLine& error) {
  try {
    Imf::InputFile file(path);
    const Imath::Box2i window = file.header().dataWindow();
    if (window.min.x != 0 || window.min.y != 0) {
      error.set("%s: EXR data window must start at (0, 0)", path);
      return false;
    }
    if (file.header().channels().findChannel("mask") == nullptr) {
      error.set("%s: EXR has no \"mask\" channel", path);
      return false;
    }
    width = window.max.x + 1;
    height = window.max.y + 1;
    return true;
  } catch (const std::exception& e) {
    error.set("%s: cannot read EXR: %s", path, e.what());
    return false;
  }
}

bool ExrFrameReader::read_mask(const char* path, int32_t width, int32_t height, uint8_t* pixels,
                               ErrorLine& error) {
  try {
    Imf::InputFile file(path);
    const Imath::Box2i window = file.header().dataWindow();
    const int32_t w = window.max.x - window.min.x + 1, h = window.max.y - window.min.y + 1;
    if (window.min.x != 0 || window.min.y != 0 || w != width || h != height) {
      error.set("%s: EXR size %dx%d (origin %d,%d) differs from this camera's %dx%d", path, w, h,
                window.min.x, window.min.y, width, height);
      return false;
    }
    if (file.header().channels().findChannel("mask") == nullptr) {
      error.set("%s: EXR has no \"mask\" channel", path);
      return false;
    }
    // The buffer grows to the largest frame read (OpenEXR allocates in every read anyway), so a
    // reader costs nothing until used and a 640×480 rig does not pay for the 1920×1080 capacity.
    const size_t count = static_cast<size_t>(w) * static_cast<size_t>(h);
    if (count > mask_pixels_) {
      mask_ = std::make_unique<float[]>(count);
      mask_pixels_ = count;
    }
    if (!file.isComplete()) {
      error.set("%s: truncated EXR (not all scanlines present)", path);
      return false;
    }
    Imf::FrameBuffer buffer;
    buffer.insert("mask", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(mask_.get()),
                                     sizeof(float), sizeof(float) * static_cast<size_t>(w)));
    file.setFrameBuffer(buffer);
    file.readPixels(0, h - 1);
    for (size_t i = 0; i < count; ++i) pixels[i] = mask_[i] >= 0.5f ? 255 : 0;
    return true;
  } catch (const std::exception& e) {
    error.set("%s: cannot read EXR: %s", path, e.what());
    return false;
  }
}

}  // namespace mocap
