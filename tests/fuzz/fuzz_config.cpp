// libFuzzer target: arbitrary text as a cruise config (cruiseConfigFromText)
// in a folder holding a few input files, so that both the refusals and the
// accepted configs are reached.  A refusal must be a ConfigError naming the
// file, in printable ASCII; a crash, a hang, unbounded memory or a sanitizer report is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "compasscal/app/cruise_config.h"
#include "compasscal/io/yaml_fields.h"
#include "fuzz_message.h"

namespace {
std::string g_folder;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  char tmpl[] = "/tmp/compasscal_fuzz_config_XXXXXX";
  const char* d = ::mkdtemp(tmpl);
  if (!d) std::abort();
  g_folder = d;
  for (const char* f : {"sadcp.nc", "sta_001.nc", "sta_002.nc", "a.000", "b.000", "c.cnv",
                        "truth.csv", "nav.csv"})
    std::ofstream(g_folder + "/" + f) << "x";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace compasscal;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const CruiseConfig c = cruiseConfigFromText(text, "fuzz.yaml", g_folder);
    if (c.raw_stations.size() > 100000) __builtin_trap();
  } catch (const ConfigError& e) {
    if (std::string(e.what()).find("fuzz.yaml") == std::string::npos &&
        std::string(e.what()).find(g_folder) == std::string::npos)
      __builtin_trap();
    fuzzmessage::requirePrintable(e.what());
  } catch (const std::exception&) {
    // another error with a message (e.g. a scenario's value): not a crash
  }
  return 0;
}
