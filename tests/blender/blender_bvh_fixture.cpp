// Host-side fixture of the Blender test (check_bvh_import.py): the two-bar model on the MakeHuman
// skeleton (tests/firmware/synthetic_model.h) and a short PGM clip of that scene, for mocapd to
// record as a BVH file.
//
// Usage: blender_bvh_fixture OUT_DIR FRAME_COUNT
// Writes OUT_DIR/model.blob and OUT_DIR/frames/frame_%06d_cam%d.pgm.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>

#include "blob_writer.h"
#include "runtime_test_support.h"
#include "synthetic_model.h"

namespace {

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "blender_bvh_fixture: %s\n", what.c_str());
  std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) fail("usage: blender_bvh_fixture OUT_DIR FRAME_COUNT");
  const std::string out = argv[1];
  const int count = std::atoi(argv[2]);
  if (count < 1 || count > 50) fail(std::string("FRAME_COUNT ") + argv[2] + ": expected 1..50 (the scene's sweep)");
  std::error_code error;
  std::filesystem::create_directories(out + "/frames", error);
  if (error) fail(out + "/frames: " + error.message());
  try {
    mocap::test::write_file_bytes(out + "/model.blob", mocap::write_blob(mocap::test::makehuman_two_bar_model(120, 77)));
    mocap::test::write_two_bar_frames(out + "/frames", count);
  } catch (const std::exception& e) {
    fail(e.what());
  }
  return 0;
}
