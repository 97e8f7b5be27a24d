// compasscal: the robust loss on a station's misfit (joint and hard-iron fits).
#pragma once

#include <vector>

#include "compasscal/core/enum_names.h"

namespace compasscal {

/// Loss on each station's residual block: plain least squares, Huber (linear
/// beyond the scale) or Cauchy (logarithmic beyond it).  Config names
/// "none", "huber", "cauchy".
enum class RobustLoss { kNone, kHuber, kCauchy };
const std::vector<EnumName<RobustLoss>>& enumNames(RobustLoss);

}  // namespace compasscal
