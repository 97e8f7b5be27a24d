// compasscal: one head of a lowered ADCP cast, as the readers deliver it.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace compasscal {

/// The ensembles of one LADCP head during one cast: a plain struct of arrays.
///
/// Velocities are of the water *relative to the package* (what the ADCP
/// measures), in earth coordinates computed with the measured heading and
/// referenced to **magnetic** north (declination not applied), u east, v north,
/// w up, m/s; NaN marks a bad value.  Per-bin arrays are stored row-major,
/// ensemble by ensemble: value(j, b) = u[j * bins() + b].
struct LadcpCast {
  std::string source;                ///< file (or "simulated") it came from
  std::string head = "down";         ///< "down" or "up" looking
  /// The coordinates the file recorded velocities in ("beam", "inst",
  /// "ship", "earth": a PD0 file's EX bits); "" where not known.  Only
  /// earth-coordinate files let LADCPproc's -c act (exports.csv note).
  std::string recorded_coordinates;
  bool looks_down = true;            ///< bins below (true) or above the package
  std::vector<double> time;          ///< UTC, s since 1970, per ensemble
  std::vector<double> depth;         ///< package depth, m, positive down
  std::vector<double> heading;       ///< measured heading, deg from magnetic N
  std::vector<double> pitch;         ///< deg
  std::vector<double> roll;          ///< deg
  std::vector<double> bin_distance;  ///< vertical distance of each bin from
                                     ///< the transducer, m, > 0
  std::vector<double> u, v, w;       ///< ensembles x bins, m/s, NaN = bad

  std::size_t ensembles() const { return time.size(); }
  std::size_t bins() const { return bin_distance.size(); }
  /// Depth of bin b at ensemble j, m (positive down).
  double binDepth(std::size_t j, std::size_t b) const {
    return looks_down ? depth[j] + bin_distance[b] : depth[j] - bin_distance[b];
  }
};

}  // namespace compasscal
