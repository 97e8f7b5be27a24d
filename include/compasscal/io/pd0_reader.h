// compasscal: decode of Teledyne RDI PD0 raw files (WorkHorse, Sentinel,
// Long Ranger and other BroadBand-family instruments) into plain structs.
//
// Format after RDI's "WorkHorse Commands and Output Data Format": every
// ensemble starts with the header id 0x7F 0x7F, a 16-bit little-endian byte
// count N (header id to the last data byte, checksum excluded), a spare byte,
// the number of data types and their offsets; the two bytes after those N
// bytes hold the checksum, the sum of the N bytes modulo 65536.  Data types
// decoded: fixed leader (0x0000), variable leader (0x0080), velocity (0x0100),
// correlation (0x0200), echo intensity (0x0300), percent good (0x0400),
// bottom track (0x0600).  Other ids (status 0x0500, navigation, vendor
// blocks) are skipped; fields of the variable leader that shorter (Ocean
// Surveyor, older firmware) leaders lack -- error status, pressure, Y2K
// clock -- are left 0 / NaN / taken from the 2-digit clock.  Ensembles
// without a 0x0000 fixed leader (e.g. the narrowband half of an Ocean
// Surveyor's interleaved BB/NB pinging, leader ids 0x0001/0x0081) are skipped
// with a warning and counted as malformed.
//
// Time: the Y2K clock of the variable leader (bytes 57..64, century 19..21)
// when present, else the 2-digit RTC year with the pivot 80 (80..99 -> 19xx,
// 00..79 -> 20xx); a clock that is not a valid date gives NaN and a warning.
//
// Values are stored as recorded: velocities in mm/s in the recorded
// coordinate system (beam 1..4, instrument X Y Z E, or earth E N U Err,
// see Pd0Config::coordinates), with RDI's bad value -32768 as NaN.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace compasscal {

/// Thrown when a file cannot be decoded at all (unreadable, empty, no valid
/// PD0 ensemble).  what() names the file and the byte offset.
class Pd0Error : public std::runtime_error {
 public:
  Pd0Error(const std::string& source, std::size_t byte_offset,
           const std::string& problem);
  const std::string& source() const { return source_; }
  std::size_t byteOffset() const { return byte_offset_; }

 private:
  std::string source_;
  std::size_t byte_offset_;
};

/// Coordinate system of the recorded velocities (EX command bits 4..3).
enum class Pd0Coordinates { Beam = 0, Instrument = 1, Ship = 2, Earth = 3 };

/// Text name ("beam", "inst", "ship", "earth") of a coordinate system.
const char* coordinatesName(Pd0Coordinates c);

