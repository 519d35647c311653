// Host-side errors of the simulator (and the offline tools): one line that names the file and the
// line or field, caught at the CLI and printed before a non-zero exit (DESIGN §6).
#pragma once
#include <stdexcept>
#include <string>

namespace mocap::sim {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// "FILE:LINE: what" when the line is known (line > 0), "FILE: what" otherwise.
inline Error error_at(const std::string& file, int line, const std::string& what) {
  return Error(line > 0 ? file + ":" + std::to_string(line) + ": " + what : file + ": " + what);
}

}  // namespace mocap::sim
