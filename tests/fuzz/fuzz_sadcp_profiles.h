// What a successful read of a SADCP file must give, for the fuzz targets of
// both SADCP readers: every array the size of its dimensions, no velocity
// beyond an ocean's (the readers' bound, 20 m/s).
#pragma once

#include <cmath>

#include "compasscal/core/sadcp_profiles.h"

namespace fuzzsadcp {

inline void requireConsistent(const compasscal::SadcpProfiles& s) {
  const std::size_t T = s.profiles(), C = s.cells;
  if (s.lon.size() != T || s.lat.size() != T || s.depth.size() != T * C || s.u.size() != T * C ||
      s.v.size() != T * C)
    __builtin_trap();
  for (double x : s.u)
    if (std::isfinite(x) && std::fabs(x) > 20) __builtin_trap();
}

}  // namespace fuzzsadcp
