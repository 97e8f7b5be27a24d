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
#include "compasscal/io/pd0_layout.h"
#include "compasscal/io/rdi_transform.h"

namespace compasscal {

namespace {

constexpr std::size_t kFixedLen = pd0::FixedLeader::kBytes;
constexpr std::size_t kVariableLen = pd0::VariableLeader::kBytes;
constexpr std::size_t kBottomLen = pd0::BottomTrack::kBytes;
constexpr std::int16_t kBad = pd0::kBadVelocity;
// Weight of the error velocity (which should be 0) against the largest
// u/v/w error when choosing floor or ceiling of the beam velocities.
constexpr double kErrorVelocityWeight = 0.2;

void put16(std::vector<std::uint8_t>& b, std::size_t at, unsigned v) { pd0::put16(&b[at], v); }
void put32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  pd0::put32(&b[at], v);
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
  std::size_t at = pd0::Header::bytes(ntypes);
  off.push_back(static_cast<std::uint16_t>(at));
  at += kFixedLen;
  off.push_back(static_cast<std::uint16_t>(at));
  at += kVariableLen;
  off.push_back(static_cast<std::uint16_t>(at));
  at += pd0::Profile::velocityBytes(nc);
  for (int k = 0; k < 3; ++k) {
    off.push_back(static_cast<std::uint16_t>(at));
    at += pd0::Profile::byteBlockBytes(nc);
  }
  if (bottom_track_block) off.push_back(static_cast<std::uint16_t>(at));
  return off;
}

namespace {

/// What every ensemble of one cast shares: geometry and the transforms.
struct EncodeFrame {
  std::size_t cells = 0;
  double bin1_m = 0, cell_m = 0;
  int frequency_code = 0, angle_code = 0;
  bool up = false;
  std::vector<std::uint16_t> offsets;  ///< fixed, variable, vel, corr, echo, pg[, bt]
  std::size_t nbytes = 0;              ///< header id to the last data byte
  Matrix4 beam_to_inst{}, inst_to_beam{};
  std::uint8_t sensors = 0;
};

EncodeFrame checkedFrame(const LadcpCast& cast, const Pd0WriteOptions& opt) {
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
  EncodeFrame f;
  f.cells = nc;
  f.bin1_m = cast.bin_distance[0];
  f.cell_m = nc > 1 ? cast.bin_distance[1] - cast.bin_distance[0] : f.bin1_m;
  if (!(f.bin1_m > 0) || !(f.cell_m > 0) || f.bin1_m > 655 || f.cell_m > 655)
    fail("bin distances must be > 0 and < 655 m");
  for (std::size_t c = 1; c < nc; ++c)
    if (std::fabs(cast.bin_distance[c] - (f.bin1_m + c * f.cell_m)) > 1e-6)
      fail("bin distances are not equally spaced (bin " + std::to_string(c) + ")");
  if (opt.first_ensemble < 1) fail("first_ensemble must be >= 1");
  if (opt.coordinates != Pd0Coordinates::Beam && opt.coordinates != Pd0Coordinates::Earth)
    fail("coordinates must be beam or earth");
  if (!(opt.salinity_ppt >= 0 && opt.salinity_ppt <= 40)) fail("salinity outside 0..40 ppt");
  if (!(opt.temperature_c >= -5 && opt.temperature_c <= 40)) fail("temperature outside -5..40 C");
  if (!(opt.sound_speed_m_s >= 1400 && opt.sound_speed_m_s <= 1600))
    fail("sound speed outside 1400..1600 m/s");
  f.frequency_code = frequencyCode(opt.frequency_khz);
  f.angle_code = angleCode(opt.beam_angle_deg);
  f.up = !cast.looks_down;
  f.offsets = pd0WriterOffsets(static_cast<int>(nc), opt.bottom_track_block);
  f.nbytes = opt.bottom_track_block ? f.offsets.back() + kBottomLen
                                    : f.offsets.back() + pd0::Profile::byteBlockBytes(4 * nc);
  if (f.nbytes + 2 > 65535) fail("ensemble too long for PD0");
  f.beam_to_inst = beamToInstrumentMatrix(opt.beam_angle_deg, opt.convex);
  f.inst_to_beam = invert(f.beam_to_inst);
  f.sensors = static_cast<std::uint8_t>(0x1D | (opt.record_pressure ? 0x20 : 0));
  return f;
}

void putHeader(const EncodeFrame& fr, std::vector<std::uint8_t>& e) {
  using H = pd0::Header;
  e[0] = H::kIdByte;
  e[1] = H::kIdByte;
  put16(e, H::kByteCount, static_cast<unsigned>(fr.nbytes));
  e[H::kSpare] = 0;
  e[H::kDataTypes] = static_cast<std::uint8_t>(fr.offsets.size());
  for (std::size_t k = 0; k < fr.offsets.size(); ++k) put16(e, H::kOffsets + 2 * k, fr.offsets[k]);
}

void putFixedLeader(const EncodeFrame& fr, const Pd0WriteOptions& opt,
                    std::vector<std::uint8_t>& e) {
  using F = pd0::FixedLeader;
  const std::size_t f = fr.offsets[0];
  const unsigned cell_cm = static_cast<unsigned>(std::lround(fr.cell_m * 100));
  put16(e, f, pd0::kFixedLeaderId);
  e[f + F::kFirmwareVersion] = 50;   // CPU firmware version (Workhorse 50.x)
  e[f + F::kFirmwareRevision] = 40;  // revision
  e[f + F::kSystemConfig] = static_cast<std::uint8_t>(
      fr.frequency_code | (opt.convex ? 0x08 : 0) | 0x40 | (fr.up ? 0x80 : 0));
  e[f + F::kSystemConfig + 1] = static_cast<std::uint8_t>(fr.angle_code | 0x40);  // 4-beam Janus
  e[f + F::kRealSimFlag] = opt.mark_simulated ? 1 : 0;
  e[f + F::kLagLength] = 9;
  e[f + F::kBeams] = 4;
  e[f + F::kCells] = static_cast<std::uint8_t>(fr.cells);
  put16(e, f + F::kPingsPerEnsemble, 1);   // WP
  put16(e, f + F::kCellSize, cell_cm);     // WS, cm
  put16(e, f + F::kBlank, 0);              // WF blank, cm
  e[f + F::kProfilingMode] = 15;           // WM15: LADCP mode
  e[f + F::kLowCorrThreshold] = 64;        // WC
  e[f + F::kCodeRepetitions] = 25;
  e[f + F::kPercentGoodMin] = 0;           // WG
  put16(e, f + F::kErrorVelocityMax, 2000);  // WE, mm/s
  // time between pings (bytes 22..24): 0
  // EX00100: beam coordinates; EX11100: earth coordinates, tilts used
  e[f + F::kCoordTransform] = opt.coordinates == Pd0Coordinates::Earth ? 0x1C : 0x04;
  put16(e, f + F::kHeadingAlignment, 0);   // EA
  put16(e, f + F::kHeadingBias, 0);        // EB: magnetic north
  e[f + F::kSensorSource] = fr.sensors;    // EZ
  e[f + F::kSensorsAvailable] = fr.sensors;
  put16(e, f + F::kBin1Distance, static_cast<unsigned>(std::lround(fr.bin1_m * 100)));  // cm
  put16(e, f + F::kTransmitPulse, cell_cm);
  e[f + F::kRefLayerStart] = 1;            // WP reference layer start
  e[f + F::kRefLayerEnd] = 5;              //    and end cell
  e[f + F::kFalseTarget] = 50;             // WA
  put16(e, f + F::kTransmitLag, static_cast<unsigned>(std::lround(fr.cell_m * 100 / 24)));
  // bytes 42..49: CPU board serial number (0)
  put16(e, f + F::kBandwidth, 1);          // WB
  e[f + F::kSystemPower] = 0xFF;           // CQ
  put32(e, f + F::kSerialNumber, opt.serial_number);
  e[f + F::kBeamAngle] = static_cast<std::uint8_t>(opt.beam_angle_deg);
}

/// Attitude of ensemble j as recorded (rounded to 0.01 deg), deg.
struct RecordedAttitude {
  double heading, pitch, roll;
};

void putVariableLeader(const LadcpCast& cast, std::size_t j, const RecordedAttitude& att,
                       const EncodeFrame& fr, const Pd0WriteOptions& opt,
                       std::vector<std::uint8_t>& e) {
  using V = pd0::VariableLeader;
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
  const std::size_t v = fr.offsets[1];
  const std::uint32_t number = opt.first_ensemble + static_cast<std::uint32_t>(j);
  put16(e, v, pd0::kVariableLeaderId);
  put16(e, v + V::kNumber, number & 0xFFFF);
  const std::uint8_t clock[6] = {
      static_cast<std::uint8_t>(month),     static_cast<std::uint8_t>(day),
      static_cast<std::uint8_t>(hour),      static_cast<std::uint8_t>(minute),
      static_cast<std::uint8_t>(hs / 100),  static_cast<std::uint8_t>(hs % 100)};
  e[v + V::kRtc] = static_cast<std::uint8_t>(year % 100);
  for (int k = 0; k < 6; ++k) e[v + V::kRtc + 1 + k] = clock[k];
  e[v + V::kNumberMsb] = static_cast<std::uint8_t>((number >> 16) & 0xFF);
  put16(e, v + V::kBitResult, 0);
  put16(e, v + V::kSoundSpeed, static_cast<unsigned>(std::lround(opt.sound_speed_m_s)));
  double p_dbar = 0;
  if (opt.record_pressure) {
    const double z = cast.depth[j];
    if (!std::isfinite(z) || z < -10 || z > 6500)
      fail("ensemble " + std::to_string(j) + ": package depth not in -10..6500 m");
    p_dbar = pressureFromDepthUnesco1983(z, opt.latitude_deg);
    put16(e, v + V::kDepth, static_cast<unsigned>(std::lround(std::max(0.0, z) * 10)));
  }
  auto putSigned16 = [&](std::size_t at, long value) {
    put16(e, at, static_cast<unsigned>(static_cast<std::uint16_t>(value)));
  };
  put16(e, v + V::kHeading, static_cast<unsigned>(hundredths(att.heading)));
  putSigned16(v + V::kPitch, hundredths(att.pitch));
  putSigned16(v + V::kRoll, hundredths(att.roll));
  put16(e, v + V::kSalinity, static_cast<unsigned>(std::lround(opt.salinity_ppt)));
  putSigned16(v + V::kTemperature, hundredths(opt.temperature_c));
  // bytes 28..33: MPT, heading/pitch/roll standard deviations (single ping: 0)
  // ADC channels (transmit current, voltage, ambient temperature, pressure
  // +/-, attitude temperature, attitude, contamination), plausible constants
  // of a Workhorse on battery
  const std::uint8_t adc[8] = {0x80, 0x93, 0x53, 0x80, 0x80, 0x50, 0x82, 0x9F};
  for (int k = 0; k < 8; ++k) e[v + V::kAdc + k] = adc[k];
  put32(e, v + V::kErrorStatus, 0);
  const long daPa = std::lround(p_dbar * 1000.0);
  put32(e, v + V::kPressure, static_cast<std::uint32_t>(static_cast<std::int32_t>(daPa)));
  put32(e, v + V::kPressureVariance, 0);
  e[v + V::kRtcY2k] = static_cast<std::uint8_t>(year / 100);
  e[v + V::kRtcY2k + 1] = static_cast<std::uint8_t>(year % 100);
  for (int k = 0; k < 6; ++k) e[v + V::kRtcY2k + 2 + k] = clock[k];
}

/// Beam velocities (mm/s) whose transform back to earth best reproduces
/// earth (mm/s): floor or ceiling of each exact beam value.
std::string binName(std::size_t j, std::size_t c) {
  return "ensemble " + std::to_string(j) + " bin " + std::to_string(c);
}

void quantisedBeams(const EncodeFrame& fr, const Matrix3& M, const double earth[3],
                    std::size_t j, std::size_t c, long chosen[4]) {
  // instrument = M^T earth (M is a rotation), error velocity 0
  double inst[4] = {0, 0, 0, 0};
  for (int i = 0; i < 3; ++i)
    inst[i] = M[0][i] * earth[0] + M[1][i] * earth[1] + M[2][i] * earth[2];
  double beam[4];
  for (int i = 0; i < 4; ++i)
    beam[i] = fr.inst_to_beam[i][0] * inst[0] + fr.inst_to_beam[i][1] * inst[1] +
              fr.inst_to_beam[i][2] * inst[2] + fr.inst_to_beam[i][3] * inst[3];
  for (int k = 0; k < 4; ++k)
    if (!(std::fabs(beam[k]) < 32767.0)) fail(binName(j, c) + ": beam velocity beyond +-32.767 m/s");
  double best = std::numeric_limits<double>::infinity();
  for (int mask = 0; mask < 16; ++mask) {
    long q[4];
    for (int k = 0; k < 4; ++k)
      q[k] = static_cast<long>((mask >> k) & 1 ? std::ceil(beam[k]) : std::floor(beam[k]));
    double x[4];
    for (int i = 0; i < 4; ++i)
      x[i] = fr.beam_to_inst[i][0] * q[0] + fr.beam_to_inst[i][1] * q[1] +
             fr.beam_to_inst[i][2] * q[2] + fr.beam_to_inst[i][3] * q[3];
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
}

void putProfiles(const LadcpCast& cast, std::size_t j, const RecordedAttitude& att,
                 const EncodeFrame& fr, const Pd0WriteOptions& opt,
                 std::vector<std::uint8_t>& e) {
  const std::vector<std::uint16_t>& off = fr.offsets;
  const std::size_t nc = fr.cells;
  const Matrix3 M = instrumentToEarthMatrix(att.heading, att.pitch, att.roll, fr.up);
  const std::size_t vo = off[2] + pd0::Profile::kData, co = off[3] + pd0::Profile::kData,
                    eo = off[4] + pd0::Profile::kData, po = off[5] + pd0::Profile::kData;
  put16(e, off[2], pd0::kVelocityId);
  put16(e, off[3], pd0::kCorrelationId);
  put16(e, off[4], pd0::kEchoIntensityId);
  put16(e, off[5], pd0::kPercentGoodId);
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
    long q[4] = {0, 0, 0, 0};
    if (opt.coordinates == Pd0Coordinates::Earth) {
      for (int k = 0; k < 3; ++k) {
        if (!(std::fabs(earth[k]) < 32767.0)) fail(binName(j, c) + ": velocity beyond +-32.767 m/s");
        q[k] = std::lround(earth[k]);
      }
    } else {
      quantisedBeams(fr, M, earth, j, c, q);
    }
    for (int k = 0; k < 4; ++k) {
      put16(e, vo + 2 * (4 * c + k), static_cast<std::uint16_t>(static_cast<std::int16_t>(q[k])));
      e[co + 4 * c + k] = static_cast<std::uint8_t>(std::max(70, 130 - static_cast<int>(3 * c)));
      e[po + 4 * c + k] = 100;
    }
  }
}

/// Bottom track enabled, no bottom found.
void putBottomTrack(const EncodeFrame& fr, std::vector<std::uint8_t>& e) {
  using B = pd0::BottomTrack;
  const std::size_t b = fr.offsets[6];
  put16(e, b, pd0::kBottomTrackId);
  put16(e, b + B::kPingsPerEnsemble, 1);   // BP
  put16(e, b + B::kDelay, 0);              // delay before re-acquire
  e[b + B::kCorrMin] = 220;                // correlation magnitude minimum
  e[b + B::kAmplitudeMin] = 30;            // evaluation amplitude minimum
  e[b + B::kPercentGoodMin] = 0;
  e[b + B::kMode] = 11;                    // BT mode
  put16(e, b + B::kErrorVelocityMax, 1000);  // mm/s
  for (int k = 0; k < 4; ++k) {
    put16(e, b + B::kVelocity + 2 * k, static_cast<std::uint16_t>(kBad));
    put16(e, b + B::kRefLayerVelocity + 2 * k, static_cast<std::uint16_t>(kBad));
  }
  put16(e, b + B::kRefLayerMin, 1);        // BL reference layer minimum, dm
  put16(e, b + B::kRefLayerNear, 5);       //    near boundary, dm
  put16(e, b + B::kRefLayerFar, 10);       //    far boundary, dm
  put16(e, b + B::kMaxDepth, 2000);        // BX maximum tracking depth, dm
}

}  // namespace

std::vector<std::uint8_t> encodePd0(const LadcpCast& cast, const Pd0WriteOptions& opt) {
  const EncodeFrame fr = checkedFrame(cast, opt);
  const std::size_t nj = cast.ensembles();
  std::vector<std::uint8_t> out;
  out.reserve(nj * (fr.nbytes + 2));
  std::vector<std::uint8_t> e(fr.nbytes + 2, 0);
  for (std::size_t j = 0; j < nj; ++j) {
    std::fill(e.begin(), e.end(), 0);
    putHeader(fr, e);
    putFixedLeader(fr, opt, e);
    RecordedAttitude att;
    att.heading = std::fmod(hundredths(wrap360(cast.heading[j])) / 100.0, 360.0);
    att.pitch = hundredths(cast.pitch[j]) / 100.0;
    att.roll = hundredths(cast.roll[j]) / 100.0;
    putVariableLeader(cast, j, att, fr, opt, e);
    putProfiles(cast, j, att, fr, opt, e);
    if (opt.bottom_track_block) putBottomTrack(fr, e);
    put16(e, fr.nbytes, pd0::checksum(e.data(), fr.nbytes));
    out.insert(out.end(), e.begin(), e.end());
  }
  return out;
}

void writePd0File(const LadcpCast& cast, const std::string& path, const Pd0WriteOptions& opt) {
  const std::vector<std::uint8_t> bytes = encodePd0(cast, opt);
  writeFileAtomically(path, bytes);
}

}  // namespace compasscal
