#include "mocap/offline/npy.h"

#include <cstring>
#include <fstream>

#include "mocap/sim/error.h"

namespace mocap::offline {
namespace {

const char* descr_of(NpyType type) {
  switch (type) {
    case NpyType::kUint8: return "|u1";
    case NpyType::kInt32: return "<i4";
    case NpyType::kFloat32: return "<f4";
    case NpyType::kFloat64: return "<f8";
  }
  return "";
}

int64_t bytes_of(NpyType type) {
  switch (type) {
    case NpyType::kUint8: return 1;
    case NpyType::kInt32: return 4;
    case NpyType::kFloat32: return 4;
    case NpyType::kFloat64: return 8;
  }
  return 0;
}

}  // namespace

int64_t NpyArray::size() const {
  int64_t s = 1;
  for (const int64_t d : shape) s *= d;
  return s;
}

void write_npy(const std::string& path, NpyType type, const void* data, int64_t rows, int64_t cols) {
  std::string shape = cols > 0 ? "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")"
                               : "(" + std::to_string(rows) + ",)";
  std::string header = std::string("{'descr': '") + descr_of(type) +
                       "', 'fortran_order': False, 'shape': " + shape + ", }";
  // Magic (6) + version (2) + header length (2) + header + '\n', padded to a multiple of 64.
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::ofstream out(path, std::ios::binary);
  if (!out) throw sim::error_at(path, 0, "cannot open for writing");
  const char magic[8] = {'\x93', 'N', 'U', 'M', 'P', 'Y', 1, 0};
  out.write(magic, 8);
  const uint16_t len = static_cast<uint16_t>(header.size());
  const char len_le[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
  out.write(len_le, 2);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  const int64_t count = rows * (cols > 0 ? cols : 1);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(count * bytes_of(type)));
  if (!out) throw sim::error_at(path, 0, "write failed");
}

void write_npy(const std::string& path, const std::vector<double>& data, int64_t rows, int64_t cols) {
  if (static_cast<int64_t>(data.size()) != rows * (cols > 0 ? cols : 1))
    throw sim::error_at(path, 0, "write_npy: data size does not match the shape");
  write_npy(path, NpyType::kFloat64, data.data(), rows, cols);
}

NpyArray read_npy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw sim::error_at(path, 0, "cannot open for reading");
  char magic[10];
  in.read(magic, 10);
  if (!in || std::memcmp(magic, "\x93NUMPY", 6) != 0) throw sim::error_at(path, 0, "not a .npy file (magic)");
  if (magic[6] != 1) throw sim::error_at(path, 0, "unsupported .npy version " + std::to_string(magic[6]));
  const uint16_t len = static_cast<uint16_t>(static_cast<uint8_t>(magic[8]) | (static_cast<uint8_t>(magic[9]) << 8));
  std::string header(len, '\0');
  in.read(header.data(), len);
  if (!in) throw sim::error_at(path, 0, "truncated .npy header");
  NpyArray array;
  const auto field = [&](const std::string& key) {
    const size_t at = header.find("'" + key + "'");
    if (at == std::string::npos) throw sim::error_at(path, 0, ".npy header has no field '" + key + "'");
    std::string value = header.substr(header.find(':', at) + 1);
    value.erase(0, value.find_first_not_of(' '));
    return value;
  };
  const auto starts_with = [](const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; };
  const std::string descr = field("descr");
  if (starts_with(descr, "'|u1'")) array.type = NpyType::kUint8;
  else if (starts_with(descr, "'<i4'")) array.type = NpyType::kInt32;
  else if (starts_with(descr, "'<f4'")) array.type = NpyType::kFloat32;
  else if (starts_with(descr, "'<f8'")) array.type = NpyType::kFloat64;
  else throw sim::error_at(path, 0, ".npy field 'descr' has an unsupported type");
  if (!starts_with(field("fortran_order"), "False")) throw sim::error_at(path, 0, ".npy field 'fortran_order' must be False");
  const std::string shape = field("shape");
  const size_t open = shape.find('('), close = shape.find(')');
  if (open == std::string::npos || close == std::string::npos) throw sim::error_at(path, 0, ".npy field 'shape' is malformed");
  std::string dims = shape.substr(open + 1, close - open - 1);
  size_t pos = 0;
  while (pos < dims.size()) {
    const size_t comma = dims.find(',', pos);
    const std::string token = dims.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    if (token.find_first_of("0123456789") != std::string::npos) array.shape.push_back(std::stoll(token));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  if (array.shape.empty() || array.shape.size() > 2) throw sim::error_at(path, 0, ".npy field 'shape' must have 1 or 2 dimensions");
  array.bytes.resize(static_cast<size_t>(array.size() * bytes_of(array.type)));
  in.read(reinterpret_cast<char*>(array.bytes.data()), static_cast<std::streamsize>(array.bytes.size()));
  if (!in) throw sim::error_at(path, 0, "truncated .npy data");
  return array;
}

std::vector<double> npy_as_doubles(const NpyArray& array, const std::string& path) {
  if (array.type != NpyType::kFloat64) throw sim::error_at(path, 0, ".npy field 'descr': expected '<f8'");
  std::vector<double> out(static_cast<size_t>(array.size()));
  std::memcpy(out.data(), array.bytes.data(), array.bytes.size());
  return out;
}

}  // namespace mocap::offline
