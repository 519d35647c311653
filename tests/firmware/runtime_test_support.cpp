#include "runtime_test_support.h"

#include <dirent.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "mocap/frame_stream.h"

namespace mocap::test {

namespace {
template <typename T>
void append_pod(std::vector<uint8_t>& out, const T& value) {
  const auto* p = reinterpret_cast<const uint8_t*>(&value);
  out.insert(out.end(), p, p + sizeof value);
}
}  // namespace

UdpReceiver::UdpReceiver() {
  fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd_ < 0) throw std::runtime_error(std::string("UdpReceiver: socket: ") + std::strerror(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t n = sizeof a;
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n) != 0) {
    const std::string reason = std::strerror(errno);
    ::close(fd_);
    throw std::runtime_error("UdpReceiver: bind to 127.0.0.1: " + reason);
  }
  port_ = ntohs(a.sin_port);
}

UdpReceiver::~UdpReceiver() { ::close(fd_); }

std::string UdpReceiver::next(int timeout_ms) const {
  pollfd p{fd_, POLLIN, 0};
  if (::poll(&p, 1, timeout_ms) != 1) return "";
  char buf[16384];
  const ssize_t r = ::recv(fd_, buf, sizeof buf, 0);
  return r > 0 ? std::string(buf, static_cast<size_t>(r)) : "";
}

std::vector<uint8_t> frame_stream_bytes(const std::vector<StreamRecord>& records) {
  if (records.empty()) throw std::runtime_error("frame_stream_bytes: no records");
  FrameStreamHeader header{};
  std::memcpy(header.magic, kFrameStreamMagic, sizeof header.magic);
  header.version = kFrameStreamVersion;
  header.camera_count = static_cast<uint32_t>(records[0].masks.size());
  for (size_t c = 0; c < records[0].masks.size(); ++c) {
    header.width[c] = static_cast<uint16_t>(records[0].masks[c].width);
    header.height[c] = static_cast<uint16_t>(records[0].masks[c].height);
  }
  std::vector<uint8_t> out;
  append_pod(out, header);
  for (const StreamRecord& r : records) {
    FrameSetRecordHeader rh{};
    std::memcpy(rh.magic, kFrameSetMagic, sizeof rh.magic);
    rh.pose_floats = static_cast<uint32_t>(r.pose.size());
    rh.sequence = r.sequence;
    rh.timestamp_ns = r.timestamp_ns;
    append_pod(out, rh);
    for (float v : r.pose) append_pod(out, v);
    for (const Mask& m : r.masks) out.insert(out.end(), m.pixels.begin(), m.pixels.end());
  }
  return out;
}

StreamRecord bar_record(uint64_t sequence, double angle_rad) {
  StreamRecord r;
  r.sequence = sequence;
  r.timestamp_ns = sequence * 33'333'333ull;
  r.pose = {static_cast<float>(angle_rad)};
  r.masks = bar_scene(angle_rad);
  return r;
}

std::vector<uint8_t> pgm_bytes(const Mask& mask, const char* comment) {
  std::string header = "P5\n";
  if (comment != nullptr) header += std::string("# ") + comment + "\n";
  header += std::to_string(mask.width) + " " + std::to_string(mask.height) + "\n255\n";
  std::vector<uint8_t> out(header.begin(), header.end());
  out.insert(out.end(), mask.pixels.begin(), mask.pixels.end());
  return out;
}

TempDir::TempDir() {
  const char* base = std::getenv("TMPDIR");
  std::string templ = std::string(base != nullptr && base[0] != '\0' ? base : "/tmp") +
                      "/mocap_runtime_test_XXXXXX";
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  if (::mkdtemp(buf.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  path_ = buf.data();
}

TempDir::~TempDir() {
  if (DIR* dir = ::opendir(path_.c_str())) {
    while (const dirent* e = ::readdir(dir)) {
      const std::string name = e->d_name;
      if (name != "." && name != "..") ::unlink((path_ + "/" + name).c_str());
    }
    ::closedir(dir);
  }
  ::rmdir(path_.c_str());
}

std::string TempDir::write(const std::string& name, const std::vector<uint8_t>& bytes) const {
  const std::string p = file(name);
  write_file_bytes(p, bytes);
  return p;
}

void write_file_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path);
}

