// libFuzzer target: arbitrary classic-format netCDF bytes as our LADCP
// ensemble layout (readLadcpNetcdfMemory).  An error must be a
// std::runtime_error naming the file, in printable ASCII; a successful read must have every
// array the size of its dimensions.  A crash or sanitizer report is a bug.
#include <cmath>
#include <stdexcept>
#include <string>

#include "compasscal/io/ladcp_netcdf.h"
#include "fuzz_message.h"
#include "fuzz_netcdf_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace compasscal;
  if (!isClassicNetcdf(data, size)) return 0;
  try {
    const LadcpStationFile f = readLadcpNetcdfMemory("fuzz.nc", data, size);
    const LadcpCast& c = f.cast;
    const std::size_t J = c.ensembles(), B = c.bins();
    if (c.depth.size() != J || c.heading.size() != J || c.pitch.size() != J ||
        c.roll.size() != J || c.u.size() != J * B || c.v.size() != J * B || c.w.size() != J * B)
      __builtin_trap();
    for (std::size_t j = 1; j < J; ++j)
      if (!(c.time[j] > c.time[j - 1])) __builtin_trap();
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).compare(0, 8, "fuzz.nc:") != 0) __builtin_trap();
    fuzzmessage::requirePrintable(e.what());
  }
  return 0;
}
