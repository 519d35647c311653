// Guest helper of the mocapd HIL test (payloads/mocapd/run.sh, phase udp): receives UDP
// datagrams on 127.0.0.1:PORT and writes each as one line to OUT, until IDLE_MS pass without one
// (busybox's nc has no UDP). Prints "listening" on stderr once bound, and a JSON summary on stdout.
// Usage: hil_udp_listen PORT IDLE_MS OUT
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: hil_udp_listen PORT IDLE_MS OUT\n");
    return 2;
  }
  const int port = std::atoi(argv[1]);
  const int idle_ms = std::atoi(argv[2]);
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    std::fprintf(stderr, "hil_udp_listen: cannot bind 127.0.0.1:%d: %s\n", port, std::strerror(errno));
    return 1;
  }
  std::FILE* out = std::fopen(argv[3], "w");
  if (out == nullptr) {
    std::fprintf(stderr, "hil_udp_listen: %s: %s\n", argv[3], std::strerror(errno));
    return 1;
  }
  std::fprintf(stderr, "hil_udp_listen: listening on 127.0.0.1:%d\n", port);
  static char buf[65536];
  long datagrams = 0, without_newline = 0;
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    const int ready = poll(&p, 1, idle_ms);
    if (ready == 0) break;
    if (ready < 0) {
      if (errno == EINTR) continue;
      return 1;
    }
    const ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n <= 0) continue;
    ++datagrams;
    if (buf[n - 1] != '\n') ++without_newline;
    std::fwrite(buf, 1, static_cast<size_t>(n), out);
    if (buf[n - 1] != '\n') std::fputc('\n', out);
  }
  std::fclose(out);
  std::printf("{\"datagrams\":%ld,\"without_newline\":%ld}\n", datagrams, without_newline);
  return 0;
}
