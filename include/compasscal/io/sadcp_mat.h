// compasscal: shipboard ADCP profiles from a CODAS / LDEO-style MATLAB file.
//
// Layout (as in the CODAS3 exports used with the LDEO LADCP software, e.g.
// WS1501_codas3_sadcp.mat): a MATLAB v5 (or v7.3/HDF5 if matio was built
// with it) file holding a struct (default name "adp") with fields
//   u, v      cells x profiles, velocity (cm/s unless notes.velocity_units
//             says "m/s"), NaN = no data, true north, absolute (ocean)
//   depth     cells (x 1), or cells x profiles: depth of the cell centre, m
//   tday      1 x profiles: decimal day of the year, ZERO-based
//             (tday = 0.0 is Jan 1 00:00 UTC; 12.25 is Jan 13 06:00 UTC)
//   matdate   1 x profiles (optional): MATLAB datenum, days since year 0
//             (719529.0 = 1970-01-01 00:00 UTC)
//   lon, lat  1 x profiles (optional): ship position, deg E / deg N (the CODAS
//             fill, beyond 1e37, read as NaN)
//   notes     struct (optional) of strings: velocity_units ("cm/s"),
//             tday_info ("2015 decimal year day"), ...
#pragma once

#include <string>

#include "compasscal/core/sadcp_profiles.h"

namespace compasscal {

/// Options of readSadcpMat.
struct SadcpMatOptions {
  /// Year that tday counts in (1900..2200); 0 = derive the time from
  /// matdate, or if absent from the year that starts notes.tday_info.  When
  /// a year is given and matdate is present, the two must agree to 1 s.
  int year = 0;
  /// Name of the struct variable in the file.
  std::string struct_name = "adp";
};

/// Read CODAS/LDEO SADCP profiles (see the layout above) into SadcpProfiles:
/// u, v in m/s (cm/s divided by 100), NaN kept as NaN, depth (m) repeated for
/// every profile when the file has one depth column, time as UTC s since
/// 1970 (utcSeconds(year, 1, 1) + tday * 86400, or (matdate - 719529) *
/// 86400), lon/lat NaN when the file has none.
/// Throws std::runtime_error naming the file and the variable or field when
/// the file cannot be opened or is not a MAT file, the struct or a required
/// field (u, v, depth, tday or matdate) is missing, a field is not a real
/// numeric array, the dimensions disagree, the velocity units are not
/// "cm/s" or "m/s", no year can be determined, or times disagree.
SadcpProfiles readSadcpMat(const std::string& path, const SadcpMatOptions& options = {});

}  // namespace compasscal
