// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, as zlib's crc32), for the blob (DESIGN §5).
#pragma once

#include <cstddef>
#include <cstdint>

namespace mocap {

/// CRC-32 of `size` bytes, continuing from `crc` (0 to start; pass a previous result to chain).
/// Matches zlib's crc32(crc, data, size). Never fails, never allocates.
uint32_t crc32(const uint8_t* data, size_t size, uint32_t crc = 0);

}  // namespace mocap
