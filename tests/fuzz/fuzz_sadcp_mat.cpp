// libFuzzer target: arbitrary bytes as a CODAS MATLAB file (readSadcpMat:
// the Level 5 structure check, then matio, which reads only from a path, so
// each input goes through a scratch file).  An error must be a
// std::exception naming the file, in printable ASCII; a successful read must have every array
// the size of its dimensions and plausible velocities.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "compasscal/io/sadcp_mat.h"
#include "fuzz_message.h"
#include "fuzz_scratch_file.h"
#include "fuzz_sadcp_profiles.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace compasscal;
  const std::string& path = fuzzscratch::write("fuzz_sadcp_mat", data, size);
  SadcpMatOptions o;
  o.year = 2015;  // (a file without its own year is otherwise refused before the arrays)
  try {
    const SadcpProfiles s = readSadcpMat(path, o);
    fuzzsadcp::requireConsistent(s);
  } catch (const std::exception& e) {
    if (std::string(e.what()).compare(0, path.size(), path) != 0) __builtin_trap();
    fuzzmessage::requirePrintable(e.what());
  }
  return 0;
}
