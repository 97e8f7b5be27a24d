// compasscal: PD0 encoder (see include/compasscal/pd0_writer.h).
#include "compasscal/io/pd0_writer.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "compasscal/io/atomic_file.h"
#include "compasscal/io/cnv_writer.h"
#include "compasscal/core/conventions.h"
#include "compasscal/io/rdi_transform.h"

namespace compasscal {

namespace {

constexpr std::size_t kFixedLen = 59;
constexpr std::size_t kVariableLen = 65;
constexpr std::size_t kBottomLen = 87;
constexpr std::int16_t kBad = -32768;
// Weight of the error velocity (which should be 0) against the largest
// u/v/w error when choosing floor or ceiling of the beam velocities.
constexpr double kErrorVelocityWeight = 0.2;

void put16(std::vector<std::uint8_t>& b, std::size_t at, unsigned v) {
  b[at] = static_cast<std::uint8_t>(v & 0xFF);
  b[at + 1] = static_cast<std::uint8_t>((v >> 8) & 0xFF);
}
void put32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) b[at + k] = static_cast<std::uint8_t>((v >> (8 * k)) & 0xFF);
}
void fail(const std::string& what) { throw std::invalid_argument("PD0 writer: " + what); }

int frequencyCode(double khz) {
  static const double kF[6] = {75, 150, 300, 600, 1200, 2400};
  for (int k = 0; k < 6; ++k)
    if (khz == kF[k]) return k;
  fail("frequency " + std::to_string(khz) + " kHz is not 75, 150, 300, 600, 1200 or 2400");
  return 0;
}
int angleCode(double deg) {
  if (deg == 15) return 0;
  if (deg == 20) return 1;
  if (deg == 30) return 2;
  fail("beam angle " + std::to_string(deg) + " deg is not 15, 20 or 30");
  return 0;
}

/// 4x4 inverse by Gauss-Jordan elimination with partial pivoting.
Matrix4 invert(const Matrix4& m) {
  Matrix4 a = m, inv{};
  for (int i = 0; i < 4; ++i) inv[i][i] = 1.0;
  for (int c = 0; c < 4; ++c) {
    int p = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::fabs(a[r][c]) > std::fabs(a[p][c])) p = r;
    std::swap(a[c], a[p]);
    std::swap(inv[c], inv[p]);
    const double d = a[c][c];
    for (int k = 0; k < 4; ++k) {
      a[c][k] /= d;
      inv[c][k] /= d;
    }
    for (int r = 0; r < 4; ++r) {
      if (r == c) continue;
      const double f = a[r][c];
      for (int k = 0; k < 4; ++k) {
        a[r][k] -= f * a[c][k];
        inv[r][k] -= f * inv[c][k];
      }
    }
  }
  return inv;
}

/// Round to the 0.01 unit of RDI's attitude fields.
long hundredths(double x) { return std::lround(x * 100.0); }

}  // namespace

std::vector<std::uint16_t> pd0WriterOffsets(int cells, bool bottom_track_block) {
  const std::size_t ntypes = bottom_track_block ? 7 : 6;
  const std::size_t nc = static_cast<std::size_t>(cells) * 4;
  std::vector<std::uint16_t> off;
  std::size_t at = 6 + 2 * ntypes;
  off.push_back(static_cast<std::uint16_t>(at));
  at += kFixedLen;
  off.push_back(static_cast<std::uint16_t>(at));
  at += kVariableLen;
  off.push_back(static_cast<std::uint16_t>(at));
  at += 2 + 2 * nc;
  for (int k = 0; k < 3; ++k) {
    off.push_back(static_cast<std::uint16_t>(at));
    at += 2 + nc;
  }
  if (bottom_track_block) off.push_back(static_cast<std::uint16_t>(at));
  return off;
}

