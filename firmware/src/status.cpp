#include "mocap/status.h"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace mocap {

const char* status_code_text(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return "ok";
    case StatusCode::kInvalidArgument: return "invalid argument";
    case StatusCode::kIoError: return "I/O error";
    case StatusCode::kMisaligned: return "misaligned";
    case StatusCode::kTruncated: return "truncated";
    case StatusCode::kBadMagic: return "bad magic";
    case StatusCode::kUnsupportedVersion: return "unsupported version";
    case StatusCode::kSizeMismatch: return "size mismatch";
    case StatusCode::kChecksumMismatch: return "checksum mismatch";
    case StatusCode::kAboveCapacity: return "above capacity";
    case StatusCode::kBelowMinimum: return "below minimum";
    case StatusCode::kNonzeroReserved: return "nonzero reserved byte";
    case StatusCode::kBadValue: return "bad value";
    case StatusCode::kNotFinite: return "not finite";
    case StatusCode::kMissingSection: return "missing section";
    case StatusCode::kDuplicateSection: return "duplicate section";
    case StatusCode::kSectionOrder: return "section out of order";
    case StatusCode::kEmptySilhouette: return "empty silhouette";
    case StatusCode::kFullSilhouette: return "frame-filling silhouette";
    case StatusCode::kFrameTooLarge: return "frame too large";
    case StatusCode::kNumericalFailure: return "numerical failure";
    case StatusCode::kNotInitialised: return "not initialised";
    case StatusCode::kOutsideTrainedArea: return "outside the trained area";
  }
  return "unknown status";
}

const char* Status::format(char* buf, size_t n) const {
  if (buf == nullptr || n == 0) return buf;
  const char* f = field != nullptr ? field : "";
  const long long v = static_cast<long long>(value);
  const long long l = static_cast<long long>(limit);
  switch (code) {
    case StatusCode::kOk: std::snprintf(buf, n, "ok"); break;
    case StatusCode::kInvalidArgument:
      std::snprintf(buf, n, "%s = %lld is an invalid argument (limit %lld)", f, v, l); break;
    case StatusCode::kIoError:
      // strerror returns a static string for known errnos; no allocation on glibc.
      std::snprintf(buf, n, "%s: %s (errno %lld)", f, std::strerror(static_cast<int>(value)), v); break;
    case StatusCode::kMisaligned:
      std::snprintf(buf, n, "%s = %lld is not a multiple of %lld bytes", f, v, l); break;
    case StatusCode::kTruncated:
      std::snprintf(buf, n, "%s: truncated, %lld bytes available, %lld needed", f, v, l); break;
    case StatusCode::kBadMagic:
      std::snprintf(buf, n, "%s: not a LLEMOCAP blob (bad magic)", f); break;
    case StatusCode::kUnsupportedVersion:
      std::snprintf(buf, n, "%s = %lld is newer than the newest supported %lld", f, v, l); break;
    case StatusCode::kSizeMismatch:
      std::snprintf(buf, n, "%s = %lld does not match the expected %lld", f, v, l); break;
    case StatusCode::kChecksumMismatch:
      std::snprintf(buf, n, "%s = 0x%08llx does not match the computed CRC-32 0x%08llx", f, v, l); break;
    case StatusCode::kAboveCapacity:
      std::snprintf(buf, n, "%s = %lld is above the limit %lld", f, v, l); break;
    case StatusCode::kBelowMinimum:
      std::snprintf(buf, n, "%s = %lld is below the minimum %lld", f, v, l); break;
    case StatusCode::kNonzeroReserved:
      std::snprintf(buf, n, "%s: nonzero reserved byte at offset %lld", f, v); break;
    case StatusCode::kBadValue:
      std::snprintf(buf, n, "%s = %lld is invalid (expected %lld)", f, v, l); break;
    case StatusCode::kNotFinite:
      std::snprintf(buf, n, "%s: element %lld is not finite", f, v); break;
    case StatusCode::kMissingSection:
      std::snprintf(buf, n, "%s: section id %lld is missing", f, v); break;
    case StatusCode::kDuplicateSection:
      std::snprintf(buf, n, "%s: section id %lld appears twice", f, v); break;
    case StatusCode::kSectionOrder:
      std::snprintf(buf, n, "%s = %lld overlaps earlier data ending at %lld", f, v, l); break;
    case StatusCode::kEmptySilhouette:
      std::snprintf(buf, n, "%s: camera %lld has an empty silhouette", f, v); break;
    case StatusCode::kFullSilhouette:
      std::snprintf(buf, n, "%s: camera %lld's silhouette fills the whole frame", f, v); break;
    case StatusCode::kFrameTooLarge:
      std::snprintf(buf, n, "%s = %lld is above the frame capacity %lld", f, v, l); break;
    case StatusCode::kNumericalFailure:
      std::snprintf(buf, n, "%s: regularised system singular or not finite (k = %lld)", f, v); break;
    case StatusCode::kNotInitialised:
      std::snprintf(buf, n, "%s: the estimator is not initialised", f); break;
    case StatusCode::kOutsideTrainedArea:
      std::snprintf(buf, n, "%s = %lld is outside the trained area (bound %lld)", f, v, l); break;
  }
  return buf;
}

}  // namespace mocap
