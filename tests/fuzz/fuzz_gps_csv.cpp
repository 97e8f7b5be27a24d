// libFuzzer target: arbitrary bytes as a GPS CSV file (readGpsCsv, which
// takes a path: each input goes through a scratch file).  An error must be
// a std::runtime_error naming the file with printable ASCII only; a
// successful read must give fixes in time order, positions in range.
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "compasscal/io/gps_csv.h"
#include "fuzz_message.h"
#include "fuzz_scratch_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace compasscal;
  const std::string& path = fuzzscratch::write("fuzz_gps_csv", data, size);
  try {
    const Navigation nav = readGpsCsv(path);
    if (nav.fixes.empty()) __builtin_trap();
    for (std::size_t k = 0; k < nav.fixes.size(); ++k) {
      const auto& f = nav.fixes[k];
      if (!(std::fabs(f.lat) <= 90) || !(f.lon >= -180 && f.lon < 180) || !std::isfinite(f.time))
        __builtin_trap();
      if (k > 0 && f.time < nav.fixes[k - 1].time) __builtin_trap();
    }
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    if (m.compare(0, path.size(), path) != 0) __builtin_trap();
    fuzzmessage::requirePrintable(m);
  }
  return 0;
}