std::vector<std::uint8_t> encodePd0(const LadcpCast& cast, const Pd0WriteOptions& opt) {
  const std::size_t nj = cast.ensembles();
  const std::size_t nc = cast.bins();
  if (nj == 0) fail("the cast has no ensembles");
  if (nc < 1 || nc > 255) fail("the cast has " + std::to_string(nc) + " bins, need 1..255");
  if (cast.u.size() != nj * nc || cast.v.size() != nj * nc || cast.w.size() != nj * nc)
    fail("u, v, w must hold ensembles x bins values");
  if (cast.heading.size() != nj || cast.pitch.size() != nj || cast.roll.size() != nj)
    fail("heading, pitch, roll must hold one value per ensemble");
  if (opt.record_pressure && cast.depth.size() != nj)
    fail("record_pressure needs one package depth per ensemble");
  const double bin1 = cast.bin_distance[0];
  const double cell = nc > 1 ? cast.bin_distance[1] - cast.bin_distance[0] : bin1;
  if (!(bin1 > 0) || !(cell > 0) || bin1 > 655 || cell > 655)
    fail("bin distances must be > 0 and < 655 m");
  for (std::size_t c = 1; c < nc; ++c)
    if (std::fabs(cast.bin_distance[c] - (bin1 + c * cell)) > 1e-6)
      fail("bin distances are not equally spaced (bin " + std::to_string(c) + ")");
  if (opt.first_ensemble < 1) fail("first_ensemble must be >= 1");
  if (opt.coordinates != Pd0Coordinates::Beam && opt.coordinates != Pd0Coordinates::Earth)
    fail("coordinates must be beam or earth");
  if (!(opt.salinity_ppt >= 0 && opt.salinity_ppt <= 40)) fail("salinity outside 0..40 ppt");
  if (!(opt.temperature_c >= -5 && opt.temperature_c <= 40)) fail("temperature outside -5..40 C");
  if (!(opt.sound_speed_m_s >= 1400 && opt.sound_speed_m_s <= 1600))
    fail("sound speed outside 1400..1600 m/s");
  const int fcode = frequencyCode(opt.frequency_khz);
  const int acode = angleCode(opt.beam_angle_deg);
  const bool up = !cast.looks_down;

  const std::vector<std::uint16_t> off = pd0WriterOffsets(static_cast<int>(nc), opt.bottom_track_block);
  const std::size_t ntypes = off.size();
  const std::size_t nbytes = opt.bottom_track_block ? off.back() + kBottomLen
                                                     : off.back() + 2 + 4 * nc;
  if (nbytes + 2 > 65535) fail("ensemble too long for PD0");

  const Matrix4 beam_to_inst = beamToInstrumentMatrix(opt.beam_angle_deg, opt.convex);
  const Matrix4 inst_to_beam = invert(beam_to_inst);
  const std::uint8_t sensors = static_cast<std::uint8_t>(0x1D | (opt.record_pressure ? 0x20 : 0));

  std::vector<std::uint8_t> out;
  out.reserve(nj * (nbytes + 2));
  std::vector<std::uint8_t> e(nbytes + 2, 0);
  for (std::size_t j = 0; j < nj; ++j) {
    std::fill(e.begin(), e.end(), 0);
    // ---- header
    e[0] = 0x7F;
    e[1] = 0x7F;
    put16(e, 2, static_cast<unsigned>(nbytes));
    e[4] = 0;
    e[5] = static_cast<std::uint8_t>(ntypes);
    for (std::size_t k = 0; k < ntypes; ++k) put16(e, 6 + 2 * k, off[k]);
    // ---- fixed leader
    {
      const std::size_t f = off[0];
      put16(e, f, 0x0000);
      e[f + 2] = 50;  // CPU firmware version (Workhorse 50.x)
      e[f + 3] = 40;  // revision
      e[f + 4] = static_cast<std::uint8_t>(fcode | (opt.convex ? 0x08 : 0) | 0x40 | (up ? 0x80 : 0));
      e[f + 5] = static_cast<std::uint8_t>(acode | 0x40);  // 4-beam Janus
      e[f + 6] = opt.mark_simulated ? 1 : 0;
      e[f + 7] = 9;                        // lag length
      e[f + 8] = 4;                        // beams
      e[f + 9] = static_cast<std::uint8_t>(nc);
      put16(e, f + 10, 1);                 // WP pings per ensemble
      put16(e, f + 12, static_cast<unsigned>(std::lround(cell * 100)));  // WS, cm
      put16(e, f + 14, 0);                 // WF blank, cm
      e[f + 16] = 15;                      // WM15: LADCP mode
      e[f + 17] = 64;                      // WC low correlation threshold
      e[f + 18] = 25;                      // code repetitions
      e[f + 19] = 0;                       // WG percent good minimum
      put16(e, f + 20, 2000);              // WE error velocity max, mm/s
      // f+22..24: time between pings (0)
      // EX00100: beam coordinates; EX11100: earth coordinates, tilts used
      e[f + 25] = opt.coordinates == Pd0Coordinates::Earth ? 0x1C : 0x04;
      put16(e, f + 26, 0);                 // EA
      put16(e, f + 28, 0);                 // EB: magnetic north
      e[f + 30] = sensors;                 // EZ sensor source
      e[f + 31] = sensors;                 // sensors available
      put16(e, f + 32, static_cast<unsigned>(std::lround(bin1 * 100)));  // bin 1, cm
      put16(e, f + 34, static_cast<unsigned>(std::lround(cell * 100)));  // pulse, cm
      e[f + 36] = 1;                       // WP reference layer start
      e[f + 37] = 5;                       //    and end cell
      e[f + 38] = 50;                      // WA false target threshold
      put16(e, f + 40, static_cast<unsigned>(std::lround(cell * 100 / 24)));  // lag, cm
      // f+42..49: CPU board serial number (0)
      put16(e, f + 50, 1);                 // WB bandwidth
      e[f + 52] = 0xFF;                    // CQ power
      put32(e, f + 54, opt.serial_number);
      e[f + 58] = static_cast<std::uint8_t>(opt.beam_angle_deg);
    }
    // ---- variable leader
    const double heading_rec = std::fmod(hundredths(wrap360(cast.heading[j])) / 100.0, 360.0);
    const double pitch_rec = hundredths(cast.pitch[j]) / 100.0;
    const double roll_rec = hundredths(cast.roll[j]) / 100.0;
    {
      if (!std::isfinite(cast.time[j])) fail("ensemble " + std::to_string(j) + ": time is not finite");
      if (!std::isfinite(cast.heading[j]) || !(std::fabs(cast.pitch[j]) <= 90) ||
          !(std::fabs(cast.roll[j]) <= 90))
        fail("ensemble " + std::to_string(j) + ": heading not finite or |pitch|, |roll| > 90 deg");
      // whole hundredths of a second since 1970, split into civil time
      const long long th = std::llround(cast.time[j] * 100.0);
      const long long whole = (th >= 0 ? th : th - 99) / 100;
      const long hs_frac = static_cast<long>(th - whole * 100);
      int year, month, day, hour, minute;
      double sec;
      utcCivil(static_cast<double>(whole), &year, &month, &day, &hour, &minute, &sec);
      const long hs = std::lround(sec) * 100 + hs_frac;
      if (year < 1980 || year > 2079)
        fail("ensemble " + std::to_string(j) + ": year " + std::to_string(year) +
             " outside the 2-digit RTC range 1980..2079");
      const std::size_t v = off[1];
      const std::uint32_t number = opt.first_ensemble + static_cast<std::uint32_t>(j);
      put16(e, v, 0x0080);
      put16(e, v + 2, number & 0xFFFF);
      e[v + 4] = static_cast<std::uint8_t>(year % 100);
      e[v + 5] = static_cast<std::uint8_t>(month);
      e[v + 6] = static_cast<std::uint8_t>(day);
      e[v + 7] = static_cast<std::uint8_t>(hour);
      e[v + 8] = static_cast<std::uint8_t>(minute);
      e[v + 9] = static_cast<std::uint8_t>(hs / 100);
      e[v + 10] = static_cast<std::uint8_t>(hs % 100);
      e[v + 11] = static_cast<std::uint8_t>((number >> 16) & 0xFF);
      put16(e, v + 12, 0);  // BIT result
      put16(e, v + 14, static_cast<unsigned>(std::lround(opt.sound_speed_m_s)));
      double p_dbar = 0;
      if (opt.record_pressure) {
        const double z = cast.depth[j];
        if (!std::isfinite(z) || z < -10 || z > 6500)
          fail("ensemble " + std::to_string(j) + ": package depth not in -10..6500 m");
        p_dbar = pressureFromDepthUnesco1983(z, opt.latitude_deg);
        put16(e, v + 16, static_cast<unsigned>(std::lround(std::max(0.0, z) * 10)));
      }
      put16(e, v + 18, static_cast<unsigned>(hundredths(heading_rec)));
      put16(e, v + 20, static_cast<unsigned>(static_cast<std::uint16_t>(hundredths(pitch_rec))));
      put16(e, v + 22, static_cast<unsigned>(static_cast<std::uint16_t>(hundredths(roll_rec))));
      put16(e, v + 24, static_cast<unsigned>(std::lround(opt.salinity_ppt)));
      put16(e, v + 26, static_cast<unsigned>(static_cast<std::uint16_t>(hundredths(opt.temperature_c))));
      // v+28..33: MPT, heading/pitch/roll standard deviations (single ping: 0)
      // v+34..41: ADC channels (transmit current, voltage, ambient temperature,
      // pressure +/-, attitude temperature, attitude, contamination), plausible
      // constants of a Workhorse on battery
      const std::uint8_t adc[8] = {0x80, 0x93, 0x53, 0x80, 0x80, 0x50, 0x82, 0x9F};
      for (int k = 0; k < 8; ++k) e[v + 34 + k] = adc[k];
      put32(e, v + 42, 0);  // error status
      const long daPa = std::lround(p_dbar * 1000.0);
      put32(e, v + 48, static_cast<std::uint32_t>(static_cast<std::int32_t>(daPa)));
      put32(e, v + 52, 0);  // pressure variance
      e[v + 57] = static_cast<std::uint8_t>(year / 100);
      e[v + 58] = static_cast<std::uint8_t>(year % 100);
      e[v + 59] = static_cast<std::uint8_t>(month);
      e[v + 60] = static_cast<std::uint8_t>(day);
      e[v + 61] = static_cast<std::uint8_t>(hour);
      e[v + 62] = static_cast<std::uint8_t>(minute);
      e[v + 63] = static_cast<std::uint8_t>(hs / 100);
      e[v + 64] = static_cast<std::uint8_t>(hs % 100);
    }
    // ---- velocity, correlation, echo intensity, percent good
    const Matrix3 M = instrumentToEarthMatrix(heading_rec, pitch_rec, roll_rec, up);
    const std::size_t vo = off[2] + 2, co = off[3] + 2, eo = off[4] + 2, po = off[5] + 2;
    put16(e, off[2], 0x0100);
    put16(e, off[3], 0x0200);
    put16(e, off[4], 0x0300);
    put16(e, off[5], 0x0400);
    for (std::size_t c = 0; c < nc; ++c) {
      const double uu = cast.u[j * nc + c], vv = cast.v[j * nc + c], ww = cast.w[j * nc + c];
      // echo falls off with range (counts), independent of the data quality
      const int echo = std::max(20, 160 - static_cast<int>(4 * c));
      for (int k = 0; k < 4; ++k) e[eo + 4 * c + k] = static_cast<std::uint8_t>(echo);
      if (!std::isfinite(uu) || !std::isfinite(vv) || !std::isfinite(ww)) {
        for (int k = 0; k < 4; ++k) {
          put16(e, vo + 2 * (4 * c + k), static_cast<std::uint16_t>(kBad));
          e[co + 4 * c + k] = 0;
          e[po + 4 * c + k] = 0;
        }
        continue;
      }
      const double earth[3] = {uu * 1000.0, vv * 1000.0, ww * 1000.0};  // mm/s
      if (opt.coordinates == Pd0Coordinates::Earth) {
        for (int k = 0; k < 3; ++k)
          if (!(std::fabs(earth[k]) < 32767.0))
            fail("ensemble " + std::to_string(j) + " bin " + std::to_string(c) +
                 ": velocity beyond +-32.767 m/s");
        for (int k = 0; k < 4; ++k) {
          const long q = k < 3 ? std::lround(earth[k]) : 0;
          put16(e, vo + 2 * (4 * c + k), static_cast<std::uint16_t>(static_cast<std::int16_t>(q)));
          e[co + 4 * c + k] = static_cast<std::uint8_t>(std::max(70, 130 - static_cast<int>(3 * c)));
          e[po + 4 * c + k] = 100;
        }
        continue;
      }
      // instrument = M^T earth (M is a rotation), error velocity 0
      double inst[4] = {0, 0, 0, 0};
      for (int i = 0; i < 3; ++i)
        inst[i] = M[0][i] * earth[0] + M[1][i] * earth[1] + M[2][i] * earth[2];
      double beam[4];
      for (int i = 0; i < 4; ++i)
        beam[i] = inst_to_beam[i][0] * inst[0] + inst_to_beam[i][1] * inst[1] +
                  inst_to_beam[i][2] * inst[2] + inst_to_beam[i][3] * inst[3];
      for (int k = 0; k < 4; ++k)
        if (!(std::fabs(beam[k]) < 32767.0))
          fail("ensemble " + std::to_string(j) + " bin " + std::to_string(c) +
               ": beam velocity beyond +-32.767 m/s");
      // floor/ceiling choice that reproduces the earth velocity best
      double best = std::numeric_limits<double>::infinity();
      long chosen[4] = {0, 0, 0, 0};
      for (int mask = 0; mask < 16; ++mask) {
        long q[4];
        for (int k = 0; k < 4; ++k)
          q[k] = static_cast<long>((mask >> k) & 1 ? std::ceil(beam[k]) : std::floor(beam[k]));
        double x[4];
        for (int i = 0; i < 4; ++i)
          x[i] = beam_to_inst[i][0] * q[0] + beam_to_inst[i][1] * q[1] +
                 beam_to_inst[i][2] * q[2] + beam_to_inst[i][3] * q[3];
        double err = 0;
        for (int i = 0; i < 3; ++i) {
          const double back = M[i][0] * x[0] + M[i][1] * x[1] + M[i][2] * x[2];
          err = std::max(err, std::fabs(back - earth[i]));
        }
        err += kErrorVelocityWeight * std::fabs(x[3]);  // keep E near 0
        if (err < best) {
          best = err;
          for (int k = 0; k < 4; ++k) chosen[k] = q[k];
        }
      }
      for (int k = 0; k < 4; ++k) {
        put16(e, vo + 2 * (4 * c + k), static_cast<std::uint16_t>(static_cast<std::int16_t>(chosen[k])));
        e[co + 4 * c + k] = static_cast<std::uint8_t>(std::max(70, 130 - static_cast<int>(3 * c)));
        e[po + 4 * c + k] = 100;
      }
    }
    // ---- bottom track: enabled, no bottom found
    if (opt.bottom_track_block) {
      const std::size_t b = off[6];
      put16(e, b, 0x0600);
      put16(e, b + 2, 1);      // BP pings per ensemble
      put16(e, b + 4, 0);      // delay before re-acquire
      e[b + 6] = 220;          // correlation magnitude minimum
      e[b + 7] = 30;           // evaluation amplitude minimum
      e[b + 8] = 0;            // percent good minimum
      e[b + 9] = 11;           // BT mode
      put16(e, b + 10, 1000);  // error velocity maximum, mm/s
      for (int k = 0; k < 4; ++k) {
        put16(e, b + 24 + 2 * k, static_cast<std::uint16_t>(kBad));  // velocity
        put16(e, b + 50 + 2 * k, static_cast<std::uint16_t>(kBad));  // reference layer
      }
      put16(e, b + 44, 1);     // BL reference layer minimum, dm
      put16(e, b + 46, 5);     //    near boundary, dm
      put16(e, b + 48, 10);    //    far boundary, dm
      put16(e, b + 70, 2000);  // BX maximum tracking depth, dm
    }
    // ---- checksum
    unsigned sum = 0;
    for (std::size_t i = 0; i < nbytes; ++i) sum += e[i];
    put16(e, nbytes, sum & 0xFFFF);
    out.insert(out.end(), e.begin(), e.end());
  }
  return out;
}

void writePd0File(const LadcpCast& cast, const std::string& path, const Pd0WriteOptions& opt) {
  const std::vector<std::uint8_t> bytes = encodePd0(cast, opt);
  const std::string tmp = temporaryPathFor(path);
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error(path + ": cannot create " + tmp);
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    f.close();
    if (!f) {
      std::remove(tmp.c_str());
      throw std::runtime_error(path + ": write failed");
    }
  }
  commitTemporary(tmp, path);
}

}  // namespace compasscal
