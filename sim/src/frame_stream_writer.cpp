#include <mocap/frame_stream.h>
#include <mocap/sim/error.h>
#include <mocap/sim/frame_stream_writer.h>

#include <cerrno>
#include <cstring>

namespace mocap::sim {
namespace {

// The wire format is little-endian; encode field by field so the writer does not depend on the
// host's byte order or struct layout.
// (Sized writes through resize(): GCC 12 misreports push_back on a fresh vector as an overflow.)
void append_bytes(std::vector<uint8_t>& out, uint64_t v, size_t bytes) {
  const size_t at = out.size();
  out.resize(at + bytes);
  for (size_t i = 0; i < bytes; ++i) out[at + i] = static_cast<uint8_t>(v >> (8 * i));
}
void append_u16(std::vector<uint8_t>& out, uint16_t v) { append_bytes(out, v, 2); }
void append_u32(std::vector<uint8_t>& out, uint32_t v) { append_bytes(out, v, 4); }
void append_u64(std::vector<uint8_t>& out, uint64_t v) { append_bytes(out, v, 8); }
void append_chars(std::vector<uint8_t>& out, const char* chars, size_t count) {
  for (size_t i = 0; i < count; ++i) append_bytes(out, static_cast<uint8_t>(chars[i]), 1);
}

}  // namespace

std::vector<float> pose_floats(const Pose& pose, const std::vector<int32_t>& joints) {
  std::vector<float> out;
  out.reserve(3 + 4 * joints.size());
  for (int i = 0; i < 3; ++i) out.push_back(static_cast<float>(pose.root_translation_m[i]));
  for (int32_t j : joints) {
    if (j < 0 || static_cast<size_t>(j) >= pose.local_rotation.size()) {
      throw Error("pose_floats: joint index " + std::to_string(j) + " out of range");
    }
    const Eigen::Quaterniond& q = pose.local_rotation[static_cast<size_t>(j)];
    for (double c : {q.w(), q.x(), q.y(), q.z()}) out.push_back(static_cast<float>(c));
  }
  return out;
}

FrameStreamWriter::FrameStreamWriter(const std::string& path, const std::vector<Camera>& cameras) : path_(path) {
  if (cameras.empty() || cameras.size() > 4 || cameras.size() > static_cast<size_t>(kMaxCameras)) {
    throw Error(path + ": the frame stream holds 1.." + std::to_string(std::min<int>(4, kMaxCameras)) +
                " cameras, the rig has " + std::to_string(cameras.size()));
  }
  for (const Camera& c : cameras) {
    if (c.width_px > 65535 || c.height_px > 65535) throw Error(path + ": camera '" + c.name + "' is too large for the stream");
    sizes_.emplace_back(c.width_px, c.height_px);
  }
  if (path == "-") {
    file_ = stdout;
  } else {
    partial_path_ = path + ".partial";
    file_ = std::fopen(partial_path_.c_str(), "wb");
    if (!file_) throw error_at(path, 0, std::string("cannot create stream file: ") + std::strerror(errno));
  }
  std::vector<uint8_t> header;
  append_chars(header, kFrameStreamMagic, 8);
  append_u32(header, kFrameStreamVersion);
  append_u32(header, static_cast<uint32_t>(cameras.size()));
  for (size_t c = 0; c < 4; ++c) append_u16(header, c < sizes_.size() ? static_cast<uint16_t>(sizes_[c].first) : 0);
  for (size_t c = 0; c < 4; ++c) append_u16(header, c < sizes_.size() ? static_cast<uint16_t>(sizes_[c].second) : 0);
  static_assert(sizeof(FrameStreamHeader) == 32, "header layout");
  put(header.data(), header.size());
}

FrameStreamWriter::~FrameStreamWriter() {
  if (file_ && file_ != stdout) {
    std::fclose(file_);
    std::remove(partial_path_.c_str());
  }
}

void FrameStreamWriter::put(const void* data, size_t size) {
  if (!file_) throw Error(path_ + ": frame stream already finished");
  if (std::fwrite(data, 1, size, file_) != size) {
    throw error_at(path_ == "-" ? "stdout" : path_, 0, std::string("frame stream write failed: ") + std::strerror(errno));
  }
}

void FrameStreamWriter::write(uint64_t sequence, uint64_t timestamp_ns, const std::vector<float>& pose,
                              const std::vector<CameraImage>& images) {
  if (images.size() != sizes_.size()) {
    throw Error(path_ + ": " + std::to_string(images.size()) + " images for " + std::to_string(sizes_.size()) + " cameras");
  }
  if (pose.size() > kFrameStreamMaxPoseFloats) {
    throw Error(path_ + ": pose of " + std::to_string(pose.size()) + " floats, the stream holds at most " +
                std::to_string(kFrameStreamMaxPoseFloats));
  }
  buffer_.clear();
  append_chars(buffer_, kFrameSetMagic, 4);
  append_u32(buffer_, static_cast<uint32_t>(pose.size()));
  append_u64(buffer_, sequence);
  append_u64(buffer_, timestamp_ns);
  for (float f : pose) {
    uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    append_u32(buffer_, bits);
  }
  for (size_t c = 0; c < images.size(); ++c) {
    const CameraImage& image = images[c];
    if (image.width_px != sizes_[c].first || image.height_px != sizes_[c].second ||
        image.mask.size() != static_cast<size_t>(image.width_px) * static_cast<size_t>(image.height_px)) {
      throw Error(path_ + ": image " + std::to_string(c) + " does not match its camera's size");
    }
    buffer_.insert(buffer_.end(), image.mask.begin(), image.mask.end());
  }
  put(buffer_.data(), buffer_.size());
  ++records_;
}

void FrameStreamWriter::finish() {
  if (!file_) return;
  const bool failed = std::fflush(file_) != 0;
  if (file_ == stdout) {
    file_ = nullptr;
    if (failed) throw Error(std::string("stdout: frame stream flush failed: ") + std::strerror(errno));
    return;
  }
  const bool close_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (failed || close_failed) {
    std::remove(partial_path_.c_str());
    throw error_at(path_, 0, "frame stream close failed");
  }
  if (std::rename(partial_path_.c_str(), path_.c_str()) != 0) {
    std::remove(partial_path_.c_str());
    throw error_at(path_, 0, std::string("cannot rename the stream into place: ") + std::strerror(errno));
  }
}

}  // namespace mocap::sim
