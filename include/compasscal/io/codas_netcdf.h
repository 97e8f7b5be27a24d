// compasscal: shipboard ADCP in the CODAS "short form" netCDF written by
// UHDAS/pycurrents (adcpsect / `netcdf` export): dimensions time, depth_cell;
// time(time) "days since YYYY-01-01 00:00:00"; lon, lat(time) degrees;
// depth(time, depth_cell) m; u, v(time, depth_cell) m/s; missing_value 1e38;
// pflag(time, depth_cell) editing flags (non-zero = flagged).
#pragma once

#include <cstddef>
#include <string>

#include "compasscal/core/sadcp_profiles.h"
#include "compasscal/io/netcdf_format.h"

namespace compasscal {

/// Read a CODAS short-form file.  Values equal to missing_value or
/// _FillValue (or larger than 1e37) and cells with a non-zero pflag become
/// NaN.  Every variable must have its dimensions above ((depth_cell, time)
/// is transposed); the u, v units attribute is honoured (m/s, cm/s, mm/s;
/// absent: m/s).  Throws std::runtime_error naming the file and the
/// variable on a malformed file, times that do not increase strictly,
/// positions outside +-90/+-360 deg, depths outside [-10, 12000] m,
/// velocities beyond 20 m/s, or a median speed above 2.5 m/s or (20 values
/// or more) below 0.5 cm/s: wrong units.
SadcpProfiles readCodasNetcdf(const std::string& path);
/// The same from size bytes in memory (name is used in messages).
SadcpProfiles readCodasNetcdfMemory(const std::string& name, const void* data, std::size_t size);

/// Write the same layout (u, v, depth, lon, lat, time, pflag, pg, and uship,
/// vship from centred differences of the positions;
/// cruise_id and sonar as global attributes); temporary file + rename.
/// The time origin is Jan 1 of the year of the first profile.
void writeCodasNetcdf(const SadcpProfiles& sadcp, const std::string& cruise_id,
                      const std::string& path, NetcdfFormat format = NetcdfFormat::kNetcdf4);

}  // namespace compasscal
