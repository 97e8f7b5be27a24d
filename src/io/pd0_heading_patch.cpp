// compasscal: headings of a PD0 file rewritten in place (see
// pd0_heading_patch.h).
#include "compasscal/io/pd0_heading_patch.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "compasscal/core/conventions.h"

namespace compasscal {

namespace {

constexpr std::int16_t kBad = -32768;

unsigned u16(const std::uint8_t* p) { return p[0] | (p[1] << 8); }
std::int16_t s16(const std::uint8_t* p) { return static_cast<std::int16_t>(u16(p)); }
void put16(std::uint8_t* p, unsigned v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>((v >> 8) & 0xFF);
}

/// Turn the (E, N) pair at p, p + 2 clockwise by c (radians); false when bad.
bool turnPair(std::uint8_t* e, std::uint8_t* n, double cos_c, double sin_c) {
  const std::int16_t ue = s16(e), vn = s16(n);
  if (ue == kBad || vn == kBad) return false;
  const double u = ue * cos_c + vn * sin_c;
  const double v = -ue * sin_c + vn * cos_c;
  auto clamp = [](double x) {
    const long r = std::lround(x);
    return static_cast<std::int16_t>(r > 32767 ? 32767 : (r < -32767 ? -32767 : r));
  };
  put16(e, static_cast<std::uint16_t>(clamp(u)));
  put16(n, static_cast<std::uint16_t>(clamp(v)));
  return true;
}

}  // namespace

Pd0HeadingPatchReport patchPd0Headings(std::vector<std::uint8_t>* bytes, const Pd0File& f,
                                       const std::vector<double>& heading) {
  if (heading.size() != f.ensembles.size())
    throw std::invalid_argument(f.source + ": " + std::to_string(heading.size()) +
                                " new headings for " + std::to_string(f.ensembles.size()) +
                                " ensembles");
  const bool earth = f.config.coordinates == Pd0Coordinates::Earth;
  const std::size_t cells = static_cast<std::size_t>(f.config.cells);
  const std::size_t beams = static_cast<std::size_t>(f.config.beams);
  Pd0HeadingPatchReport rep;
  std::vector<std::uint8_t>& b = *bytes;
  for (std::size_t k = 0; k < f.ensembles.size(); ++k) {
    if (!std::isfinite(heading[k])) {
      ++rep.ensembles_left;
      continue;
    }
    const std::size_t p = f.ensembles[k].byte_offset;
    auto fail = [&](const std::string& what) {
      throw std::invalid_argument(f.source + ": byte offset " + std::to_string(p) + ": " + what);
    };
    if (p + 6 > b.size() || b[p] != 0x7F || b[p + 1] != 0x7F) fail("no ensemble header");
    const std::size_t nbytes = u16(&b[p + 2]);
    const std::size_t ntypes = b[p + 5];
    if (p + nbytes + 2 > b.size() || 6 + 2 * ntypes > nbytes) fail("ensemble runs past the end");
    std::size_t var = 0, vel = 0, bt = 0;
    for (std::size_t t = 0; t < ntypes; ++t) {
      const std::size_t off = u16(&b[p + 6 + 2 * t]);
      if (off + 2 > nbytes) fail("data type offset beyond the ensemble");
      const unsigned id = u16(&b[p + off]);
      if (id == 0x0080) var = off;
      if (id == 0x0100) vel = off;
      if (id == 0x0600) bt = off;
    }
    if (var == 0 || var + 20 > nbytes) fail("no variable leader");
    const long old_cdeg = static_cast<long>(u16(&b[p + var + 18]));
    long new_cdeg = std::lround(wrap360(heading[k]) * 100.0);
    if (new_cdeg >= 36000) new_cdeg -= 36000;
    put16(&b[p + var + 18], static_cast<unsigned>(new_cdeg));
    ++rep.ensembles_patched;
    if (earth) {
      const double c = wrap180((new_cdeg - old_cdeg) * 0.01) * kDegToRad;
      const double cc = std::cos(c), sc = std::sin(c);
      if (vel != 0 && beams >= 2 && vel + 2 + 2 * cells * beams <= nbytes)
        for (std::size_t cell = 0; cell < cells; ++cell) {
          std::uint8_t* e = &b[p + vel + 2 + 2 * (cell * beams)];
          if (turnPair(e, e + 2, cc, sc)) ++rep.velocity_pairs_turned;
        }
      if (bt != 0 && bt + 32 <= nbytes) {
        std::uint8_t* e = &b[p + bt + 24];
        if (turnPair(e, e + 2, cc, sc)) ++rep.bottom_track_turned;
      }
    }
    unsigned sum = 0;
    for (std::size_t i = 0; i < nbytes; ++i) sum += b[p + i];
    put16(&b[p + nbytes], sum & 0xFFFF);
  }
  return rep;
}

}  // namespace compasscal
