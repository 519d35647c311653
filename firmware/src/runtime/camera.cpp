#include "mocap/runtime/camera.h"

#include <dirent.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cstring>

namespace mocap {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the frame stream and the blob are little-endian and read in place");

// ---------------------------------------------------------------------------------------------
// Frame stream on a file descriptor

StreamCameraSource::StreamCameraSource(int fd, const char* label) : fd_(fd) {
  std::snprintf(label_, sizeof label_, "%s", label);
}

PullResult StreamCameraSource::fill(uint8_t* dst, size_t want, size_t& have) {
  while (have < want) {
    const ssize_t r = ::read(fd_, dst + have, want - have);
    if (r > 0) {
      have += static_cast<size_t>(r);
      offset_ += static_cast<uint64_t>(r);
    } else if (r == 0) {
      return PullResult::kEnd;
    } else if (errno == EINTR) {
      return PullResult::kInterrupted;
    } else {
      error_.set("%s: read failed at byte %" PRIu64 ": %s", label_, offset_, std::strerror(errno));
      failed_ = true;
      return PullResult::kError;
    }
  }
  return PullResult::kOk;
}

bool StreamCameraSource::open() {
  FrameStreamHeader header{};
  size_t have = 0;
  PullResult r;
  do {
    r = fill(reinterpret_cast<uint8_t*>(&header), sizeof header, have);
  } while (r == PullResult::kInterrupted);
  if (r == PullResult::kError) return false;
  failed_ = true;  // until every field has been checked
  if (r == PullResult::kEnd) {
    error_.set("%s: truncated frame stream header: stream ended after %zu of %zu bytes", label_,
               have, sizeof header);
    return false;
  }
  if (std::memcmp(header.magic, kFrameStreamMagic, sizeof header.magic) != 0) {
    error_.set("%s: frame stream header: magic is not \"MOCAPSTR\" (not a frame stream)", label_);
    return false;
  }
  if (header.version != kFrameStreamVersion) {
    error_.set("%s: frame stream header: version %" PRIu32 " is not the supported %" PRIu32,
               label_, header.version, kFrameStreamVersion);
    return false;
  }
  if (header.camera_count < 1 || header.camera_count > static_cast<uint32_t>(kMaxCameras)) {
    error_.set("%s: frame stream header: camera_count %" PRIu32 " is outside 1..%d (capacity)",
               label_, header.camera_count, kMaxCameras);
    return false;
  }
  camera_count_ = static_cast<int32_t>(header.camera_count);
  mask_bytes_ = 0;
  for (int32_t c = 0; c < 4; ++c) {
    const int32_t w = header.width[c], h = header.height[c];
    if (c >= camera_count_) {
      if (w != 0 || h != 0) {
        error_.set("%s: frame stream header: width/height[%d] = %dx%d for an unused camera "
                   "(must be 0)", label_, c, w, h);
        return false;
      }
      continue;
    }
    if (w < 1 || w > kMaxFrameWidth || h < 1 || h > kMaxFrameHeight) {
      error_.set("%s: frame stream header: camera %d size %dx%d is outside 1x1..%dx%d (capacity)",
                 label_, c, w, h, kMaxFrameWidth, kMaxFrameHeight);
      return false;
    }
    width_[c] = w;
    height_[c] = h;
    mask_offset_[c] = mask_bytes_;
    mask_bytes_ += static_cast<size_t>(w) * static_cast<size_t>(h);
  }
  masks_ = std::make_unique<uint8_t[]>(mask_bytes_);
  failed_ = false;
  error_.clear();
  return true;
}

PullResult StreamCameraSource::read_record() {
  if (header_have_ == 0 && pose_have_ == 0 && mask_have_ == 0) record_start_ = offset_;
  auto* header_bytes = reinterpret_cast<uint8_t*>(&record_header_);
  if (header_have_ < sizeof record_header_) {
    const PullResult r = fill(header_bytes, sizeof record_header_, header_have_);
    if (r == PullResult::kEnd && header_have_ == 0) return PullResult::kEnd;  // clean end
    if (r == PullResult::kEnd) {
      error_.set("%s: truncated frame set record header at byte %" PRIu64
                 ": stream ended after %zu of %zu bytes", label_, record_start_, header_have_,
                 sizeof record_header_);
      failed_ = true;
      return PullResult::kError;
    }
    if (r != PullResult::kOk) return r;
    if (std::memcmp(record_header_.magic, kFrameSetMagic, sizeof record_header_.magic) != 0) {
      error_.set("%s: frame set record at byte %" PRIu64 ": magic is not \"FSET\"", label_,
                 record_start_);
      failed_ = true;
      return PullResult::kError;
    }
    if (record_header_.pose_floats > kFrameStreamMaxPoseFloats) {
      error_.set("%s: frame set record at byte %" PRIu64 " (sequence %" PRIu64
                 "): pose_floats %" PRIu32 " exceeds the limit %" PRIu32, label_, record_start_,
                 record_header_.sequence, record_header_.pose_floats, kFrameStreamMaxPoseFloats);
      failed_ = true;
      return PullResult::kError;
    }
  }
  const size_t pose_bytes = record_header_.pose_floats * sizeof(float);
  PullResult r = fill(reinterpret_cast<uint8_t*>(pose_), pose_bytes, pose_have_);
  if (r == PullResult::kOk) r = fill(masks_.get(), mask_bytes_, mask_have_);
  if (r == PullResult::kEnd) {
    error_.set("%s: truncated frame set record at byte %" PRIu64 " (sequence %" PRIu64
               "): stream ended after %zu of %zu bytes", label_, record_start_,
               record_header_.sequence, sizeof record_header_ + pose_have_ + mask_have_,
               sizeof record_header_ + pose_bytes + mask_bytes_);
    failed_ = true;
    return PullResult::kError;
  }
  if (r != PullResult::kOk) return r;
  pose_floats_ = record_header_.pose_floats;
  header_have_ = pose_have_ = mask_have_ = 0;
  return PullResult::kOk;
}

bool StreamCameraSource::frame_size(int32_t camera, int32_t& width, int32_t& height) const {
  if (camera < 0 || camera >= camera_count_) return false;
  width = width_[camera];
  height = height_[camera];
  return true;
}

PullResult StreamCameraSource::next_frames(const bool* advance, FrameSet& frames) {
  if (failed_) return PullResult::kError;
  bool any = false;
  for (int32_t c = 0; c < camera_count_; ++c) any = any || advance[c];
  if (!any) return PullResult::kOk;
  const PullResult r = read_record();
  if (r != PullResult::kOk) return r;
  const uint64_t now_ns = monotonic_now_ns();
  frames.camera_count = camera_count_;
  for (int32_t c = 0; c < camera_count_; ++c) {
    Frame& f = frames.frames[c];
    f.present = true;
    f.sequence = record_header_.sequence;
    f.timestamp_ns = now_ns;
    f.source_timestamp_ns = record_header_.timestamp_ns;
    f.width = width_[c];
    f.height = height_[c];
    f.pixels = masks_.get() + mask_offset_[c];
  }
  frames_delivered_ += static_cast<uint64_t>(camera_count_);
  return PullResult::kOk;
}

// ---------------------------------------------------------------------------------------------
// PGM (P5)

namespace {

constexpr size_t kPgmHeaderMax = 512;

class ScopedFd {
 public:
  explicit ScopedFd(int fd) : fd_(fd) {}
  ~ScopedFd() {
    if (fd_ >= 0) ::close(fd_);
  }
  ScopedFd(const ScopedFd&) = delete;
  ScopedFd& operator=(const ScopedFd&) = delete;
  [[nodiscard]] int get() const { return fd_; }
  /// Takes `fd`, closing the one held before.
  void reset(int fd) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
  }

