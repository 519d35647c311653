// mocapd_main: parse the options, answer --help / --list / --check, or start up, run the loop
// until it ends or a signal stops it, and report the counters.
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>

#include "daemon_startup.h"
#include "mocap/runtime/daemon.h"

namespace mocap {

namespace {

volatile std::sig_atomic_t g_stop = 0;

extern "C" void on_stop_signal(int) { g_stop = 1; }

void install_signal_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a blocking read or sleep returns EINTR and we stop
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  // A closed stdout must show as a write error (counted, clean stop), not kill the process.
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGPIPE, &ignore, nullptr);
}

void write_all(int fd, const char* text, size_t length) {
  size_t done = 0;
  while (done < length) {
    const ssize_t r = ::write(fd, text + done, length - done);
    if (r > 0) {
      done += static_cast<size_t>(r);
    } else if (!(r < 0 && errno == EINTR)) {
      return;
    }
  }
}

}  // namespace

int mocapd_main(int argc, const char* const* argv, const MocapdExtensions& extensions) {
  DaemonOptions options;
  std::string error;
  if (!parse_daemon_args(argc, argv, options, error)) {
    std::fprintf(stderr, "mocapd: %s\n", error.c_str());
    return 2;
  }
  if (options.help) {
    std::fputs(daemon_usage().c_str(), stdout);
    return 0;
  }
  if (options.list) {
    if (extensions.list_devices == nullptr) {
      std::fprintf(stderr, "mocapd: --list: this mocapd was built without libgpiod\n");
      return 1;
    }
    return extensions.list_devices(stdout, stderr);
  }
  if (options.blob.empty()) {
    std::fprintf(stderr, "mocapd: --blob FILE is required (see mocapd --help)\n");
    return 2;
  }
  if (options.check) return check_blob(options.blob.c_str(), stdout, stderr);

  DaemonStartup started;
  if (!start_daemon(options, extensions, started, error)) {
    std::fprintf(stderr, "mocapd: %s\n", error.c_str());
    return 1;
  }
  std::fflush(stderr);
  install_signal_handlers();
  Daemon& daemon = *started.daemon;

  if (extensions.before_first_trigger != nullptr) extensions.before_first_trigger();
  const DaemonExit exit = daemon.run(&g_stop);
  if (extensions.after_last_trigger != nullptr) extensions.after_last_trigger();

  if (exit == DaemonExit::kError) {
    char reason[448];
    const int n = std::snprintf(reason, sizeof reason, "mocapd: %s\n", daemon.error());
    if (n > 0) write_all(STDERR_FILENO, reason, static_cast<size_t>(n) < sizeof reason
                                                    ? static_cast<size_t>(n) : sizeof reason - 1);
  }
  if (!options.bvh.empty()) {
    const bool recorded = started.bvh.error()[0] == '\0';
    const bool closed = started.bvh.close();
    if (!recorded || !closed) std::fprintf(stderr, "mocapd: %s\n", started.bvh.error());
  }
  if (started.vmc.error()[0] != '\0') std::fprintf(stderr, "mocapd: %s\n", started.vmc.error());
  char counters_line[kCountersLineCapacity];
  const size_t length = format_counters_json(daemon.counters(), counters_line,
                                             sizeof counters_line);
  write_all(STDERR_FILENO, counters_line, length);
  return exit == DaemonExit::kError ? 1 : 0;
}

}  // namespace mocap
