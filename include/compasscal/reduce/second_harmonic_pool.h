// compasscal: does a compass segment have a second harmonic in C?  Its
// stations' heading-oscillation estimates of the second harmonic, pooled
// (docs/design.md §3, "Soft iron and the oscillation evidence").
#pragma once

#include <vector>

#include "compasscal/reduce/cast_reduction.h"

namespace compasscal {

/// The chi-square (2 degrees of freedom) above which the pooled second
/// harmonic counts as present: p = 0.001, so that a segment without one
/// keeps the first-harmonic evidence on 999 of 1000 cruises.
constexpr double kSecondHarmonicChi2 = 13.8;

/// The stations' second harmonics pooled: the information-weighted mean
/// (a2, b2), deg, with its covariance, under Huber weights on each
/// station's Mahalanobis distance to the pool (at 2: a station whose flow
/// turned with the package cannot carry the test alone), and the
/// chi-square of the mean against zero.
struct SecondHarmonicPool {
  int stations = 0;  ///< stations with the second harmonic regressed
  double a2_deg = 0, b2_deg = 0;
  double a2_sd_deg = 0, b2_sd_deg = 0, rho = 0;  ///< of the mean (NaN with no station)
  double chi2 = 0;                               ///< of the mean against zero, 2 dof
  bool present = false;                          ///< chi2 >= kSecondHarmonicChi2
};

/// Pool the evidences (each ok with second_regressed; others are left
/// out).  Pure arithmetic: no station, no setting.
SecondHarmonicPool poolSecondHarmonic(const std::vector<const HeadingOscillation*>& evidence);

}  // namespace compasscal
