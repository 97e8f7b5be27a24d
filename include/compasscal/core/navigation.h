// compasscal: ship navigation (GPS fixes) and interpolation in time.
#pragma once

#include <string>
#include <vector>

namespace compasscal {

/// One GPS fix: UTC time (s since 1970), latitude (deg N), longitude (deg E).
struct NavFix {
  double time;
  double lat;
  double lon;
};

/// A time-ordered series of fixes.
struct Navigation {
  std::string source;
  std::vector<NavFix> fixes;  ///< sorted by time, no NaN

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

/// Navigation from SADCP per-profile positions (drops NaN positions, sorts).
struct SadcpProfiles;
Navigation navigationFromSadcp(const SadcpProfiles& sadcp);

}  // namespace compasscal