void write_two_bar_frames(const std::string& dir, int32_t count) {
  for (int32_t i = 0; i < count; ++i) {
    const std::vector<Mask> masks = two_bar_scene(0.3 + 0.02 * i, 1.3 - 0.015 * i);
    for (int32_t c = 0; c < 2; ++c) {
      char name[64];
      std::snprintf(name, sizeof name, "/frame_%06d_cam%d.pgm", i, c);
      write_file_bytes(dir + name, pgm_bytes(masks[static_cast<size_t>(c)]));
    }
  }
}

std::vector<uint8_t> read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> read_lines(const std::string& path) {
  const std::vector<uint8_t> bytes = read_file_bytes(path);
  return split_lines(std::string(bytes.begin(), bytes.end()));
}

ScriptedSource::ScriptedSource(std::vector<std::vector<Entry>> per_camera)
    : script_(std::move(per_camera)), cursor_(script_.size(), 0),
      pixels_(static_cast<size_t>(kMaxFrameWidth) * kMaxFrameHeight, 255) {}

PullResult ScriptedSource::next_frames(const bool* advance, FrameSet& frames) {
  frames.camera_count = camera_count();
  for (int32_t c = 0; c < camera_count(); ++c) {
    if (!advance[c]) continue;
    if (cursor_[c] >= script_[c].size()) return PullResult::kEnd;
    const Entry& e = script_[c][cursor_[c]++];
    Frame& f = frames.frames[c];
    f.present = true;
    f.sequence = e.sequence;
    f.timestamp_ns = e.timestamp_ns;
    f.width = e.width;
    f.height = e.height;
    f.pixels = pixels_.data();
    ++delivered_;
  }
  return PullResult::kOk;
}

std::vector<std::string> mocapd_command() {
  std::vector<std::string> words;
  std::istringstream emulator(MOCAPD_EMULATOR);
  for (std::string w; emulator >> w;) words.push_back(w);
  words.push_back(MOCAPD_PATH);
  return words;
}

ProcessResult run_mocapd(const std::vector<std::string>& args,
                         const std::vector<uint8_t>& stdin_bytes) {
  TempDir dir;
  const std::string in_path = dir.write("stdin", stdin_bytes);
  const std::string out_path = dir.file("stdout"), err_path = dir.file("stderr");
  std::vector<std::string> words = mocapd_command();
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int in = ::open(in_path.c_str(), O_RDONLY);
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in < 0 || out < 0 || err < 0) ::_exit(127);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    ::execvp(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ProcessResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const std::vector<uint8_t> out = read_file_bytes(out_path), err = read_file_bytes(err_path);
  result.out.assign(out.begin(), out.end());
  result.err.assign(err.begin(), err.end());
  return result;
}

double json_number(const std::string& line, const std::string& key) {
  const std::string needle = "\"" + key + "\":";
  const size_t at = line.find(needle);
  if (at == std::string::npos) return std::nan("");
  return std::strtod(line.c_str() + at + needle.size(), nullptr);
}

std::string json_string(const std::string& line, const std::string& key) {
  const std::string needle = "\"" + key + "\":\"";
  const size_t at = line.find(needle);
  if (at == std::string::npos) return "";
  const size_t start = at + needle.size();
  return line.substr(start, line.find('"', start) - start);
}

std::vector<double> json_array(const std::string& line, const std::string& key) {
  std::vector<double> values;
  const std::string needle = "\"" + key + "\":[";
  const size_t at = line.find(needle);
  if (at == std::string::npos) return values;
  const char* p = line.c_str() + at + needle.size();
  while (*p != ']' && *p != '\0') {
    char* end = nullptr;
    values.push_back(std::strtod(p, &end));
    if (end == p) break;
    p = end;
    if (*p == ',') ++p;
  }
  return values;
}

}  // namespace mocap::test
