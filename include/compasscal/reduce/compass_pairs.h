// compasscal: the compass comparison of a dual-head LADCP as evidence
// (docs/design.md §14).  At simultaneous ensembles the two heads' measured
// headings differ by
//     theta_up - theta_down = mu + C_down(theta_down) - C_up(theta_up),
// mu the mounting azimuth between the heads and C each head's own heading
// error at its own measured heading (C = actual - measured).  For the
// sinusoid C = a cos θ + b sin θ the bin means of this relation are exact:
// what a bin needs is the mean difference and the mean cos/sin of each
// head's heading over its pairs.
#pragma once

#include <vector>

#include "compasscal/core/ladcp_cast.h"

namespace compasscal {

/// One 10° bin of the down head's measured heading.
struct CompassPairBin {
  double center_deg = 0;       ///< bin centre, deg of the down heading
  int pairs = 0;               ///< paired ensembles in the bin
  double diff_deg = 0;         ///< mean of theta_up - theta_down, deg (unwrapped
                               ///< within +-180 of the cast's circular mean)
  double diff_sd_deg = 0;      ///< scatter of the differences in the bin, deg
  double cos_down = 0, sin_down = 0;  ///< means of cos/sin theta_down
  double cos_up = 0, sin_up = 0;      ///< means of cos/sin theta_up
};

/// The bins of a cast, each down ensemble paired with the up head's heading
/// interpolated to its time (unwrapped, between up ensembles at most
/// max_gap_s apart, so that a turning package is compared at one instant).
/// Ensembles with NaN time or heading are not used; bins without pairs are
/// left out.  max_gap_s > 0.
std::vector<CompassPairBin> compassPairBins(const LadcpCast& down, const LadcpCast& up,
                                            double max_gap_s = 3.0);

}  // namespace compasscal