/// Instrument set-up from the fixed leader of the first decoded ensemble.
struct Pd0Config {
  int firmware_version = 0;        ///< CPU firmware version (e.g. 51, 16)
  int firmware_revision = 0;       ///< CPU firmware revision (e.g. 41, 20)
  std::uint16_t system_config = 0; ///< system configuration word (LSB|MSB<<8)
  double frequency_khz = 0;        ///< 75, 150, 300, 600, 1200, 2400 kHz
  double beam_angle_deg = 0;       ///< 15, 20, 30 deg; or the fixed-leader
                                   ///< beam-angle byte when the word says "other"
  bool convex = true;              ///< convex (true) or concave transducer
  bool looks_up = false;           ///< system configuration bit 7: up-facing;
                                   ///< the majority over the file's ensembles
                                   ///< (the bit follows the tilt sensor)
  bool real_data = true;           ///< false: simulated data flag set
  int beams = 0;                   ///< number of beams (1..4 used here)
  int cells = 0;                   ///< number of depth cells (WN), 1..255
  int pings_per_ensemble = 0;      ///< WP
  double cell_size_m = 0;          ///< depth cell length WS, m (vertical)
  double blank_m = 0;              ///< blank after transmit WF, m
  double bin1_distance_m = 0;      ///< vertical distance transducer -> centre
                                   ///< of cell 1, m (some firmware adjusts it
                                   ///< by cm between ensembles; first kept,
                                   ///< a move by > 0.1 cell is a change)
  double transmit_pulse_m = 0;     ///< transmit pulse length, m
  double transmit_lag_m = 0;       ///< transmit lag distance, m
  int profiling_mode = 0;          ///< WM
  int low_corr_threshold = 0;      ///< WC, counts 0..255
  int code_repetitions = 0;        ///< number of code repetitions
  int percent_good_min = 0;        ///< WG, percent
  double error_velocity_max_m_s = 0; ///< WE, m/s
  std::uint8_t coord_transform = 0;  ///< EX byte as recorded
  Pd0Coordinates coordinates = Pd0Coordinates::Beam;  ///< EX bits 4..3
  bool tilts_used = false;         ///< EX bit 2: tilts used in the transform
  bool three_beam_used = false;    ///< EX bit 1: 3-beam solutions allowed
  bool bin_mapping = false;        ///< EX bit 0: bin mapping used
  double heading_alignment_deg = 0;  ///< EA, deg, -179.99..180
  double heading_bias_deg = 0;       ///< EB, deg, -179.99..180 (usually the
                                     ///< magnetic declination)
  std::uint8_t sensor_source = 0;    ///< EZ byte: bit6 sound speed, 5 depth,
                                     ///< 4 heading, 3 pitch, 2 roll,
                                     ///< 1 salinity, 0 temperature from sensor
  std::uint8_t sensors_available = 0;  ///< same bits: sensors fitted
  std::uint32_t serial_number = 0;   ///< instrument serial number (0 if absent)
  std::uint8_t system_power = 0;     ///< CQ
  std::uint16_t bandwidth = 0;       ///< WB

  /// True when the heading came from the internal compass (EZ bit 4).
  bool headingFromSensor() const { return (sensor_source & 0x10) != 0; }
  /// Vertical distance of the centre of cell c (0-based) from the
  /// transducer, m: bin1_distance_m + c * cell_size_m.
  double cellDistance(int c) const { return bin1_distance_m + c * cell_size_m; }
};

/// One decoded ensemble.  Per-cell arrays are cell-major:
/// value(cell c, beam b) = array[c * beams + b], beams/cells as in Pd0Config.
struct Pd0Ensemble {
  std::size_t byte_offset = 0;   ///< offset of the 0x7F7F header in the file
  std::uint32_t number = 0;      ///< ensemble number (with the MSB byte)
  double time = 0;               ///< RTC time, UTC s since 1970 (NaN if the
                                 ///< clock fields are not a valid date)
  bool looks_up = false;         ///< system configuration bit 7 of this ensemble
  double heading_deg = 0;        ///< EH, 0..359.99 deg as recorded (EB applied
                                 ///< by the instrument)
  double pitch_deg = 0;          ///< EP, -20..20 deg typically, as recorded
                                 ///< (raw tilt 1, not yet corrected for roll)
  double roll_deg = 0;           ///< ER, deg as recorded (tilt 2)
  double heading_std_deg = 0;    ///< deg
  double pitch_std_deg = 0;      ///< deg
  double roll_std_deg = 0;       ///< deg
  double salinity_ppt = 0;       ///< ES, ppt
  double temperature_c = 0;      ///< ET, deg C
  double depth_m = 0;            ///< ED transducer depth, m (0 if no sensor)
  double sound_speed_m_s = 0;    ///< EC, m/s
  double pressure_dbar = 0;      ///< pressure, dbar (signed; 0 without a
                                 ///< sensor); NaN when the leader has no
                                 ///< pressure field
  double pressure_variance_dbar = 0;  ///< dbar; NaN when absent
  std::uint16_t bit_result = 0;  ///< built-in test result word
  std::uint32_t error_status = 0;  ///< error status word (0 if absent)
  bool attitude_ok = true;       ///< false: |pitch| > 90, |roll| > 90 or
                                 ///< heading outside [0, 360]

