// compasscal: RDI coordinate transformations (see rdi_transform.h).
#include "compasscal/io/rdi_transform.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "compasscal/core/conventions.h"

namespace compasscal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Vector4 allNaN() { return {kNaN, kNaN, kNaN, kNaN}; }

Pd0Velocities emptyLike(const Pd0File& file, Pd0Coordinates frame) {
  Pd0Velocities out;
  out.frame = frame;
  out.ensembles = file.ensembles.size();
  out.cells = static_cast<std::size_t>(file.config.cells);
  out.vel.assign(out.ensembles * out.cells * 4, kNaN);
  out.bt.assign(out.ensembles * 4, kNaN);
  return out;
}

// Recorded sample (cell c) of ensemble e in m/s, 4 components.
Vector4 recordedSample(const Pd0Ensemble& e, std::size_t c, std::size_t beams) {
  Vector4 v = allNaN();
  const std::size_t nb = beams < 4 ? beams : 4;
  for (std::size_t k = 0; k < nb; ++k) {
    v[k] = static_cast<double>(e.velocity_mm_s[c * beams + k]) * 1e-3;
  }
  return v;
}

Vector4 recordedBottom(const Pd0Ensemble& e) {
  Vector4 v = allNaN();
  if (!e.has_bottom_track) return v;
  for (int k = 0; k < 4; ++k) v[k] = e.bt_velocity_mm_s[k] * 1e-3;
  return v;
}

void store(Pd0Velocities& out, std::size_t j, std::size_t c, const Vector4& v) {
  for (int k = 0; k < 4; ++k) out.vel[(j * out.cells + c) * 4 + k] = v[k];
}

void storeBottom(Pd0Velocities& out, std::size_t j, const Vector4& v) {
  for (int k = 0; k < 4; ++k) out.bt[j * 4 + k] = v[k];
}

void requireFourBeams(const Pd0File& file, const char* what) {
  if (file.config.beams < 4) {
    throw Pd0Error(file.source, file.ensembles.empty() ? 0 : file.ensembles.front().byte_offset,
                   std::string(what) + ": needs 4 beams, the file has " +
                       std::to_string(file.config.beams));
  }
}

/// Refuse a beam angle no Janus head has (a system configuration saying
/// "other" with a fixed-leader beam-angle byte of 0 or 90 gave velocities of
/// 1e15 cm/s or none): naming the file, the ensemble whose fixed leader set
/// the configuration, and the value.
void requirePhysicalBeamAngle(const Pd0File& file) {
  const double a = file.config.beam_angle_deg;
  if (a >= kMinBeamAngleDeg && a <= kMaxBeamAngleDeg) return;
  const Pd0Ensemble* first = file.ensembles.empty() ? nullptr : &file.ensembles.front();
  char word[16];
  std::snprintf(word, sizeof word, "0x%04X", static_cast<unsigned>(file.config.system_config));
  std::string what = "beam angle " + numberText(a) + " deg (system configuration " + word +
                     ", fixed leader of ensemble " +
                     (first ? std::to_string(first->number) : std::string("none")) +
                     ") outside " + numberText(kMinBeamAngleDeg) + ".." +
                     numberText(kMaxBeamAngleDeg) +
                     " deg (RDI heads have 15, 20, 25 or 30 deg): the beam to instrument "
                     "transform needs the real one";
  throw Pd0Error(file.source, first ? first->byte_offset : 0, what);
}

}  // namespace

Matrix4 beamToInstrumentMatrix(double beam_angle_deg, bool convex) {
  const double th = beam_angle_deg * kDegToRad;
  const double a = 1.0 / (2.0 * std::sin(th));
  const double b = 1.0 / (4.0 * std::cos(th));
  const double d = a / std::sqrt(2.0);
  const double c = convex ? 1.0 : -1.0;
  Matrix4 m{};
  m[0] = {c * a, -c * a, 0.0, 0.0};
  m[1] = {0.0, 0.0, -c * a, c * a};
  m[2] = {b, b, b, b};
  m[3] = {d, d, -d, -d};
  return m;
}

Vector4 beamToInstrument(const Vector4& beam, double beam_angle_deg, bool convex,
                         bool allow_three_beam) {
  return beamToInstrument(beam, beamToInstrumentMatrix(beam_angle_deg, convex), allow_three_beam);
}

Vector4 beamToInstrument(const Vector4& beam, const Matrix4& m, bool allow_three_beam) {
  int bad = -1, nbad = 0;
  for (int k = 0; k < 4; ++k) {
    if (!std::isfinite(beam[k])) {
      bad = k;
      ++nbad;
    }
  }
  if (nbad > 1 || (nbad == 1 && !allow_three_beam)) return allNaN();
  Vector4 b = beam;
  if (nbad == 1) {
    // Zero error velocity: b1 + b2 = b3 + b4; solve for the bad beam.
    switch (bad) {
      case 0: b[0] = b[2] + b[3] - b[1]; break;
      case 1: b[1] = b[2] + b[3] - b[0]; break;
      case 2: b[2] = b[0] + b[1] - b[3]; break;
      default: b[3] = b[0] + b[1] - b[2]; break;
    }
  }
  Vector4 out{};
  for (int i = 0; i < 4; ++i) {
    out[i] = m[i][0] * b[0] + m[i][1] * b[1] + m[i][2] * b[2] + m[i][3] * b[3];
  }
  if (nbad == 1) out[3] = kNaN;
  return out;
}

