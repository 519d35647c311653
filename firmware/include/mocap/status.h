// Status codes of the firmware core (DESIGN §6): no exceptions, no allocation. A Status carries a
// static description (its code), the name of the offending field, the value found and the limit it
// broke, so that one line can say e.g. "blob field n = 30000 is above the compiled capacity 20000".
#pragma once

#include <cstddef>
#include <cstdint>

namespace mocap {

enum class StatusCode : int32_t {
  kOk = 0,
  kInvalidArgument,     ///< a caller passed a null pointer, a negative size or a mismatched count
  kIoError,             ///< open/fstat/mmap failed; value = errno
  kMisaligned,          ///< a buffer or offset is not aligned; value = address or offset, limit = alignment
  kTruncated,           ///< fewer bytes than needed; value = bytes available, limit = bytes needed
  kBadMagic,            ///< the blob does not start with "LLEMOCAP"
  kUnsupportedVersion,  ///< value = version found, limit = newest version this reader knows
  kSizeMismatch,        ///< value = size found, limit = size expected
  kChecksumMismatch,    ///< value = CRC-32 stored, limit = CRC-32 computed
  kAboveCapacity,       ///< value = dimension found, limit = compiled capacity (or other upper bound)
  kBelowMinimum,        ///< value = dimension found, limit = smallest accepted value
  kNonzeroReserved,     ///< value = byte offset of the first nonzero reserved/padding byte
  kBadValue,            ///< a field has a value outside its domain; value = found, limit = expected
  kNotFinite,           ///< a float is NaN or infinite; value = element index
  kMissingSection,      ///< value = section id
  kDuplicateSection,    ///< value = section id
  kSectionOrder,        ///< sections overlap or are out of order; value = offset, limit = smallest allowed
  kEmptySilhouette,     ///< camera `value` has no person pixel
  kFullSilhouette,      ///< camera `value`'s silhouette touches all four image borders
  kFrameTooLarge,       ///< value = width or height, limit = capacity
  kNumericalFailure,    ///< the regularised Gram system was singular or not finite
  kNotInitialised,      ///< Estimator::estimate before a successful init
  kOutsideTrainedArea,  ///< the actor's root is beyond the trained placements; value = found, limit = bound
};

/// The static description of a code ("is above the compiled capacity"). Never fails, never null.
const char* status_code_text(StatusCode code);

/// The result of every fallible call in the core. Cheap to copy, owns nothing: `field` points to a
/// string literal (or, for kIoError, to the caller's path).
struct [[nodiscard]] Status {
  StatusCode code = StatusCode::kOk;
  const char* field = "";  ///< what was checked, e.g. "n", "section[2].crc32", "frame[1].width"
  int64_t value = 0;       ///< what was found
  int64_t limit = 0;       ///< the bound it broke (see StatusCode)

  constexpr bool ok() const { return code == StatusCode::kOk; }

  /// Writes a one-line message, NUL-terminated and truncated to `n` bytes, e.g.
  /// "n = 30000 is above the compiled capacity 20000". Returns `buf`. Never allocates.
  const char* format(char* buf, size_t n) const;
};

constexpr Status ok_status() { return Status{}; }
constexpr Status make_status(StatusCode code, const char* field, int64_t value = 0, int64_t limit = 0) {
  return Status{code, field, value, limit};
}

}  // namespace mocap
