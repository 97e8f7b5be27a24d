// libFuzzer target: decode arbitrary bytes as PD0, then run every consumer
// of the decode (transforms, LadcpCast conversion).  Pd0Error is the only
// exception allowed; anything else, a crash, a sanitizer report or a hang is
// a bug.  Built by the COMPASSCAL_BUILD_FUZZERS block of CMakeLists.txt; run
// with scripts/fuzz pd0 SECONDS.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "compasscal/io/pd0_cast.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/io/rdi_transform.h"

namespace {

// Exercise one buffer; returns normally unless an invariant breaks.
void exercise(const std::uint8_t* data, std::size_t size) {
  using namespace compasscal;
  Pd0File f;
  try {
    f = decodePd0(data, size, "<fuzz>");
  } catch (const Pd0Error&) {
    return;
  }
  // Invariants of a successful decode.
  const std::size_t ncb = static_cast<std::size_t>(f.config.cells) *
                          static_cast<std::size_t>(f.config.beams);
  for (const Pd0Ensemble& e : f.ensembles) {
    if (e.byte_offset >= size || e.velocity_mm_s.size() != ncb ||
        e.correlation.size() != ncb || e.echo_intensity.size() != ncb ||
        e.percent_good.size() != ncb) {
      __builtin_trap();
    }
  }
  if (f.report.ensembles_decoded != f.ensembles.size()) __builtin_trap();
  try {
    const Pd0Velocities rec = recordedVelocities(f);
    if (rec.vel.size() != f.ensembles.size() * static_cast<std::size_t>(f.config.cells) * 4)
      __builtin_trap();
    const Pd0Velocities earth = toEarthVelocities(f);
    (void)earth;
    if (f.config.coordinates == Pd0Coordinates::Beam ||
        f.config.coordinates == Pd0Coordinates::Instrument) {
      (void)toInstrumentVelocities(f);
    }
    const LadcpCast cast = pd0ToLadcpCast(f);
    if (cast.u.size() != cast.ensembles() * cast.bins()) __builtin_trap();
  } catch (const Pd0Error&) {
    // e.g. fewer than 4 beams: a clear refusal is fine
  }
}

// Random bytes rarely carry a valid checksum, which would keep the fuzzer at
// the framing layer.  A copy with every header's checksum recomputed lets it
// reach the block decoders too.
std::vector<std::uint8_t> withFixedChecksums(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> b(data, data + size);
  std::size_t p = 0;
  while (p + 6 <= b.size()) {
    const std::size_t nbytes = b[p + 2] | (b[p + 3] << 8);
    if (b[p] == 0x7F && b[p + 1] == 0x7F && nbytes >= 8 && p + nbytes + 2 <= b.size()) {
      unsigned sum = 0;
      for (std::size_t i = 0; i < nbytes; ++i) sum += b[p + i];
      b[p + nbytes] = static_cast<std::uint8_t>(sum & 0xFF);
      b[p + nbytes + 1] = static_cast<std::uint8_t>((sum >> 8) & 0xFF);
      p += nbytes + 2;
    } else {
      ++p;
    }
  }
  return b;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  exercise(data, size);
  const std::vector<std::uint8_t> fixed = withFixedChecksums(data, size);
  exercise(fixed.data(), fixed.size());
  return 0;
}
