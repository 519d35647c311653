// NumPy .npy files (format version 1.0, little-endian, C order): the trainer exports preprocessed
// images, poses and its results in this format so that a peer implementation (scikit-learn) can
// read exactly what we computed on. Errors throw mocap::sim::Error naming the file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mocap::offline {

/// Element types we write: '|u1', '<i4', '<f4', '<f8'.
enum class NpyType { kUint8, kInt32, kFloat32, kFloat64 };

/// A loaded array: `shape` (1 or 2 dimensions), raw little-endian bytes in C order.
struct NpyArray {
  NpyType type = NpyType::kFloat64;
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;
  int64_t size() const;  ///< number of elements
};

/// Writes `data` (rows × cols elements of `type`, C order) to `path`; cols = 0 writes a 1-D array.
void write_npy(const std::string& path, NpyType type, const void* data, int64_t rows, int64_t cols);
void write_npy(const std::string& path, const std::vector<double>& data, int64_t rows, int64_t cols);

/// Reads an array written by write_npy or NumPy (the four types above, C order only).
NpyArray read_npy(const std::string& path);
/// The elements of a float64 array (throws if the file holds another type).
std::vector<double> npy_as_doubles(const NpyArray& array, const std::string& path);

}  // namespace mocap::offline
