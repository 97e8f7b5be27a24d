// libFuzzer target: arbitrary classic-format netCDF bytes as a CODAS short
// form SADCP file (readCodasNetcdfMemory).  An error must be a
// std::runtime_error naming the file; a successful read must have every
// array the size of its dimensions and plausible velocities.
#include <cmath>
#include <stdexcept>
#include <string>

#include "compasscal/io/codas_netcdf.h"
#include "fuzz_netcdf_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace compasscal;
  if (!isClassicNetcdf(data, size)) return 0;
  try {
    const SadcpProfiles s = readCodasNetcdfMemory("fuzz.nc", data, size);
    const std::size_t T = s.profiles(), C = s.cells;
    if (s.lon.size() != T || s.lat.size() != T || s.depth.size() != T * C ||
        s.u.size() != T * C || s.v.size() != T * C)
      __builtin_trap();
    for (double x : s.u)
      if (std::isfinite(x) && std::fabs(x) > 20) __builtin_trap();
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).compare(0, 8, "fuzz.nc:") != 0) __builtin_trap();
  }
  return 0;
}
