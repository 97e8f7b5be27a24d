// compasscal: the dual-head compass comparison's curve per compass segment,
// as the figure draws it (docs/design.md §9): LDEO_IX's up − down heading
// (deg) against the down head's heading θ, each station's 10° bins pooled
// per segment and fitted by least squares weighted by the bins' pairs,
//
//     y(θ) = c + a1 cos θ + b1 sin θ + a2 cos 2θ + b2 sin 2θ,
//
// with as many harmonics as the bins' headings support: the second where
// they fill at least 18 of the 36 sectors of 10°, the first where at least
// 9, else the constant alone.  A descriptive curve of the comparison (the
// difference of the two heads' errors plus the mounting azimuth), not a
// fit of either head.
#pragma once

#include <string>
#include <vector>

#include "compasscal/report/output_tables.h"

namespace compasscal {

struct ComparisonCurve {
  std::string segment;               ///< the stations' segment ("" without one)
  std::vector<double> heading_deg;   ///< the bins' down-head heading, deg
  /// the bins' up − down heading, deg, unwrapped to within 180° of the
  /// segment's pair-weighted circular mean
  std::vector<double> up_minus_down_deg;
  int sectors = 0;                   ///< distinct 10° sectors the bins fill (0..36)
  int harmonics = 0;                 ///< orders fitted: 0, 1 or 2
  double constant_deg = 0;           ///< c
  double a1_deg = 0, b1_deg = 0;     ///< first harmonic (0 where not fitted)
  double a2_deg = 0, b2_deg = 0;     ///< second harmonic (0 where not fitted)

  /// y at heading theta_deg (deg, any value).
  double at(double theta_deg) const;
};

/// One curve per segment of the comparison's stations, in first-seen order
/// of the comparison's rows.  comparison: compass_comparison.csv (station,
/// down_heading_deg, pairs, up_minus_down_deg); stations: stations.csv
/// (station, segment), which names each station's segment.  Bins without a
/// finite difference, heading or pairs > 0 are left out; a segment with no
/// bin left has no curve.
std::vector<ComparisonCurve> compassComparisonCurves(const CsvTable& comparison,
                                                     const CsvTable& stations);

}  // namespace compasscal
