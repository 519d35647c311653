#include "mocap/offline/report_file.h"

#include <cstdio>
#include <fstream>

#include "mocap/sim/error.h"

namespace mocap::offline {

void write_report_file(const std::string& path, const std::string& text) {
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial, std::ios::binary);
    out << text;
    out.flush();
    if (!out) {
      std::remove(partial.c_str());
      throw sim::error_at(path, 0, "write failed");
    }
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) {
    std::remove(partial.c_str());
    throw sim::error_at(path, 0, "cannot rename the finished report into place");
  }
}

void require_writable_report(const std::string& path, const std::string& what) {
  const std::string probe = path + ".partial";
  if (!std::ofstream(probe)) throw sim::error_at(path, 0, "cannot write " + what + " here");
  std::remove(probe.c_str());
}

}  // namespace mocap::offline
