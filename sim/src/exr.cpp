#include <mocap/sim/error.h>
#include <mocap/sim/exr.h>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFloatVectorAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfStringVectorAttribute.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace mocap::sim {
namespace {

Imath::M44d to_imath(const Eigen::Isometry3d& transform) {
  const Eigen::Matrix4d m = transform.matrix();
  Imath::M44d out;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out[r][c] = m(c, r);  // Imath multiplies row vectors: transpose
  }
  return out;
}

Imath::M33d to_imath(const Eigen::Matrix3d& m) {
  Imath::M33d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[r][c] = m(c, r);
  }
  return out;
}

template <typename Attribute>
const Attribute& require_attribute(const Imf::Header& header, const std::string& path, const char* name) {
  const Attribute* attribute = header.findTypedAttribute<Attribute>(name);
  if (!attribute) throw error_at(path, 0, std::string("missing or mistyped header attribute '") + name + "'");
  return *attribute;
}

}  // namespace

void write_exr(const std::string& path, const ExrFrame& frame) {
  const CameraImage& image = frame.image;
  const int32_t w = image.width_px, h = image.height_px;
  const size_t pixels = static_cast<size_t>(w) * static_cast<size_t>(h);
  if (w <= 0 || h <= 0 || image.mask.size() != pixels) throw error_at(path, 0, "image buffers do not match its size");
  if (!image.depth_m.empty() && image.depth_m.size() != pixels) throw error_at(path, 0, "depth buffer does not match the image size");
  if (!image.part.empty() && image.part.size() != pixels) throw error_at(path, 0, "part buffer does not match the image size");

  Imf::Header header(w, h);
  header.compression() = Imf::ZIP_COMPRESSION;
  header.channels().insert("mask", Imf::Channel(Imf::HALF));
  if (!image.depth_m.empty()) header.channels().insert("depth", Imf::Channel(Imf::FLOAT));
  if (!image.part.empty()) header.channels().insert("part", Imf::Channel(Imf::UINT));
  header.insert("camera_name", Imf::StringAttribute(frame.camera.name));
  header.insert("sequence", Imf::IntAttribute(frame.sequence));
  header.insert("timestamp_ns", Imf::DoubleAttribute(frame.timestamp_ns));
  header.insert("camera_from_world", Imf::M44dAttribute(to_imath(frame.camera.camera_from_world)));
  header.insert("intrinsics", Imf::M33dAttribute(to_imath(frame.camera.intrinsics)));
  header.insert("distortion", Imf::FloatVectorAttribute(std::vector<float>(frame.camera.distortion.begin(),
                                                                           frame.camera.distortion.end())));
  header.insert("pose", Imf::FloatVectorAttribute(frame.pose));
  header.insert("pose_joints", Imf::StringVectorAttribute(frame.pose_joints));
  if (!image.part.empty()) header.insert("part_names", Imf::StringVectorAttribute(frame.part_names));

  std::vector<Imath::half> mask(pixels);
  for (size_t i = 0; i < pixels; ++i) mask[i] = image.mask[i] ? 1.0f : 0.0f;
  std::vector<uint32_t> part(image.part.begin(), image.part.end());
  Imf::FrameBuffer buffer;
  buffer.insert("mask", Imf::Slice(Imf::HALF, reinterpret_cast<char*>(mask.data()), sizeof(Imath::half),
                                   sizeof(Imath::half) * static_cast<size_t>(w)));
  if (!image.depth_m.empty()) {
    buffer.insert("depth", Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(image.depth_m.data())),
                                      sizeof(float), sizeof(float) * static_cast<size_t>(w)));
  }
  if (!part.empty()) {
    buffer.insert("part", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(part.data()), sizeof(uint32_t),
                                     sizeof(uint32_t) * static_cast<size_t>(w)));
  }

  const std::string partial = path + ".partial";
  try {
    Imf::OutputFile file(partial.c_str(), header);
    file.setFrameBuffer(buffer);
    file.writePixels(h);
  } catch (const std::exception& e) {
    std::remove(partial.c_str());
    throw error_at(path, 0, std::string("cannot write EXR: ") + e.what());
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) {
    std::remove(partial.c_str());
    throw error_at(path, 0, "cannot rename the finished EXR into place");
  }
}