 private:
  int fd_;
};

// Reads up to `want` bytes, retrying short reads and EINTR (regular files: short only at EOF).
ssize_t read_up_to(int fd, uint8_t* dst, size_t want) {
  size_t have = 0;
  while (have < want) {
    const ssize_t r = ::read(fd, dst + have, want - have);
    if (r == 0) break;
    if (r < 0) {
      if (errno == EINTR) continue;
      return -1;
    }
    have += static_cast<size_t>(r);
  }
  return static_cast<ssize_t>(have);
}

struct PgmHeader {
  int32_t width = 0, height = 0, maxval = 0;
  size_t data_offset = 0;
};

// Parses "P5 <ws> width <ws> height <ws> maxval <one ws>" with '#' comments between tokens.
bool parse_pgm_header(const uint8_t* buf, size_t len, const char* path, PgmHeader& out,
                      ErrorLine& error) {
  if (len < 2 || buf[0] != 'P' || buf[1] != '5') {
    error.set("%s: not a binary PGM (magic is not \"P5\")", path);
    return false;
  }
  size_t i = 2;
  int32_t values[3] = {};
  const char* names[3] = {"width", "height", "maxval"};
  for (int32_t t = 0; t < 3; ++t) {
    for (;;) {  // whitespace and comments; bounded by len
      while (i < len && (buf[i] == ' ' || buf[i] == '\t' || buf[i] == '\n' || buf[i] == '\r'))
        ++i;
      if (i < len && buf[i] == '#') {
        while (i < len && buf[i] != '\n') ++i;
        continue;
      }
      break;
    }
    if (i >= len || buf[i] < '0' || buf[i] > '9') {
      error.set("%s: PGM header: %s is missing or not a number (header within %zu bytes)", path,
                names[t], kPgmHeaderMax);
      return false;
    }
    int64_t v = 0;
    while (i < len && buf[i] >= '0' && buf[i] <= '9') {
      v = v * 10 + (buf[i] - '0');
      if (v > 1000000) {
        error.set("%s: PGM header: %s is too large", path, names[t]);
        return false;
      }
      ++i;
    }
    values[t] = static_cast<int32_t>(v);
  }
  if (i >= len || !(buf[i] == ' ' || buf[i] == '\t' || buf[i] == '\n' || buf[i] == '\r')) {
    error.set("%s: PGM header: no whitespace after maxval", path);
    return false;
  }
  out.width = values[0];
  out.height = values[1];
  out.maxval = values[2];
  out.data_offset = i + 1;
  if (out.maxval < 1 || out.maxval > 255) {
    error.set("%s: PGM header: maxval %d is not 1..255 (only 8-bit masks)", path, out.maxval);
    return false;
  }
  if (out.width < 1 || out.width > kMaxFrameWidth || out.height < 1 ||
      out.height > kMaxFrameHeight) {
    error.set("%s: PGM header: size %dx%d is outside 1x1..%dx%d (capacity)", path, out.width,
              out.height, kMaxFrameWidth, kMaxFrameHeight);
    return false;
  }
  return true;
}

// A PGM file opened and its header parsed: `buf` holds the first `buffered` bytes (the header
// and maybe the first pixels), `fd` is positioned after them.
struct PgmFile {
  ScopedFd fd{-1};
  uint8_t buf[kPgmHeaderMax];
  size_t buffered = 0;
  PgmHeader header;
};

// False with `error` set when `path` cannot be opened or read, or its header is malformed.
bool open_pgm(const char* path, PgmFile& file, ErrorLine& error) {
  file.fd.reset(::open(path, O_RDONLY | O_CLOEXEC));
  if (file.fd.get() < 0) {
    error.set("%s: cannot open: %s", path, std::strerror(errno));
    return false;
  }
  const ssize_t n = read_up_to(file.fd.get(), file.buf, sizeof file.buf);
  if (n < 0) {
    error.set("%s: read failed: %s", path, std::strerror(errno));
    return false;
  }
  file.buffered = static_cast<size_t>(n);
  return parse_pgm_header(file.buf, file.buffered, path, file.header, error);
}

}  // namespace

