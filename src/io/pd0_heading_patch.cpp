// compasscal: headings of a PD0 file rewritten in place (see
// pd0_heading_patch.h).
#include "compasscal/io/pd0_heading_patch.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "compasscal/core/conventions.h"
#include "compasscal/io/pd0_layout.h"

namespace compasscal {

namespace {

using pd0::put16;
using pd0::s16;
using pd0::u16;
constexpr std::int16_t kBad = pd0::kBadVelocity;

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
    using H = pd0::Header;
    using V = pd0::VariableLeader;
    if (p + H::kMinBytes > b.size() || b[p] != H::kIdByte || b[p + 1] != H::kIdByte)
      fail("no ensemble header");
    const std::size_t nbytes = u16(&b[p + H::kByteCount]);
    const std::size_t ntypes = b[p + H::kDataTypes];
    if (p + nbytes + 2 > b.size() || H::bytes(ntypes) > nbytes) fail("ensemble runs past the end");
    std::size_t var = 0, vel = 0, bt = 0;
    for (std::size_t t = 0; t < ntypes; ++t) {
      const std::size_t off = u16(&b[p + H::kOffsets + 2 * t]);
      if (off + 2 > nbytes) fail("data type offset beyond the ensemble");
      const unsigned id = u16(&b[p + off]);
      if (id == pd0::kVariableLeaderId) var = off;
      if (id == pd0::kVelocityId) vel = off;
      if (id == pd0::kBottomTrackId) bt = off;
    }
    if (var == 0 || var + V::kHeading + 2 > nbytes) fail("no variable leader");
    const long old_cdeg = static_cast<long>(u16(&b[p + var + V::kHeading]));
    long new_cdeg = std::lround(wrap360(heading[k]) * 100.0);
    if (new_cdeg >= 36000) new_cdeg -= 36000;
    put16(&b[p + var + V::kHeading], static_cast<unsigned>(new_cdeg));
    ++rep.ensembles_patched;
    if (earth) {
      const double c = wrap180((new_cdeg - old_cdeg) * V::kCentiDegToDeg) * kDegToRad;
      const double cc = std::cos(c), sc = std::sin(c);
      if (vel != 0 && beams >= 2 && vel + pd0::Profile::velocityBytes(cells * beams) <= nbytes)
        for (std::size_t cell = 0; cell < cells; ++cell) {
          std::uint8_t* e = &b[p + vel + pd0::Profile::kData + 2 * (cell * beams)];
          if (turnPair(e, e + 2, cc, sc)) ++rep.velocity_pairs_turned;
        }
      using B = pd0::BottomTrack;
      if (bt != 0 && bt + B::kVelocity + 8 <= nbytes) {
        std::uint8_t* e = &b[p + bt + B::kVelocity];
        if (turnPair(e, e + 2, cc, sc)) ++rep.bottom_track_turned;
      }
    }
    put16(&b[p + nbytes], pd0::checksum(&b[p], nbytes));
  }
  return rep;
}

}  // namespace compasscal
