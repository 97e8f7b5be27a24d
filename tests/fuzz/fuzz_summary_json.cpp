// libFuzzer target: arbitrary bytes as a run's summary.json, which
// `compasscal report` and `apply` read back from an output folder
// (parseRunSummary).  An error must be a std::runtime_error naming the
// source with printable text only; a successful read must give texts of
// valid UTF-8 (they go into report.html as they are), and nothing may crash
// through the stack however deep the file nests (UBSan checks the numbers'
// casts to int).
#include <cstdint>
#include <stdexcept>
#include <string>

#include "compasscal/report/output_tables.h"
#include "fuzz_message.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace compasscal;
  const std::string source = "fuzz/summary.json";
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const RunSummary s = parseRunSummary(text, source);
    auto utf8 = [](const std::string& t) {
      if (validUtf8(t) != t) __builtin_trap();
    };
    utf8(s.cruise);
    for (const auto& w : s.warnings) utf8(w);
    for (const auto& k : s.skipped_stations) utf8(k.reason);
    for (const auto& w : s.station_warnings) utf8(w.text);
    for (const auto& kv : s.settings) utf8(kv.second);
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    if (m.compare(0, source.size(), source) != 0) __builtin_trap();
    fuzzmessage::requirePrintable(m);
  }
  return 0;
}
