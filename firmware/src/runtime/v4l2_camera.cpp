#include "mocap/runtime/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace mocap {

void luminance_from_grey(const uint8_t* src, int32_t width, int32_t height, int32_t stride, uint8_t* dst) {
  for (int32_t y = 0; y < height; ++y)
    std::memcpy(dst + static_cast<size_t>(y) * width, src + static_cast<size_t>(y) * stride,
                static_cast<size_t>(width));
}

void luminance_from_yuyv(const uint8_t* src, int32_t width, int32_t height, int32_t stride, uint8_t* dst) {
  for (int32_t y = 0; y < height; ++y) {
    const uint8_t* row = src + static_cast<size_t>(y) * stride;
    uint8_t* out = dst + static_cast<size_t>(y) * width;
    for (int32_t x = 0; x < width; ++x) out[x] = row[2 * x];  // Y at every even byte
  }
}

void BackgroundModel::reset(int32_t width, int32_t height) {
  pixels_ = width * height;
  frames_ = 0;
  sum_ = std::make_unique<uint32_t[]>(static_cast<size_t>(pixels_));
  background_ = std::make_unique<uint8_t[]>(static_cast<size_t>(pixels_));
}

void BackgroundModel::add(const uint8_t* luminance) {
  for (int32_t i = 0; i < pixels_; ++i) sum_[i] += luminance[i];
  ++frames_;
}

bool BackgroundModel::finish() {
  if (frames_ == 0) return false;
  const uint32_t n = static_cast<uint32_t>(frames_);
  for (int32_t i = 0; i < pixels_; ++i) background_[i] = static_cast<uint8_t>((sum_[i] + n / 2) / n);
  return true;
}

void BackgroundModel::segment(const uint8_t* luminance, uint8_t threshold, uint8_t* mask) const {
  for (int32_t i = 0; i < pixels_; ++i) {
    const int d = int{luminance[i]} - int{background_[i]};
    mask[i] = (d > threshold || -d > threshold) ? 255 : 0;
  }
}

// ---------------------------------------------------------------------------------------------

struct V4l2CameraSource::Device {
  std::string path;
  int fd = -1;
  uint32_t fourcc = 0;
  int32_t stride = 0;
  int32_t buffer_count = 0;
  void* maps[16] = {};
  size_t lengths[16] = {};
  bool streaming = false;
  std::unique_ptr<uint8_t[]> luminance;
  std::unique_ptr<uint8_t[]> mask;
  BackgroundModel background;
};

V4l2CameraSource::V4l2CameraSource(const std::string* devices, int32_t count, const V4l2Config& config)
    : count_(count), config_(config), devices_(std::make_unique<Device[]>(static_cast<size_t>(count))) {
  for (int32_t c = 0; c < count; ++c) devices_[c].path = devices[c];
}

V4l2CameraSource::~V4l2CameraSource() {
  for (int32_t c = 0; c < count_; ++c) {
    Device& d = devices_[c];
    if (d.streaming) {
      int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      (void)::ioctl(d.fd, VIDIOC_STREAMOFF, &type);
    }
    for (int32_t b = 0; b < d.buffer_count; ++b)
      if (d.maps[b] != nullptr) ::munmap(d.maps[b], d.lengths[b]);
    if (d.fd >= 0) ::close(d.fd);
  }
}

namespace {
int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do r = ::ioctl(fd, request, arg);
  while (r < 0 && errno == EINTR);
  return r;
}
}  // namespace

