#include "mocap/runtime/device_list.h"

#include <dirent.h>
#include <fcntl.h>
#include <gpiod.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

namespace mocap {

namespace {

// /dev entries whose name is PREFIX followed by digits, sorted by number.
std::vector<std::string> dev_entries(const char* prefix) {
  std::vector<std::pair<long, std::string>> found;
  DIR* dir = ::opendir("/dev");
  if (dir == nullptr) return {};
  const size_t n = std::strlen(prefix);
  while (const dirent* e = ::readdir(dir)) {
    if (std::strncmp(e->d_name, prefix, n) != 0 || e->d_name[n] == '\0') continue;
    char* end = nullptr;
    const long number = std::strtol(e->d_name + n, &end, 10);
    if (*end != '\0') continue;
    found.emplace_back(number, std::string("/dev/") + e->d_name);
  }
  ::closedir(dir);
  std::sort(found.begin(), found.end());
  std::vector<std::string> paths;
  for (auto& f : found) paths.push_back(f.second);
  return paths;
}

int list_gpio(std::FILE* out, std::FILE* err) {
  int status = 0;
  const std::vector<std::string> chips = dev_entries("gpiochip");
  if (chips.empty()) std::fprintf(out, "gpio: no GPIO chips (/dev/gpiochip*)\n");
  for (const std::string& path : chips) {
    gpiod_chip* chip = gpiod_chip_open(path.c_str());
    if (chip == nullptr) {
      std::fprintf(err, "mocapd: --list: %s: cannot open: %s\n", path.c_str(), std::strerror(errno));
      status = 1;
      continue;
    }
    const unsigned lines = gpiod_chip_num_lines(chip);
    std::fprintf(out, "gpio: %s [%s] %u lines\n", gpiod_chip_name(chip), gpiod_chip_label(chip), lines);
    for (unsigned offset = 0; offset < lines; ++offset) {
      gpiod_line* line = gpiod_chip_get_line(chip, offset);
      if (line == nullptr) {
        std::fprintf(err, "mocapd: --list: %s line %u: %s\n", path.c_str(), offset, std::strerror(errno));
        status = 1;
        continue;
      }
      const char* name = gpiod_line_name(line);
      const char* consumer = gpiod_line_consumer(line);
      const bool output = gpiod_line_direction(line) == GPIOD_LINE_DIRECTION_OUTPUT;
      char used[96] = "unused";
      if (gpiod_line_is_used(line))
        std::snprintf(used, sizeof used, "used by %s", consumer != nullptr ? consumer : "the kernel");
      std::fprintf(out, "  %s:%u  %-16s %-6s %s%s\n", gpiod_chip_name(chip), offset,
                   name != nullptr ? name : "(unnamed)", output ? "output" : "input", used,
                   gpiod_line_active_state(line) == GPIOD_LINE_ACTIVE_STATE_LOW ? " active-low" : "");
    }
    gpiod_chip_close(chip);
  }
  return status;
}

int list_video(std::FILE* out, std::FILE* err) {
  int status = 0;
  const std::vector<std::string> devices = dev_entries("video");
  if (devices.empty()) std::fprintf(out, "video: no V4L2 devices (/dev/video*)\n");
  for (const std::string& path : devices) {
    const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
      std::fprintf(err, "mocapd: --list: %s: cannot open: %s\n", path.c_str(), std::strerror(errno));
      status = 1;
      continue;
    }
    v4l2_capability cap{};
    if (::ioctl(fd, VIDIOC_QUERYCAP, &cap) != 0) {
      std::fprintf(err, "mocapd: --list: %s: VIDIOC_QUERYCAP: %s\n", path.c_str(), std::strerror(errno));
      ::close(fd);
      status = 1;
      continue;
    }
    const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
    std::fprintf(out, "video: %s driver %s card \"%s\" bus %s%s%s\n", path.c_str(),
                 reinterpret_cast<const char*>(cap.driver), reinterpret_cast<const char*>(cap.card),
                 reinterpret_cast<const char*>(cap.bus_info),
                 (caps & V4L2_CAP_VIDEO_CAPTURE) != 0 ? " capture" : "",
                 (caps & V4L2_CAP_STREAMING) != 0 ? " streaming" : "");
    ::close(fd);
  }
  return status;
}

}  // namespace

int list_devices(std::FILE* out, std::FILE* err) {
  const int gpio = list_gpio(out, err);
  const int video = list_video(out, err);
  return gpio != 0 || video != 0 ? 1 : 0;
}

}  // namespace mocap
