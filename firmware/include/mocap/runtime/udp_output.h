// The UDP pose sink (`mocapd --output udp:HOST:PORT`, DESIGN §7): one datagram per JSON line,
// through a connected UDP socket set up at start-up, so that write_line() is one send(2) and
// never allocates. A receiver that is not listening (ICMP port unreachable, seen as
// ECONNREFUSED on a later send) loses those lines by the nature of UDP: they are counted in
// lines_refused(), not an error; any other send failure is.
#pragma once
#include <cstdint>
#include <string>

#include "mocap/runtime/output.h"

namespace mocap {

/// Splits "HOST:PORT" (HOST a name, an IPv4 address or [IPv6]). False with `error` naming
/// SCHEME:TEXT (udp: or vmc:, the --output value).
[[nodiscard]] bool parse_udp_destination(const std::string& text, std::string& host, uint16_t& port,
                                         std::string& error, const char* scheme = "udp");

class UdpPoseOutput final : public PoseOutput {
 public:
  UdpPoseOutput() = default;
  ~UdpPoseOutput() override;
  UdpPoseOutput(const UdpPoseOutput&) = delete;
  UdpPoseOutput& operator=(const UdpPoseOutput&) = delete;
  /// Start-up: resolves HOST (getaddrinfo, may allocate) and connects a UDP socket to it. False
  /// with error() naming the destination as SCHEME:HOST:PORT (the --output value).
  [[nodiscard]] bool open(const std::string& host, uint16_t port, const char* scheme = "udp");
  [[nodiscard]] bool write_line(const char* line, size_t length) override;
  [[nodiscard]] const char* error() const override { return error_.text; }
  /// Lines lost because nobody was listening.
  [[nodiscard]] uint64_t lines_refused() const { return refused_; }

 private:
  int fd_ = -1;
  ErrorLine error_;
  char destination_[160] = "";
  uint64_t refused_ = 0;
};

}  // namespace mocap
