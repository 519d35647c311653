// Host-side fixture of the Blender test (check_bvh_import.py): the two-bar model on the MakeHuman
// skeleton (tests/firmware/synthetic_model.h) and a short PGM clip of that scene, for mocapd to
// record as a BVH file.
//
// Usage: blender_bvh_fixture OUT_DIR FRAME_COUNT
// Writes OUT_DIR/model.blob and OUT_DIR/frames/frame_%06d_cam%d.pgm.
#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "blob_writer.h"
#include "runtime_test_support.h"
#include "synthetic_model.h"

namespace {

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "blender_bvh_fixture: %s\n", what.c_str());
  std::exit(1);
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) fail(path + ": " + std::strerror(errno));
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  if (std::fclose(f) != 0 || !ok) fail(path + ": write failed");
}

void make_dir(const std::string& path) {
  if (::mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) fail(path + ": " + std::strerror(errno));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) fail("usage: blender_bvh_fixture OUT_DIR FRAME_COUNT");
  const std::string out = argv[1];
  const int count = std::atoi(argv[2]);
  if (count < 1 || count > 100000) fail(std::string("FRAME_COUNT ") + argv[2] + ": expected 1..100000");
  make_dir(out);
  make_dir(out + "/frames");
  write_bytes(out + "/model.blob", mocap::write_blob(mocap::test::makehuman_two_bar_model(120, 77)));
  for (int i = 0; i < count; ++i) {
    // Both arms sweep inside the trained range (0.1..1.5 rad), each at its own pace.
    const double a = 0.8 + 0.6 * std::sin(0.4 * i), b = 0.8 - 0.6 * std::sin(0.25 * i);
    const std::vector<mocap::test::Mask> masks = mocap::test::two_bar_scene(a, b);
    for (int c = 0; c < 2; ++c) {
      char name[64];
      std::snprintf(name, sizeof name, "/frames/frame_%06d_cam%d.pgm", i, c);
      write_bytes(out + name, mocap::test::pgm_bytes(masks[static_cast<size_t>(c)]));
    }
  }
  return 0;
}