Matrix3 instrumentToEarthMatrix(double heading_deg, double pitch_deg, double roll_deg,
                                bool looks_up) {
  const double h = heading_deg * kDegToRad;
  const double r_rec = roll_deg * kDegToRad;
  const double p = std::atan(std::tan(pitch_deg * kDegToRad) * std::cos(r_rec));
  const double r = looks_up ? r_rec + kPi : r_rec;
  const double ch = std::cos(h), sh = std::sin(h);
  const double cp = std::cos(p), sp = std::sin(p);
  const double cr = std::cos(r), sr = std::sin(r);
  Matrix3 m{};
  m[0] = {ch * cr + sh * sp * sr, sh * cp, ch * sr - sh * sp * cr};
  m[1] = {-sh * cr + ch * sp * sr, ch * cp, -sh * sr - ch * sp * cr};
  m[2] = {-cp * sr, sp, cp * cr};
  return m;
}

Vector4 instrumentToEarth(const Vector4& inst, const Matrix3& m) {
  Vector4 out{};
  for (int i = 0; i < 3; ++i) {
    out[i] = m[i][0] * inst[0] + m[i][1] * inst[1] + m[i][2] * inst[2];
  }
  out[3] = inst[3];
  return out;
}

Pd0Velocities recordedVelocities(const Pd0File& file) {
  Pd0Velocities out = emptyLike(file, file.config.coordinates);
  const std::size_t beams = static_cast<std::size_t>(file.config.beams);
  for (std::size_t j = 0; j < out.ensembles; ++j) {
    const Pd0Ensemble& e = file.ensembles[j];
    for (std::size_t c = 0; c < out.cells; ++c) store(out, j, c, recordedSample(e, c, beams));
    storeBottom(out, j, recordedBottom(e));
  }
  return out;
}

Pd0Velocities toInstrumentVelocities(const Pd0File& file, const Pd0TransformOptions& opt) {
  const Pd0Config& cfg = file.config;
  switch (cfg.coordinates) {
    case Pd0Coordinates::Instrument: return recordedVelocities(file);
    case Pd0Coordinates::Beam: break;
    default:
      throw Pd0Error(file.source,
                     file.ensembles.empty() ? 0 : file.ensembles.front().byte_offset,
                     std::string("velocities recorded in ") + coordinatesName(cfg.coordinates) +
                         " coordinates cannot be turned back into instrument coordinates");
  }
  requireFourBeams(file, "beam to instrument transform");
  requirePhysicalBeamAngle(file);
  Pd0Velocities out = emptyLike(file, Pd0Coordinates::Instrument);
  const std::size_t beams = static_cast<std::size_t>(cfg.beams);
  const Matrix4 m = beamToInstrumentMatrix(cfg.beam_angle_deg, cfg.convex);  // once per file
  for (std::size_t j = 0; j < out.ensembles; ++j) {
    const Pd0Ensemble& e = file.ensembles[j];
    for (std::size_t c = 0; c < out.cells; ++c)
      store(out, j, c, beamToInstrument(recordedSample(e, c, beams), m, opt.three_beam));
    if (e.has_bottom_track)
      storeBottom(out, j, beamToInstrument(recordedBottom(e), m, opt.three_beam));
  }
  return out;
}

Pd0Velocities toEarthVelocities(const Pd0File& file, const Pd0TransformOptions& opt) {
  const Pd0Config& cfg = file.config;
  if (cfg.coordinates == Pd0Coordinates::Earth) return recordedVelocities(file);
  // Ship coordinates: tilts already removed, only the heading rotation left;
  // instrument (or beam, transformed first) coordinates: heading, pitch, roll.
  // Each ensemble's velocities are turned in place; NaN without attitude.
  const bool ship = cfg.coordinates == Pd0Coordinates::Ship;
  Pd0Velocities out = ship ? recordedVelocities(file) : toInstrumentVelocities(file, opt);
  out.frame = Pd0Coordinates::Earth;
  for (std::size_t j = 0; j < out.ensembles; ++j) {
    const Pd0Ensemble& e = file.ensembles[j];
    double* vel = out.vel.data() + j * out.cells * 4;
    double* bt = out.bt.data() + j * 4;
    if (!e.attitude_ok) {
      std::fill(vel, vel + out.cells * 4, kNaN);
      std::fill(bt, bt + 4, kNaN);
      continue;
    }
    const Matrix3 m = ship ? instrumentToEarthMatrix(e.heading_deg, 0.0, 0.0, false)
                           : instrumentToEarthMatrix(e.heading_deg, e.pitch_deg, e.roll_deg,
                                                     e.looks_up);
    auto turn = [&m](double* v) {
      const Vector4 earth = instrumentToEarth({v[0], v[1], v[2], v[3]}, m);
      std::copy(earth.begin(), earth.end(), v);
    };
    for (std::size_t c = 0; c < out.cells; ++c) turn(vel + c * 4);
    turn(bt);
  }
  return out;
}

}  // namespace compasscal