bool PgmFrameReader::read_size(const char* path, int32_t& width, int32_t& height,
                               ErrorLine& error) {
  PgmFile file;
  if (!open_pgm(path, file, error)) return false;
  width = file.header.width;
  height = file.header.height;
  return true;
}

bool PgmFrameReader::read_mask(const char* path, int32_t width, int32_t height, uint8_t* pixels,
                               ErrorLine& error) {
  PgmFile file;
  if (!open_pgm(path, file, error)) return false;
  const PgmHeader& header = file.header;
  if (header.width != width || header.height != height) {
    error.set("%s: size %dx%d differs from this camera's %dx%d", path, header.width,
              header.height, width, height);
    return false;
  }
  const size_t want = static_cast<size_t>(width) * static_cast<size_t>(height);
  const size_t in_header = std::min(file.buffered - header.data_offset, want);
  std::memcpy(pixels, file.buf + header.data_offset, in_header);
  size_t have = in_header;
  if (have < want) {
    const ssize_t r = read_up_to(file.fd.get(), pixels + have, want - have);
    if (r < 0) {
      error.set("%s: read failed: %s", path, std::strerror(errno));
      return false;
    }
    have += static_cast<size_t>(r);
  }
  if (have < want) {
    error.set("%s: truncated PGM: %zu of %zu pixel bytes", path, have, want);
    return false;
  }
  uint8_t extra = 0;
  if (file.buffered - header.data_offset > want || read_up_to(file.fd.get(), &extra, 1) > 0) {
    error.set("%s: PGM has bytes after its %zu pixel bytes", path, want);
    return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// File name patterns and file sequences

bool FramePattern::parse(const std::string& pattern, ErrorLine& error) {
  std::string literal[3];
  std::string fmt;
  int32_t conversions = 0;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') {
      literal[conversions] += pattern[i];
      fmt += pattern[i];
      continue;
    }
    size_t j = i + 1;
    while (j < pattern.size() && pattern[j] >= '0' && pattern[j] <= '9') ++j;
    if (j >= pattern.size() || pattern[j] != 'd' || conversions == 2) {
      error.set("frame pattern \"%s\": needs exactly two %%d (or %%0Nd) conversions, frame then "
                "camera, and no other %%", pattern.c_str());
      return false;
    }
    // The frame index is uint64_t: widen its conversion to %llu.
    fmt += pattern.substr(i, j - i) + (conversions == 0 ? "llu" : "d");
    ++conversions;
    i = j;
  }
  if (conversions != 2 || pattern.find('/') != std::string::npos) {
    error.set("frame pattern \"%s\": needs exactly two %%d (or %%0Nd) conversions, frame then "
              "camera, and no '/'", pattern.c_str());
    return false;
  }
  prefix = literal[0];
  middle = literal[1];
  suffix = literal[2];
  format = fmt;
  return true;
}

