#include "mocap/runtime/udp_output.h"

#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace mocap {

bool parse_udp_destination(const std::string& text, std::string& host, uint16_t& port,
                           std::string& error, const char* scheme) {
  const size_t colon = text.rfind(':');
  std::string h = colon == std::string::npos ? std::string() : text.substr(0, colon);
  const std::string p = colon == std::string::npos ? std::string() : text.substr(colon + 1);
  if (h.size() >= 2 && h.front() == '[' && h.back() == ']') h = h.substr(1, h.size() - 2);
  char* end = nullptr;
  const unsigned long value = p.empty() ? 0 : std::strtoul(p.c_str(), &end, 10);
  if (h.empty() || p.empty() || *end != '\0' || value < 1 || value > 65535 ||
      p.find_first_not_of("0123456789") != std::string::npos) {
    error = std::string(scheme) + ":" + text + ": expected " + scheme + ":HOST:PORT with PORT in 1..65535";
    return false;
  }
  host = h;
  port = static_cast<uint16_t>(value);
  return true;
}

UdpPoseOutput::~UdpPoseOutput() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpPoseOutput::open(const std::string& host, uint16_t port, const char* scheme) {
  std::snprintf(destination_, sizeof destination_, "%s:%s:%u", scheme, host.c_str(), unsigned{port});
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  char service[8];
  std::snprintf(service, sizeof service, "%u", unsigned{port});
  addrinfo* found = nullptr;
  const int rc = ::getaddrinfo(host.c_str(), service, &hints, &found);
  if (rc != 0) {
    error_.set("output %s: cannot resolve: %s", destination_, gai_strerror(rc));
    return false;
  }
  int last_errno = 0;
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      last_errno = errno;
      continue;
    }
    if (::connect(fd, a->ai_addr, a->ai_addrlen) == 0) {
      fd_ = fd;
      break;
    }
    last_errno = errno;
    ::close(fd);
  }
  ::freeaddrinfo(found);
  if (fd_ < 0) {
    error_.set("output %s: cannot connect a UDP socket: %s", destination_, std::strerror(last_errno));
    return false;
  }
  return true;
}

bool UdpPoseOutput::write_line(const char* line, size_t length) {
  for (;;) {
    const ssize_t r = ::send(fd_, line, length, 0);
    if (r == static_cast<ssize_t>(length)) return true;
    if (r < 0 && errno == EINTR) continue;
    if (r < 0 && errno == ECONNREFUSED) {  // nobody listening (yet): that line is lost, go on
      ++refused_;
      return true;
    }
    error_.set("output %s: send failed: %s", destination_,
               r < 0 ? std::strerror(errno) : "short datagram");
    return false;
  }
}

}  // namespace mocap
