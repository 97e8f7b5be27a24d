// Shared by the netCDF fuzz targets: only netCDF classic inputs (CDF-1, -2,
// -5) are passed on.  The HDF5 (netCDF-4) parser is libhdf5's, not ours,
// and is not instrumented; our readers' checks are the same for both.
#pragma once

#include <cstddef>
#include <cstdint>

inline bool isClassicNetcdf(const std::uint8_t* data, std::size_t size) {
  return size >= 4 && data[0] == 'C' && data[1] == 'D' && data[2] == 'F' &&
         (data[3] == 1 || data[3] == 2 || data[3] == 5);
}