  bool has_velocity = false;
  std::vector<float> velocity_mm_s;   ///< cells x beams, mm/s, NaN = bad
  std::vector<std::uint8_t> correlation;   ///< cells x beams, counts 0..255
                                           ///< (all 0 without has_correlation)
  bool has_correlation = false;  ///< a complete correlation block (0x0200) was
                                 ///< recorded (RDI's WD command can leave it out)
  std::vector<std::uint8_t> echo_intensity;  ///< cells x beams, counts
  std::vector<std::uint8_t> percent_good;    ///< cells x beams, percent

  bool has_bottom_track = false;
  std::array<double, 4> bt_range_m{};        ///< vertical range per beam, m
                                             ///< (0 = no bottom found)
  std::array<double, 4> bt_velocity_mm_s{};  ///< recorded coordinates, mm/s,
                                             ///< NaN = bad
  std::array<std::uint8_t, 4> bt_correlation{};  ///< counts
  std::array<std::uint8_t, 4> bt_amplitude{};    ///< evaluation amplitude
  std::array<std::uint8_t, 4> bt_percent_good{}; ///< percent
};

/// What the decoder met on its way through the file.
struct Pd0DecodeReport {
  std::size_t bytes = 0;                ///< size of the input
  std::size_t ensembles_decoded = 0;    ///< ensembles in Pd0File::ensembles
  std::size_t checksum_failures = 0;    ///< ensembles skipped: bad checksum
  std::size_t resyncs = 0;              ///< times bytes were skipped to find
                                        ///< the next header
  std::size_t skipped_bytes = 0;        ///< bytes skipped while resyncing
  std::size_t truncated_trailing_bytes = 0;  ///< bytes of an incomplete last
                                             ///< ensemble
  std::size_t malformed_ensembles = 0;  ///< checksum ok but layout unusable,
                                        ///< or the configuration differs from
                                        ///< the first ensemble's
  std::size_t config_changed_ensembles = 0;  ///< of malformed_ensembles: beams,
                                            ///< cells, EX, system configuration,
                                            ///< cell size, beam angle, blank,
                                            ///< bin-1 distance (by more than a
                                            ///< tenth of a cell), EA, EB or the
                                            ///< heading source (EZ bit 4)
                                            ///< differ from the first ensemble's
  std::size_t impossible_attitude = 0;  ///< ensembles with attitude_ok false
  std::vector<std::string> warnings;    ///< each names file, ensemble (#n: its
                                        ///< position in the file), offset
};

/// A decoded PD0 file.
struct Pd0File {
  std::string source;                 ///< file name (or label of a buffer)
  Pd0Config config;                   ///< from the first decoded ensemble
  std::vector<Pd0Ensemble> ensembles; ///< in file order
  Pd0DecodeReport report;
};

/// The largest PD0 file read, bytes (1 GiB; decoded it takes about five
/// times as much memory).
constexpr std::size_t kMaxPd0FileBytes = std::size_t{1} << 30;

/// Decode the PD0 file at `path`: a regular file, or a pipe or device read as
/// a stream (e.g. `<(zcat x.000.gz)`).  Throws Pd0Error (naming the file and
/// the offset) when it cannot be read, is empty, holds more than `max_bytes`
/// (checked before reading a regular file; a stream is read no further), or
/// holds no valid ensemble; everything less serious is counted in the report.
Pd0File readPd0File(const std::string& path, std::size_t max_bytes = kMaxPd0FileBytes);

/// The bytes of the PD0 file at `path`, not decoded; the same errors as
/// readPd0File except the decoding's.
std::vector<std::uint8_t> readPd0Bytes(const std::string& path,
                                       std::size_t max_bytes = kMaxPd0FileBytes);

/// Decode PD0 bytes already in memory; `source` labels the messages (file
/// name or e.g. "<buffer>").  Same errors as readPd0File.  Never reads
/// outside [data, data + size).
Pd0File decodePd0(const std::uint8_t* data, std::size_t size,
                  const std::string& source);

}  // namespace compasscal
