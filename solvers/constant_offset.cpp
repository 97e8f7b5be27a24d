#include "compasscal/solvers/constant_offset.h"

#include <cmath>

namespace compasscal {

namespace {
double cost(const std::vector<const VirtualCast*>& casts, double c_deg) {
  double s = 0;
  for (const VirtualCast* v : casts)
    s += std::norm(v->evaluateConstant(c_deg) - v->sadcp) / (v->sadcp_sigma * v->sadcp_sigma);
  return s;
}

/// The closed form's sigma, deg: the Gauss-Newton variance of c,
/// s^2 / sum_v |M_v|^2 / sigma_v^2 (rad^2), with the noise level s^2 the
/// residual cost over its 2m - 1 degrees of freedom (m casts, two
/// components each, one parameter), so that a misfit larger than the
/// stated sigmas widens it; NaN with fewer than one degree of freedom.
double constantSigmaDeg(const std::vector<const VirtualCast*>& casts, double cost) {
  double info = 0;  // per rad^2, unit noise
  for (const VirtualCast* v : casts) info += std::norm(v->totalWeight()) / (v->sadcp_sigma * v->sadcp_sigma);
  const int dof = 2 * static_cast<int>(casts.size()) - 1;
  if (!(info > 0) || dof < 1) return NAN;
  return std::sqrt(cost / dof / info) * kRadToDeg;
}
}  // namespace

ConstantFit fitConstantOffset(const std::vector<const VirtualCast*>& casts) {
  Complex z(0, 0);
  for (const VirtualCast* v : casts)
    z += v->totalWeight() * std::conj(v->sadcp - v->drift) / (v->sadcp_sigma * v->sadcp_sigma);
  ConstantFit f;
  if (std::abs(z) == 0) {
    f.determined = false;
    f.c_deg = 0;
  } else {
    f.c_deg = std::arg(z) * kRadToDeg;
  }
  f.cost = cost(casts, f.c_deg);
  f.sd_deg = f.determined ? constantSigmaDeg(casts, f.cost) : NAN;
  return f;
}

ConstantFit scanConstantOffset(const std::vector<const VirtualCast*>& casts,
                               double step_deg) {
  ConstantFit best;
  best.cost = INFINITY;
  const int n = static_cast<int>(std::ceil(360.0 / step_deg));
  for (int k = 0; k < n; ++k) {
    const double c = wrap180(k * step_deg);
    const double e = cost(casts, c);
    if (e < best.cost) {
      best.cost = e;
      best.c_deg = c;
    }
  }
  return best;
}

}  // namespace compasscal
