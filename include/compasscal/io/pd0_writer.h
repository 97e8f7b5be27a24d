// compasscal: encode one LADCP head (a LadcpCast) as a Teledyne RDI PD0 file
// in beam coordinates, the way a Workhorse records a lowered-ADCP cast.
//
// Layout per ensemble (after RDI's "WorkHorse Commands and Output Data
// Format", and identical to the real WS1501 Workhorse files in
// ../shared/data/ladcp): header (0x7F 0x7F, byte count, spare, number of data
// types, offsets), fixed leader 0x0000 (59 bytes), variable leader 0x0080
// (65 bytes, with pressure and the Y2K clock), velocity 0x0100, correlation
// 0x0200, echo intensity 0x0300, percent good 0x0400 and, optionally, an
// empty bottom-track block 0x0600 (87 bytes, no bottom found), followed by
// the checksum (sum of all preceding bytes of the ensemble modulo 65536).
//
// Velocities: the cast's earth velocities (water relative to the package,
// magnetic north, m/s) are turned into beam velocities with the exact
// inverse of what the reader does: instrument = M^T earth with
// M = instrumentToEarthMatrix(recorded heading, pitch, roll, up), error
// velocity 0, beams = B^-1 (X Y Z 0) with B = beamToInstrumentMatrix.  The
// heading, pitch and roll used are the *recorded* (0.01 deg quantised) ones.
// Beam velocities are stored in whole mm/s; each beam is the floor or the
// ceiling of its exact value, the combination (of 16) chosen that brings the
// earth u, v, w closest to the cast's (smallest largest error, plus 0.2 times
// the error velocity, which should be 0).  Plain rounding would give up to
// ~2 mm/s in u (X = (b1 - b2) / (2 sin 20 deg) amplifies the 1 mm/s quantum
// by 1.46); the choice brings the worst case to about 1.03 mm/s and the rms
// to 0.40 mm/s, the error velocity to <= 2.07 mm/s (rms 0.61) -- measured on
// simulated casts (tests/test_pd0_writer.cpp).  A bin with any of u, v, w
// NaN is written as bad (-32768) on all four beams, correlation 0, percent
// good 0.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "compasscal/core/ladcp_cast.h"
#include "compasscal/io/pd0_reader.h"

namespace compasscal {

/// Instrument set-up written into the fixed leader, and sensor values.
struct Pd0WriteOptions {
  double frequency_khz = 300;    ///< 75, 150, 300, 600, 1200 or 2400 kHz
  double beam_angle_deg = 20;    ///< 15, 20 or 30 deg
  bool convex = true;            ///< convex transducer
  bool mark_simulated = true;    ///< set the fixed leader's "simulated data"
                                 ///< flag (byte 7) -- the data are simulated
  /// Beam (default) or Earth: in earth coordinates (EX = 0x1C, tilts used)
  /// the cast's u, v, w are written directly in whole mm/s (rounded) with
  /// error velocity 0, as an instrument set to EX11100 records them.
  Pd0Coordinates coordinates = Pd0Coordinates::Beam;
  bool bottom_track_block = true;  ///< write an (empty) bottom-track block, as
                                   ///< LADCP set-ups with BT enabled do
  /// Record the package depth as pressure (dbar, 0.001 dbar resolution, by
  /// the inverse of the UNESCO 1983 depth formula at latitude_deg) and ED
  /// (0.1 m) and declare a pressure sensor (EZ bit 5).  Off by default: the
  /// real LADCP Workhorses have none, depth comes from the CTD.
  bool record_pressure = false;
  double latitude_deg = 45;      ///< for the pressure, deg [-90, 90]
  double salinity_ppt = 35;      ///< ES, whole ppt 0..40
  double temperature_c = 10;     ///< ET, deg C -5..40 (0.01 deg resolution)
  double sound_speed_m_s = 1500; ///< EC, whole m/s 1400..1600
  std::uint32_t serial_number = 0;     ///< instrument serial number
  std::uint32_t first_ensemble = 1;    ///< number of the first ensemble, >= 1
};

/// Encode the cast as PD0 bytes (see the file comment).  The cast needs: at
/// least one ensemble, 1..255 bins with equally spaced bin_distance (m, > 0;
/// stored in cm, the cell size is bin_distance[1] - bin_distance[0], one bin
/// gives the cell size bin_distance[0]), finite times (UTC s since 1970, years
/// 1980..2079 for the 2-digit RTC; stored to 0.01 s), headings (any real,
/// stored wrapped to [0, 360) at 0.01 deg), |pitch|, |roll| <= 90 deg (0.01
/// deg), u v w of ensembles x bins (m/s, |value| < 32.7 m/s or NaN), depth
/// (m) when record_pressure.  looks_down selects the up bit of the system
/// configuration word.  Throws std::invalid_argument naming the problem.
std::vector<std::uint8_t> encodePd0(const LadcpCast& cast, const Pd0WriteOptions& opt = {});

/// encodePd0 written to path (temporary name, then rename).  Throws
/// std::invalid_argument as encodePd0, std::runtime_error on I/O failure.
void writePd0File(const LadcpCast& cast, const std::string& path,
                  const Pd0WriteOptions& opt = {});

/// Byte offsets of the data types within an ensemble of the writer's layout
/// for `cells` cells (1..255) and 4 beams: fixed leader, variable leader,
/// velocity, correlation, echo, percent good[, bottom track].
std::vector<std::uint16_t> pd0WriterOffsets(int cells, bool bottom_track_block);

}  // namespace compasscal
