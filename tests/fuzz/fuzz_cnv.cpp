// libFuzzer target: arbitrary bytes as a Sea-Bird .cnv file (readCtdCnv from
// a stream) and the time-series check the raw route applies.  An error must
// be a std::runtime_error whose message is printable ASCII (a binary file
// must not put raw bytes into our outputs); a successful read must be
// consistent.  Anything else, a crash or a sanitizer report is a bug.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "compasscal/io/ctd_cnv.h"
#include "fuzz_message.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace compasscal;
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const CtdCast c = readCtdCnv(in, "fuzz.cnv");
    const std::size_t n = c.scans();
    if (c.values.size() != n * c.column_names.size() || c.time.size() != n ||
        (!c.elapsed_s.empty() && c.elapsed_s.size() != n))
      __builtin_trap();
    requireCtdTimeSeries(c);
  } catch (const std::runtime_error& e) {
    fuzzmessage::requirePrintable(e.what());
  }
  return 0;
}
