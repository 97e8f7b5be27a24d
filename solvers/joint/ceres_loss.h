// compasscal (internal to the Ceres translation units): the Ceres loss of a
// RobustLoss.
#pragma once

#include <ceres/ceres.h>

#include <stdexcept>

#include "compasscal/solvers/robust_loss.h"

namespace compasscal {

/// The loss on a residual block whose residuals are in units of sigma_ms
/// (m/s), for a misfit scale in cm/s.  nullptr for kNone: Ceres' plain
/// least squares.  Throws std::invalid_argument for a value outside the enum.
inline ceres::LossFunction* makeCeresLoss(RobustLoss loss, double scale_cm_s, double sigma_ms) {
  const double a = (scale_cm_s / 100.0) / sigma_ms;
  switch (loss) {
    case RobustLoss::kNone: return nullptr;
    case RobustLoss::kHuber: return new ceres::HuberLoss(a);
    case RobustLoss::kCauchy: return new ceres::CauchyLoss(a);
  }
  throw std::invalid_argument("unknown robust loss " + std::to_string(static_cast<int>(loss)));
}

}  // namespace compasscal
