// Writes the seed blob for fuzz_blob: a valid 20-sample synthetic model in the newest format, with
// two parts and fixed crops (the two-bar model), so mutations reach the parts section and the
// crops. Usage: fuzz_seed_blob PATH
#include <cstdio>
#include <exception>

#include "synthetic_model.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s PATH\n", argv[0]);
    return 2;
  }
  try {
    mocap::save_blob(argv[1], mocap::test::two_bar_model(20, 0.1, 1.5, 3, 6, 4));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_seed_blob: %s\n", e.what());
    return 1;
  }
  return 0;
}
