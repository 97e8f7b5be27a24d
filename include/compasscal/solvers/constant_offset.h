// compasscal: the heading-independent constant offset per station (paper §3.1).
#pragma once

#include <cmath>
#include <vector>

#include "compasscal/reduce/virtual_cast.h"

namespace compasscal {

/// Result of a constant-offset fit.
struct ConstantFit {
  double c_deg = 0;      ///< the offset, deg, in (-180, 180]
  double cost = 0;       ///< sum_v |V_v(c) - S_v|^2 / sigma_v^2 (dimensionless)
  bool determined = true;///< false when no virtual cast has weight (M_v = 0)
  /// The closed form's sigma, deg (>= 0; NaN where undetermined): its
  /// Gauss-Newton variance at the noise level of the station's own residual
  /// (fitConstantOffset only; docs/design.md §4, "Constant offset").
  double sd_deg = NAN;
};

/// Closed form (a weighted orthogonal Procrustes problem): minimises
/// sum_v |D_v + exp(-ic) M_v - S_v|^2 / sigma_v^2, so
/// c = arg( sum_v M_v conj(S_v - D_v) / sigma_v^2 ).
ConstantFit fitConstantOffset(const std::vector<const VirtualCast*>& casts);

/// The paper's cross-check: the same cost scanned over [0, 360) in steps of
/// step_deg (> 0); returns the best grid value.
ConstantFit scanConstantOffset(const std::vector<const VirtualCast*>& casts,
                               double step_deg);

}  // namespace compasscal