bool FramePattern::match(const std::string& name, uint64_t& frame, int32_t& camera) const {
  if (name.size() < prefix.size() + middle.size() + suffix.size() + 2) return false;
  if (name.compare(0, prefix.size(), prefix) != 0) return false;
  size_t i = prefix.size();
  auto digits = [&](uint64_t& value) {
    const size_t start = i;
    value = 0;
    while (i < name.size() && name[i] >= '0' && name[i] <= '9' && i - start < 18) {
      value = value * 10 + static_cast<uint64_t>(name[i] - '0');
      ++i;
    }
    return i > start;
  };
  uint64_t f = 0, c = 0;
  if (!digits(f)) return false;
  if (name.compare(i, middle.size(), middle) != 0) return false;
  i += middle.size();
  if (!digits(c) || c > 1000000) return false;
  if (name.compare(i, std::string::npos, suffix) != 0) return false;
  // Only names the pattern itself would write (so that reading back by index finds them).
  char again[512];
  std::snprintf(again, sizeof again, format.c_str(), static_cast<unsigned long long>(f),
                static_cast<int>(c));
  if (name != again) return false;
  frame = f;
  camera = static_cast<int32_t>(c);
  return true;
}

FileSequenceSource::FileSequenceSource(std::string directory, FramePattern pattern,
                                       FrameFileReader& reader)
    : directory_(std::move(directory)), pattern_(std::move(pattern)), reader_(reader) {}

bool FileSequenceSource::open() {
  DIR* dir = ::opendir(directory_.c_str());
  if (dir == nullptr) {
    error_.set("%s: cannot open directory: %s", directory_.c_str(), std::strerror(errno));
    return false;
  }
  int32_t max_camera = -1;
  std::vector<std::pair<uint64_t, int32_t>> found;
  errno = 0;
  while (const dirent* entry = ::readdir(dir)) {
    uint64_t frame = 0;
    int32_t camera = 0;
    if (!pattern_.match(entry->d_name, frame, camera)) continue;
    found.emplace_back(frame, camera);
    max_camera = std::max(max_camera, camera);
  }
  const int read_errno = errno;  // readdir returns null at the end and on failure alike
  ::closedir(dir);
  if (read_errno != 0) {
    error_.set("%s: cannot read directory: %s", directory_.c_str(), std::strerror(read_errno));
    return false;
  }
  const std::string pattern_text = pattern_.prefix + "<frame>" + pattern_.middle + "<camera>" +
                                   pattern_.suffix;
  if (found.empty()) {
    error_.set("%s: no file matches %s", directory_.c_str(), pattern_text.c_str());
    return false;
  }
  if (max_camera + 1 > kMaxCameras) {
    error_.set("%s: camera index %d: %d cameras exceed the capacity %d", directory_.c_str(),
               max_camera, max_camera + 1, kMaxCameras);
    return false;
  }
  camera_count_ = max_camera + 1;
  for (const auto& [frame, camera] : found) indices_[camera].push_back(frame);
  char path[4096];
  for (int32_t c = 0; c < camera_count_; ++c) {
    if (indices_[c].empty()) {
      error_.set("%s: camera %d has no file (%s) but camera %d does", directory_.c_str(), c,
                 pattern_text.c_str(), max_camera);
      return false;
    }
    std::sort(indices_[c].begin(), indices_[c].end());
    const int n = std::snprintf(path, sizeof path, "%s/", directory_.c_str());
    std::snprintf(path + n, sizeof path - static_cast<size_t>(n), pattern_.format.c_str(),
                  static_cast<unsigned long long>(indices_[c][0]), static_cast<int>(c));
    if (!reader_.read_size(path, width_[c], height_[c], error_)) return false;
    if (width_[c] < 1 || width_[c] > kMaxFrameWidth || height_[c] < 1 ||
        height_[c] > kMaxFrameHeight) {
      error_.set("%s: size %dx%d is outside 1x1..%dx%d (capacity)", path, width_[c], height_[c],
                 kMaxFrameWidth, kMaxFrameHeight);
      return false;
    }
    pixels_[c] = std::make_unique<uint8_t[]>(static_cast<size_t>(width_[c]) *
                                             static_cast<size_t>(height_[c]));
  }
  return true;
}

