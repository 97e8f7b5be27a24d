// compasscal: shipboard ADCP profiles (CODAS-style), as the readers deliver them.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace compasscal {

/// Shipboard ADCP averaged profiles (typically 5-minute ensembles): absolute
/// ocean velocity referenced to true north, u east, v north, m/s, NaN = no
/// data.  Per-cell arrays are row-major, profile by profile:
/// value(k, c) = u[k * cells + c].
struct SadcpProfiles {
  std::string source;          ///< file it came from
  std::size_t cells = 0;       ///< depth cells per profile
  std::vector<double> time;    ///< profile mid-time, UTC s since 1970
  std::vector<double> lon;     ///< ship longitude per profile, deg E (NaN unknown)
  std::vector<double> lat;     ///< ship latitude per profile, deg N (NaN unknown)
  std::vector<double> depth;   ///< profiles x cells, m positive down
  std::vector<double> u, v;    ///< profiles x cells, m/s

  std::size_t profiles() const { return time.size(); }
};

}  // namespace compasscal