bool V4l2CameraSource::open() {
  if (count_ < 1 || count_ > kMaxCameras) {
    error_.set("v4l2: %d devices (1..%d cameras)", count_, kMaxCameras);
    return false;
  }
  if (config_.buffers < 2 || config_.buffers > 16 || config_.width <= 0 || config_.height <= 0) {
    error_.set("v4l2: bad configuration (buffers %d, size %dx%d)", config_.buffers, config_.width, config_.height);
    return false;
  }
  for (int32_t c = 0; c < count_; ++c) {
    Device& d = devices_[c];
    const char* path = d.path.c_str();
    d.fd = ::open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (d.fd < 0) {
      error_.set("v4l2: camera %d (%s): cannot open: %s", c, path, std::strerror(errno));
      return false;
    }
    v4l2_capability cap{};
    if (xioctl(d.fd, VIDIOC_QUERYCAP, &cap) != 0) {
      error_.set("v4l2: camera %d (%s): not a V4L2 device: %s", c, path, std::strerror(errno));
      return false;
    }
    const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
    if ((caps & V4L2_CAP_VIDEO_CAPTURE) == 0 || (caps & V4L2_CAP_STREAMING) == 0) {
      error_.set("v4l2: camera %d (%s): no video capture with streaming I/O", c, path);
      return false;
    }
    v4l2_format fmt{};
    bool negotiated = false;
    for (uint32_t fourcc : {uint32_t{V4L2_PIX_FMT_GREY}, uint32_t{V4L2_PIX_FMT_YUYV}}) {
      fmt = v4l2_format{};
      fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      fmt.fmt.pix.width = static_cast<uint32_t>(config_.width);
      fmt.fmt.pix.height = static_cast<uint32_t>(config_.height);
      fmt.fmt.pix.pixelformat = fourcc;
      fmt.fmt.pix.field = V4L2_FIELD_NONE;
      if (xioctl(d.fd, VIDIOC_S_FMT, &fmt) == 0 && fmt.fmt.pix.pixelformat == fourcc) {
        negotiated = true;
        break;
      }
    }
    if (!negotiated) {
      error_.set("v4l2: camera %d (%s): neither GREY nor YUYV is offered", c, path);
      return false;
    }
    if (fmt.fmt.pix.width != static_cast<uint32_t>(config_.width) ||
        fmt.fmt.pix.height != static_cast<uint32_t>(config_.height)) {
      error_.set("v4l2: camera %d (%s): delivers %ux%u, the rig needs %dx%d", c, path, fmt.fmt.pix.width,
                 fmt.fmt.pix.height, config_.width, config_.height);
      return false;
    }
    d.fourcc = fmt.fmt.pix.pixelformat;
    d.stride = static_cast<int32_t>(fmt.fmt.pix.bytesperline);
    v4l2_requestbuffers req{};
    req.count = static_cast<uint32_t>(config_.buffers);
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    if (xioctl(d.fd, VIDIOC_REQBUFS, &req) != 0 || req.count < 2) {
      error_.set("v4l2: camera %d (%s): cannot get mmap buffers: %s", c, path, std::strerror(errno));
      return false;
    }
    d.buffer_count = static_cast<int32_t>(req.count < 16 ? req.count : 16);
    for (int32_t b = 0; b < d.buffer_count; ++b) {
      v4l2_buffer buf{};
      buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      buf.memory = V4L2_MEMORY_MMAP;
      buf.index = static_cast<uint32_t>(b);
      if (xioctl(d.fd, VIDIOC_QUERYBUF, &buf) != 0) {
        error_.set("v4l2: camera %d (%s): VIDIOC_QUERYBUF: %s", c, path, std::strerror(errno));
        return false;
      }
      d.lengths[b] = buf.length;
      d.maps[b] = ::mmap(nullptr, buf.length, PROT_READ | PROT_WRITE, MAP_SHARED, d.fd, buf.m.offset);
      if (d.maps[b] == MAP_FAILED) {
        d.maps[b] = nullptr;
        error_.set("v4l2: camera %d (%s): mmap: %s", c, path, std::strerror(errno));
        return false;
      }
      if (xioctl(d.fd, VIDIOC_QBUF, &buf) != 0) {
        error_.set("v4l2: camera %d (%s): VIDIOC_QBUF: %s", c, path, std::strerror(errno));
        return false;
      }
    }
    const size_t pixels = static_cast<size_t>(config_.width) * static_cast<size_t>(config_.height);
    d.luminance = std::make_unique<uint8_t[]>(pixels);
    d.mask = std::make_unique<uint8_t[]>(pixels);
    d.background.reset(config_.width, config_.height);
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(d.fd, VIDIOC_STREAMON, &type) != 0) {
      error_.set("v4l2: camera %d (%s): VIDIOC_STREAMON: %s", c, path, std::strerror(errno));
      return false;
    }
    d.streaming = true;
  }
  // The background: the scene must be empty while mocapd starts.
  for (int32_t c = 0; c < count_; ++c) {
    for (int32_t i = 0; i < config_.background_frames; ++i) {
      uint64_t sequence = 0, timestamp_ns = 0;
      if (capture(c, sequence, timestamp_ns) != PullResult::kOk) return false;
      devices_[c].background.add(devices_[c].luminance.get());
    }
    if (!devices_[c].background.finish()) {
      error_.set("v4l2: camera %d (%s): no background frames (background-frames must be >= 1)", c,
                 devices_[c].path.c_str());
      return false;
    }
  }
  return true;
}