bool FileSequenceSource::frame_size(int32_t camera, int32_t& width, int32_t& height) const {
  if (camera < 0 || camera >= camera_count_) return false;
  width = width_[camera];
  height = height_[camera];
  return true;
}

PullResult FileSequenceSource::next_frames(const bool* advance, FrameSet& frames) {
  char path[4096];
  const int n = std::snprintf(path, sizeof path, "%s/", directory_.c_str());
  if (n < 0 || static_cast<size_t>(n) >= sizeof path - 256) {
    error_.set("%s: directory name too long", directory_.c_str());
    return PullResult::kError;
  }
  frames.camera_count = camera_count_;
  bool advanced[kMaxCameras] = {};
  for (int32_t c = 0; c < camera_count_; ++c) {
    if (!advance[c]) continue;
    if (cursor_[c] >= indices_[c].size()) return PullResult::kEnd;
    const uint64_t index = indices_[c][cursor_[c]];
    std::snprintf(path + n, sizeof path - static_cast<size_t>(n), pattern_.format.c_str(),
                  static_cast<unsigned long long>(index), static_cast<int>(c));
    if (!reader_.read_mask(path, width_[c], height_[c], pixels_[c].get(), error_))
      return PullResult::kError;
    ++cursor_[c];
    Frame& f = frames.frames[c];
    f.present = true;
    f.sequence = index;
    f.source_timestamp_ns = 0;
    f.width = width_[c];
    f.height = height_[c];
    f.pixels = pixels_[c].get();
    advanced[c] = true;
    ++frames_delivered_;
  }
  // Frames read together arrive together: one arrival stamp for the set.
  const uint64_t now_ns = monotonic_now_ns();
  for (int32_t c = 0; c < camera_count_; ++c)
    if (advanced[c]) frames.frames[c].timestamp_ns = now_ns;
  return PullResult::kOk;
}

bool detect_frame_pattern(const std::string& directory, const FrameFileReader* const* readers,
                          int32_t reader_count, FramePattern& pattern, int32_t& reader_index,
                          ErrorLine& error) {
  std::vector<std::string> names;
  DIR* dir = ::opendir(directory.c_str());
  if (dir == nullptr) {
    error.set("%s: cannot open directory: %s", directory.c_str(), std::strerror(errno));
    return false;
  }
  errno = 0;
  while (const dirent* entry = ::readdir(dir)) names.emplace_back(entry->d_name);
  const int read_errno = errno;
  ::closedir(dir);
  if (read_errno != 0) {
    error.set("%s: cannot read directory: %s", directory.c_str(), std::strerror(read_errno));
    return false;
  }
  std::string tried;
  for (int32_t r = 0; r < reader_count; ++r) {
    FramePattern candidate;
    const std::string text = std::string("frame_%06d_cam%d") + readers[r]->extension();
    if (!candidate.parse(text, error)) return false;
    for (const std::string& name : names) {
      uint64_t frame = 0;
      int32_t camera = 0;
      if (candidate.match(name, frame, camera)) {
        pattern = candidate;
        reader_index = r;
        return true;
      }
    }
    tried += (tried.empty() ? "" : ", ") + text;
  }
  error.set("%s: no frame files found (looked for %s)", directory.c_str(), tried.c_str());
  return false;
}

}  // namespace mocap
