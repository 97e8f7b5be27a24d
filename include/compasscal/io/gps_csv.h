// compasscal: ship navigation from a plain CSV file of GPS fixes.
//
// Format: a header line naming the columns, then one fix per line, fields
// separated by commas:
//
//     time,lat,lon
//     2015-01-13T06:07:54Z,26.9945,-79.6160
//     1421129275.0,26.9946,-79.6161
//
// * the header must contain "time", "lat" (or "latitude") and "lon" (or
//   "longitude"), in any order, case-insensitive; other columns are ignored;
// * time is ISO 8601 UTC ("YYYY-MM-DDThh:mm:ss[.fff][Z]", a space may replace
//   the T) or a plain number of seconds since 1970-01-01T00:00:00Z;
// * lat in degrees north [-90, 90], lon in degrees east [-180, 360) (mapped
//   to [-180, 180));
// * empty lines and lines starting with '#' are skipped; CRLF line ends and a
//   UTF-8 byte-order mark are accepted.
#pragma once

#include <cstddef>
#include <string>

#include "compasscal/core/navigation.h"

namespace compasscal {

/// Read GPS fixes from a CSV file (format above) into Navigation, sorted by
/// time (a stable sort: equal times keep file order).  Throws
/// std::runtime_error "path:line: problem" when the file cannot be opened,
/// the header lacks a time/lat/lon column, a line has more or fewer fields
/// than the header (a decimal comma), a time
/// or number cannot be parsed, a time zone other than Z is given, a value is
/// not finite or out of range, there are no fixes, or the file (a regular
/// file or a pipe) holds more than kMaxGpsCsvFileBytes.
Navigation readGpsCsv(const std::string& path);

/// The largest GPS CSV read, bytes (2 GiB; a year of fixes once a second
/// is about 1.5 GB).
constexpr std::size_t kMaxGpsCsvFileBytes = std::size_t{2} << 30;

}  // namespace compasscal