PullResult V4l2CameraSource::capture(int32_t c, uint64_t& sequence, uint64_t& timestamp_ns) {
  Device& d = devices_[c];
  for (;;) {
    pollfd p{d.fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, config_.stall_timeout_ms);
    if (ready < 0) {
      if (errno == EINTR) return PullResult::kInterrupted;
      error_.set("v4l2: camera %d (%s): poll: %s", c, d.path.c_str(), std::strerror(errno));
      return PullResult::kError;
    }
    if (ready == 0) {
      error_.set("v4l2: camera %d (%s): no frame for %d ms (the camera stopped delivering)", c,
                 d.path.c_str(), config_.stall_timeout_ms);
      return PullResult::kError;
    }
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    if (::ioctl(d.fd, VIDIOC_DQBUF, &buf) != 0) {
      if (errno == EAGAIN || errno == EINTR) continue;
      error_.set("v4l2: camera %d (%s): %s: %s", c, d.path.c_str(),
                 errno == ENODEV ? "the device is gone" : "VIDIOC_DQBUF", std::strerror(errno));
      return PullResult::kError;
    }
    const uint8_t* data = static_cast<const uint8_t*>(d.maps[buf.index]);
    if (d.fourcc == V4L2_PIX_FMT_GREY)
      luminance_from_grey(data, config_.width, config_.height, d.stride, d.luminance.get());
    else
      luminance_from_yuyv(data, config_.width, config_.height, d.stride, d.luminance.get());
    sequence = buf.sequence;
    if ((buf.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC)
      timestamp_ns = static_cast<uint64_t>(buf.timestamp.tv_sec) * 1000000000ull +
                     static_cast<uint64_t>(buf.timestamp.tv_usec) * 1000ull;
    else
      timestamp_ns = monotonic_now_ns();
    // Copied out: the buffer goes straight back to the driver.
    if (::ioctl(d.fd, VIDIOC_QBUF, &buf) != 0) {
      error_.set("v4l2: camera %d (%s): VIDIOC_QBUF: %s", c, d.path.c_str(), std::strerror(errno));
      return PullResult::kError;
    }
    return PullResult::kOk;
  }
}

PullResult V4l2CameraSource::next_frames(const bool* advance, FrameSet& frames) {
  for (int32_t c = 0; c < count_; ++c) {
    if (!advance[c]) continue;
    uint64_t sequence = 0, timestamp_ns = 0;
    const PullResult r = capture(c, sequence, timestamp_ns);
    if (r != PullResult::kOk) return r;
    Device& d = devices_[c];
    d.background.segment(d.luminance.get(), config_.threshold, d.mask.get());
    Frame& f = frames.frames[c];
    f.present = true;
    f.sequence = sequence;
    f.timestamp_ns = timestamp_ns;
    f.source_timestamp_ns = timestamp_ns;
    f.width = config_.width;
    f.height = config_.height;
    f.pixels = d.mask.get();
    ++delivered_;
  }
  return PullResult::kOk;
}

bool V4l2CameraSource::frame_size(int32_t camera, int32_t& width, int32_t& height) const {
  if (camera < 0 || camera >= count_) return false;
  width = config_.width;
  height = config_.height;
  return true;
}

}  // namespace mocap