ExrFrame read_exr(const std::string& path) {
  if (!std::ifstream(path)) throw error_at(path, 0, "cannot open EXR file");
  ExrFrame frame;
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    if (!file.isComplete()) throw error_at(path, 0, "truncated EXR (not all scanlines present)");
    const Imath::Box2i window = header.dataWindow();
    const int32_t w = window.max.x - window.min.x + 1, h = window.max.y - window.min.y + 1;
    if (window.min.x != 0 || window.min.y != 0 || w <= 0 || h <= 0) {
      throw error_at(path, 0, "data window must start at (0, 0)");
    }
    const Imf::ChannelList& channels = header.channels();
    if (!channels.findChannel("mask")) throw error_at(path, 0, "no 'mask' channel");
    const bool has_depth = channels.findChannel("depth") != nullptr;
    const bool has_part = channels.findChannel("part") != nullptr;

    Camera& camera = frame.camera;
    camera.name = require_attribute<Imf::StringAttribute>(header, path, "camera_name").value();
    camera.width_px = w;
    camera.height_px = h;
    const Imath::M44d& m44 = require_attribute<Imf::M44dAttribute>(header, path, "camera_from_world").value();
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) m(c, r) = m44[r][c];
    }
    camera.camera_from_world.matrix() = m;
    const Imath::M33d& k = require_attribute<Imf::M33dAttribute>(header, path, "intrinsics").value();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) camera.intrinsics(c, r) = k[r][c];
    }
    const std::vector<float>& distortion = require_attribute<Imf::FloatVectorAttribute>(header, path, "distortion").value();
    if (distortion.size() != 5) throw error_at(path, 0, "header attribute 'distortion' must hold 5 numbers");
    std::copy(distortion.begin(), distortion.end(), camera.distortion.begin());
    frame.sequence = require_attribute<Imf::IntAttribute>(header, path, "sequence").value();
    frame.timestamp_ns = require_attribute<Imf::DoubleAttribute>(header, path, "timestamp_ns").value();
    frame.pose = require_attribute<Imf::FloatVectorAttribute>(header, path, "pose").value();
    frame.pose_joints = require_attribute<Imf::StringVectorAttribute>(header, path, "pose_joints").value();
    if (has_part) frame.part_names = require_attribute<Imf::StringVectorAttribute>(header, path, "part_names").value();

    const size_t pixels = static_cast<size_t>(w) * static_cast<size_t>(h);
    std::vector<float> mask(pixels);
    std::vector<uint32_t> part(has_part ? pixels : 0);
    CameraImage& image = frame.image;
    image.width_px = w;
    image.height_px = h;
    if (has_depth) image.depth_m.resize(pixels);
    Imf::FrameBuffer buffer;
    buffer.insert("mask", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(mask.data()), sizeof(float),
                                     sizeof(float) * static_cast<size_t>(w)));
    if (has_depth) {
      buffer.insert("depth", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(image.depth_m.data()), sizeof(float),
                                        sizeof(float) * static_cast<size_t>(w)));
    }
    if (has_part) {
      buffer.insert("part", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(part.data()), sizeof(uint32_t),
                                       sizeof(uint32_t) * static_cast<size_t>(w)));
    }
    file.setFrameBuffer(buffer);
    file.readPixels(window.min.y, window.max.y);
    image.mask.resize(pixels);
    for (size_t i = 0; i < pixels; ++i) image.mask[i] = mask[i] >= 0.5f ? 255 : 0;
    image.part.resize(part.size());
    for (size_t i = 0; i < part.size(); ++i) {
      if (part[i] > 255) throw error_at(path, 0, "part id " + std::to_string(part[i]) + " above 255");
      image.part[i] = static_cast<uint8_t>(part[i]);
    }
    image.rendered_box = {0, 0, w, h};
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    // OpenEXR's messages can span lines; keep the first.
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));
    throw error_at(path, 0, "cannot read EXR: " + what);
  }
  return frame;
}

std::string exr_frame_path(const std::string& dir, int32_t frame, size_t camera) {
  char name[64];
  std::snprintf(name, sizeof name, "frame_%06d_cam%zu.exr", frame, camera);
  return (std::filesystem::path(dir) / name).string();
}

}  // namespace mocap::sim
