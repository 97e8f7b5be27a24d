// compasscal: shipboard ADCP in the CODAS "short form" netCDF written by
// UHDAS/pycurrents (adcpsect / `netcdf` export): dimensions time, depth_cell;
// time(time) "days since YYYY-01-01 00:00:00"; lon, lat(time) degrees;
// depth(time, depth_cell) m; u, v(time, depth_cell) m/s; missing_value 1e38;
// pflag(time, depth_cell) editing flags (non-zero = flagged).
#pragma once

#include <string>

#include "compasscal/core/sadcp_profiles.h"

namespace compasscal {

/// Read a CODAS short-form file.  Values equal to missing_value (or larger
/// than 1e37) and cells with a non-zero pflag become NaN.  Throws
/// std::runtime_error naming the file and the variable on a malformed file.
SadcpProfiles readCodasNetcdf(const std::string& path);

/// Write the same layout (u, v, depth, lon, lat, time, pflag, pg, and uship,
/// vship from centred differences of the positions;
/// cruise_id and sonar as global attributes); temporary file + rename.
/// The time origin is Jan 1 of the year of the first profile.
void writeCodasNetcdf(const SadcpProfiles& sadcp, const std::string& cruise_id,
                      const std::string& path);

}  // namespace compasscal
