#include <doctest/doctest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "mocap/offline/npy.h"
#include "mocap/sim/error.h"

using namespace mocap::offline;

TEST_SUITE("offline.npy") {
  TEST_CASE("a written float64 matrix reads back with its shape and values") {
    const std::string path = "test_npy_roundtrip.npy";
    const std::vector<double> v = {1.5, -2.0, 3.25, 1e-300, 7.0, 8.0};
    write_npy(path, v, 2, 3);
    const NpyArray a = read_npy(path);
    CHECK(a.type == NpyType::kFloat64);
    CHECK(a.shape == std::vector<int64_t>{2, 3});
    CHECK(npy_as_doubles(a, path) == v);
    std::remove(path.c_str());
  }

  TEST_CASE("a uint8 vector keeps its type and a 1-D shape") {
    const std::string path = "test_npy_u8.npy";
    const std::vector<uint8_t> v = {0, 1, 1, 0, 1};
    write_npy(path, NpyType::kUint8, v.data(), 5, 0);
    const NpyArray a = read_npy(path);
    CHECK(a.type == NpyType::kUint8);
    CHECK(a.shape == std::vector<int64_t>{5});
    CHECK(a.bytes == v);
    CHECK_THROWS_AS((void)npy_as_doubles(a, path), mocap::sim::Error);
    std::remove(path.c_str());
  }

  TEST_CASE("a file that is not .npy is rejected with its name") {
    const std::string path = "test_npy_bad.npy";
    std::FILE* f = std::fopen(path.c_str(), "wb");
    std::fputs("not numpy at all", f);
    std::fclose(f);
    std::string message;
    try {
      (void)read_npy(path);
    } catch (const mocap::sim::Error& e) {
      message = e.what();
    }
    CHECK(message == "test_npy_bad.npy: not a .npy file (magic)");
    std::remove(path.c_str());
  }
}
