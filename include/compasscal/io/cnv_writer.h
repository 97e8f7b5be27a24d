// compasscal: write a CTD time series as a Sea-Bird ".cnv" file (the layout
// SBE Data Processing writes and readCtdCnv reads), and sea pressure from
// depth by the inverse of the UNESCO 1983 depth formula.
//
// The file: a Seasave-style '*' header (instrument line, NMEA Latitude /
// Longitude / UTC, System UTC, ship and station comment lines), the '#'
// processing header (nquan, nvalues, units, one "# name i = short: long
// [unit]" per column, spans, "# interval = seconds: dt", "# start_time = ...
// [System UTC, header]", "# bad_flag = -9.990e-29", file_type = ascii),
// "*END*", and one line per scan with the columns
//     timeS (Time, Elapsed [seconds], 0.001 s), prDM (Pressure, Digiquartz
//     [db], 0.001 dbar), depSM (Depth [salt water, m], 0.001 m), t090C
//     (Temperature [ITS-90, deg C], 0.0001), sal00 (Salinity, Practical [PSU],
//     0.0001), flag (0.0000e+00).
// Lines end in CRLF as on the Windows PCs that run Seasave.  timeS counts
// from the header time (start_time, whole seconds, the floor of the first
// scan's time), so the first scan has timeS in [0, 1).
#pragma once

#include <string>
#include <vector>

#include "compasscal/core/ladcp_cast.h"

namespace compasscal {

/// Sea pressure (dbar) at depth z (m, positive down, -10..11000) and latitude
/// lat_deg (deg, [-90, 90]): the inverse of depthFromPressureUnesco1983,
/// found by Newton iteration to 1e-9 dbar (depth back to < 1e-8 m).  NaN
/// depth gives NaN.  Throws std::invalid_argument for a latitude outside
/// [-90, 90] or a depth outside the range.
double pressureFromDepthUnesco1983(double depth_m, double lat_deg);

/// One CTD time series to be written.
struct CtdTimeSeries {
  std::vector<double> time;     ///< UTC s since 1970 by the CTD's clock, increasing
  std::vector<double> depth_m;  ///< package depth, m, positive down (finite)
  std::vector<double> temperature_c;  ///< deg C; empty: a standard profile
                                      ///< 2 + 18 exp(-z / 500 m)
  std::vector<double> salinity_psu;   ///< PSU; empty: 35
  double lat_deg = 0;           ///< station position, deg N [-90, 90]
  double lon_deg = 0;           ///< deg E [-180, 180]
  double interval_s = 1.0;      ///< scan interval written as "# interval", s
  std::string ship = "simulated";     ///< for the "** Ship:" comment line
  std::string station = "";           ///< for the "** Station:" comment line
};

/// What a simulated CTD record has beyond the cast at each end, s.
constexpr double kCtdMarginS = 10.0;

/// The CTD time series of a cast's package depth: scans every interval_s
/// (s, > 0; 1.0 = the 1 Hz "time" files of LADCP processing) from
/// kCtdMarginS before the first ensemble time to kCtdMarginS after the
/// last, depth linearly interpolated between the ensembles (cast.depth, m;
/// held at the first and last ensemble's beyond them), time by the CTD
/// clock = LADCP time +
/// clock_offset_s (s; positive: the CTD clock runs ahead of the LADCP's).
/// lat/lon (deg) go into the header.  Throws std::invalid_argument when the
/// cast has fewer than 2 ensembles or non-finite depths or times.
CtdTimeSeries ctdSeriesFromCast(const LadcpCast& cast, double lat_deg, double lon_deg,
                                double interval_s = 1.0, double clock_offset_s = 0.0);

/// Write the series as a .cnv file (temporary name + rename).  Pressure from
/// depth by pressureFromDepthUnesco1983 at lat_deg.  Throws
/// std::invalid_argument for an empty or inconsistent series (lengths,
/// non-finite values, times not increasing, depth outside -10..11000 m),
/// std::runtime_error on I/O failure.
void writeCtdCnv(const CtdTimeSeries& series, const std::string& path);

}  // namespace compasscal
