// compasscal: which netCDF format our writers produce.
#pragma once

namespace compasscal {

/// kNetcdf4: HDF5-based netCDF-4 (the default, what the tools read);
/// kClassic: the 64-bit-offset classic format (CDF-2), e.g. for the fuzz
/// seeds, whose parser is netCDF-C's own rather than HDF5's.
enum class NetcdfFormat { kNetcdf4, kClassic };

}  // namespace compasscal
