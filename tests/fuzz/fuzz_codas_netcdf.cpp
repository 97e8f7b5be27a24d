// libFuzzer target: arbitrary classic-format netCDF bytes as a CODAS short
// form SADCP file (readCodasNetcdfMemory).  An error must be a
// std::runtime_error naming the file, in printable ASCII; a successful read must have every
// array the size of its dimensions and plausible velocities.
#include <stdexcept>
#include <string>

#include "compasscal/io/codas_netcdf.h"
#include "fuzz_message.h"
#include "fuzz_netcdf_common.h"
#include "fuzz_sadcp_profiles.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace compasscal;
  if (!isClassicNetcdf(data, size)) return 0;
  try {
    const SadcpProfiles s = readCodasNetcdfMemory("fuzz.nc", data, size);
    fuzzsadcp::requireConsistent(s);
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).compare(0, 8, "fuzz.nc:") != 0) __builtin_trap();
    fuzzmessage::requirePrintable(e.what());
  }
  return 0;
}
