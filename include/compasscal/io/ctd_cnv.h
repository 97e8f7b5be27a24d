// compasscal: Sea-Bird CTD ".cnv" files (SBE Data Processing output), read
// into a plain struct.
//
// The format, as the SBE Data Processing manual describes it: a header of
// lines starting with '*' (written by Seasave: instrument, NMEA position and
// time, system time) and '#' (written by the processing modules: "# nquan",
// "# name i = short: long [unit]", "# interval", "# start_time", "# bad_flag",
// ...), closed by a line "*END*", followed by one whitespace-separated ASCII
// line per scan with one value per "# name" column.
#pragma once

#include <cstddef>
#include <istream>
#include <limits>
#include <string>
#include <vector>

#include "compasscal/core/enum_names.h"

namespace compasscal {

/// Which header time the elapsed-time column timeS counts from.
///
/// The SBE Data Processing manual defines timeS as the time elapsed since the
/// first scan of the acquisition and "# start_time" as the time of that first
/// scan (its source given in brackets, e.g. "[NMEA time, header]").  Seasave
/// also writes "* System UTC" (the PC clock at the start of acquisition) and
/// "* NMEA UTC (Time)" (the GPS time received then); they may differ from each
/// other by a second or so, which the LADCP/CTD lag estimate absorbs.
enum class CnvTimeReference {
  kAuto,       ///< "# start_time", else "* System UTC", else "* NMEA UTC (Time)"
  kStartTime,  ///< "# start_time" (error if absent)
  kSystemUtc,  ///< "* System UTC" (error if absent)
  kNmeaUtc,    ///< "* NMEA UTC (Time)" (error if absent)
};
/// "auto", "start_time", "system_utc", "nmea_utc" (config
/// inputs.ctd.time_reference).
const std::vector<EnumName<CnvTimeReference>>& enumNames(CnvTimeReference);

/// One CTD cast as read from a .cnv file.  Bad-flag values are NaN.
struct CtdCast {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  std::string source;  ///< the file it came from

  /// UTC (s since 1970) that timeS counts from (the chosen reference time);
  /// NaN when the header has none of the reference times.
  double start_time = kNaN;
  /// Which header line start_time came from: "start_time", "System UTC",
  /// "NMEA UTC" or "" when none.
  std::string start_time_source;
  /// The note in brackets after "# start_time" as written ("NMEA time,
  /// header", "System UTC, header", "Instrument's time stamp, header"; ""
  /// if none): which clock Sea-Bird's Data Conversion took it from.
  std::string start_time_note;
  /// The column the scans' times came from: "timeQ" (NMEA seconds since
  /// 2000), "timeJ", "timeS", or "" when none.
  std::string scan_time_column;
  double header_start_time = kNaN;  ///< "# start_time", UTC s (NaN if absent)
  double system_utc = kNaN;         ///< "* System UTC", UTC s (NaN if absent)
  double nmea_utc = kNaN;           ///< "* NMEA UTC (Time)", UTC s (NaN if absent)

  /// Position from "* NMEA Latitude / Longitude" (deg N / deg E, west and
  /// south negative); NaN when the header does not have them.
  double lat = kNaN;
  double lon = kNaN;

  /// "# interval = seconds: x" -> x (s between scans); NaN when the file
  /// is binned in another unit (e.g. "decibars") or the line is absent.
  double interval_s = kNaN;
  std::string interval_unit;  ///< "seconds", "decibars", ... ("" if absent)
  double bad_flag = kNaN;     ///< "# bad_flag" value (NaN if absent)

  /// Short names of the columns in file order ("timeS", "prDM", ...).
  std::vector<std::string> column_names;
  /// Long descriptions of the columns ("Pressure, Digiquartz [db]").
  std::vector<std::string> column_descriptions;

  /// UTC (s since 1970) of each scan: from timeQ (s since 2000-01-01) if
  /// present, else timeJ (1-based day of the year of the reference time),
  /// else start_time + timeS.  All NaN when the file has no time column or
  /// no reference time.
  std::vector<double> time;
  std::vector<double> elapsed_s;      ///< timeS per scan (s); empty if absent
  std::vector<double> pressure_dbar;  ///< prDM / prdM / prSM per scan (dbar)
  std::vector<double> depth_m;        ///< depSM (m, Sea-Bird's salt-water
                                      ///< depth); empty if absent
  std::vector<double> scan_lat;       ///< "latitude" column (deg N); empty if absent
  std::vector<double> scan_lon;       ///< "longitude" column (deg E); empty if absent
  std::string pressure_column;        ///< which column pressure came from

  /// All values, scans x columns, row-major: value(i, c) = values[i * ncols + c].
  std::vector<double> values;

  std::size_t scans() const { return pressure_dbar.size(); }
  /// Index of the column with this short name, or -1 when absent.
  int columnIndex(const std::string& name) const;
  /// All scans of the named column (NaN = bad flag); throws
  /// std::out_of_range naming the column when it is absent.
  std::vector<double> column(const std::string& name) const;
};

/// Read a Sea-Bird .cnv file.
///
/// Throws std::runtime_error, the message starting "path:line:" where a line
/// is to blame, when the file cannot be opened, the header has no "*END*"
/// (truncated), the "# name" lines are missing, out of order or disagree with
/// "# nquan", there is no pressure column (prDM, prdM or prSM), a data line
/// does not have one finite number per column, the number of data lines
/// differs from "# nvalues" (when given: a file truncated at a line end), a
/// header time or NMEA position cannot be parsed, or there are no data lines.  The chosen time reference
/// must exist unless it is kAuto.
/// Pressures outside -100..12 000 dbar (deeper than any ocean: kPa or Pa
/// instead of dbar) are refused naming the line.  Text quoted from the file
/// in messages is printable ASCII (other bytes as \xNN), so a binary file
/// given by mistake cannot put raw bytes into our outputs.
/// The file is read whole first, a regular file or a pipe, at most
/// kMaxCnvFileBytes (else refused, naming the file).
CtdCast readCtdCnv(const std::string& path,
                   CnvTimeReference reference = CnvTimeReference::kAuto);
/// The same from a stream (name is used in messages).
CtdCast readCtdCnv(std::istream& in, const std::string& name,
                   CnvTimeReference reference = CnvTimeReference::kAuto);

/// The largest CNV file read, bytes (1 GiB; a 6-hour cast at 24 Hz is
/// about 80 MB).
constexpr std::size_t kMaxCnvFileBytes = std::size_t{1} << 30;

/// Throw std::runtime_error naming the file unless the cast is a time
/// series: not binned in another unit than seconds (a pressure-binned
/// profile .cnv given instead of the time series), a time for every scan,
/// strictly increasing.
void requireCtdTimeSeries(const CtdCast& cast);

/// Parse a Sea-Bird header time "Jan 13 2015 06:07:54" (month name, day,
/// year, hh:mm:ss; extra spaces and a trailing "[...]" allowed) to UTC
/// seconds since 1970.  Throws std::invalid_argument naming the text.
double parseSeabirdTime(const std::string& text);

/// Parse an NMEA header position "26 59.67 N" / "079 36.96 W" (degrees,
/// decimal minutes, hemisphere N/S/E/W) to signed decimal degrees (north and
/// east positive).  Throws std::invalid_argument naming the text when it is
/// malformed or out of range (minutes >= 60, |lat| > 90, |lon| > 180).
double parseNmeaPosition(const std::string& text);

}  // namespace compasscal
