// compasscal: our LADCP ensemble netCDF layout (one file per station and head).
//
// Dimensions: time (ensembles), bin.
// Variables:
//   time(time)          double  seconds since 1970-01-01 00:00:00 UTC
//   depth(time)         double  m, package depth, positive down
//   heading(time)       double  degree, measured, clockwise from magnetic north
//   pitch(time), roll(time)  double degree
//   bin_distance(bin)   double  m, vertical distance of the bin from the transducer
//   u, v, w(time, bin)  float   m/s, water relative to the package, earth
//                               coordinates from the measured heading, magnetic
//                               north (declination not applied); _FillValue NaN
// Global attributes: station (int), head ("down"/"up"), looks_down (0/1),
//   source, Conventions, compasscal_layout = "ladcp-ensembles-1".
#pragma once

#include <cstddef>
#include <string>

#include "compasscal/core/ladcp_cast.h"
#include "compasscal/io/netcdf_format.h"

namespace compasscal {

/// A station's cast as stored in one file.
struct LadcpStationFile {
  int station = 0;
  LadcpCast cast;
};

/// Write (temporary file + rename).  Throws std::runtime_error naming the path.
void writeLadcpNetcdf(const LadcpStationFile& data, const std::string& path,
                      NetcdfFormat format = NetcdfFormat::kNetcdf4);
/// Read; throws std::runtime_error naming the file and the variable or
/// attribute that is missing or malformed: every variable must have the
/// dimensions above (u, v, w stored (bin, time) are transposed); velocity
/// units attributes m/s, cm/s or mm/s are honoured (absent: m/s); time must
/// increase strictly; depths beyond 12 000 m, headings beyond 360 deg, bin
/// distances outside (0, 1000) m, velocities beyond 20 m/s or a median
/// horizontal speed above 2.5 m/s are refused (wrong units or fill values).
LadcpStationFile readLadcpNetcdf(const std::string& path);
/// The same from size bytes in memory (name is used in messages).
LadcpStationFile readLadcpNetcdfMemory(const std::string& name, const void* data,
                                       std::size_t size);

}  // namespace compasscal
