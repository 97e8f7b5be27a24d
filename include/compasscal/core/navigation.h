// compasscal: ship navigation (GPS fixes) and interpolation in time.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace compasscal {

/// One GPS fix: UTC time (s since 1970), latitude (deg N), longitude (deg E).
struct NavFix {
  double time;
  double lat;
  double lon;
  std::size_t row = 0;  ///< where in its file (Navigation::row_name), for messages
};

/// The fastest a ship is taken to move between two fixes, m/s (20 kn);
/// faster implies a bad fix (screenNavigation).
constexpr double kMaxShipSpeedMs = 10.0;
/// The longest gap between fixes that positionAt bridges by default, s
/// (reduction.navigation_max_gap_s).
constexpr double kDefaultNavMaxGapS = 900.0;
/// The longest a glitch lasts, s: a run of fixes joined to its neighbours
/// at more than kMaxShipSpeedMs is left out only if this short (10 min).
constexpr double kMaxGlitchS = 600.0;
/// Positions this close, m, are one position to the speed test (GPS noise
/// of fixes a second apart; duplicates of one time within it are kept).
constexpr double kFixNoiseM = 50.0;

/// What screenNavigation left out, by reason.
struct NavScreen {
  int missing = 0;         ///< NaN (or fill-value) latitude or longitude
  int zero = 0;            ///< exactly 0 N 0 E (what Seasave writes without GPS)
  int out_of_range = 0;    ///< |lat| > 90 or |lon| > 360
  int duplicate_time = 0;  ///< one time, positions farther apart than kFixNoiseM
  int too_fast = 0;        ///< implying a ship speed above kMaxShipSpeedMs
  std::size_t total = 0;   ///< fixes screened
  double max_speed_ms = kMaxShipSpeedMs;  ///< the speed bound applied, m/s
  std::string first;       ///< the first left out: time, row, values and why
  int dropped() const { return missing + zero + out_of_range + duplicate_time + too_fast; }
};

/// A time-ordered series of fixes.
struct Navigation {
  std::string source;
  std::string row_name = "row";  ///< what NavFix::row counts ("line", "scan", "profile")
  std::vector<NavFix> fixes;  ///< sorted by time, no NaN (once screened)
  NavScreen screened;         ///< what screenNavigation left out

  /// Position at time t by linear interpolation between the bracketing fixes
  /// (longitude unwrapped across the dateline).  Returns false when t is
  /// outside the fixes by more than max_gap_s or the nearest fixes are more
  /// than max_gap_s apart.
  bool positionAt(double t, double max_gap_s, double* lat, double* lon) const;
  /// Why positionAt(t, max_gap_s) fails, in words for the user: no fixes,
  /// t outside the fixes' time span (the files do not overlap in time), or
  /// a gap in the fixes longer than max_gap_s (s).
  std::string whyNoPosition(double t, double max_gap_s) const;
};

/// Leave out of nav->fixes the fixes no ship has (docs/design.md §13):
/// NaN positions, exactly 0 N 0 E, latitude beyond +-90 deg or longitude
/// beyond +-360 deg, fixes of one time at positions more than kFixNoiseM
/// apart, and runs of fixes of at most kMaxGlitchS implying a speed above
/// max_speed_ms (m/s) to each neighbouring run, where those have more fixes
/// (a glitch).  Fixes
/// more than max_gap_s (s) apart, which positionAt does not bridge, are not
/// compared.  Sorts by time (stable) first; records the counts and the
/// first example in nav->screened.
void screenNavigation(Navigation* nav, double max_gap_s = kDefaultNavMaxGapS,
                      double max_speed_ms = kMaxShipSpeedMs);

/// What the screen left out, in words: "<source>: 3 of 1800 navigation
/// fixes left out (3 at 0 N 0 E, ...; first: ...)"; "" if none.
std::string navigationScreenText(const Navigation& nav);

/// Navigation from SADCP per-profile positions, screened (screenNavigation
/// with max_gap_s, s: NaN and impossible positions left out, counted in
/// `screened`).
struct SadcpProfiles;
Navigation navigationFromSadcp(const SadcpProfiles& sadcp,
                               double max_gap_s = kDefaultNavMaxGapS);

}  // namespace compasscal
