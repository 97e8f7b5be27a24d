#include "compasscal/core/pressure_depth.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "compasscal/core/conventions.h"

namespace compasscal {

namespace {
void checkLatitude(double lat_deg) {
  if (!std::isfinite(lat_deg) || lat_deg < -90.0 || lat_deg > 90.0)
    throw std::invalid_argument("pressure to depth: latitude " + std::to_string(lat_deg) +
                                " deg is not in [-90, 90]");
}
}  // namespace

double gravityUnesco1983(double lat_deg, double pressure_dbar) {
  checkLatitude(lat_deg);
  const double s = std::sin(lat_deg * kDegToRad);
  const double x = s * s;
  return 9.780318 * (1.0 + (5.2788e-3 + 2.36e-5 * x) * x) + 1.092e-6 * pressure_dbar;
}

double depthFromPressureUnesco1983(double pressure_dbar, double lat_deg) {
  const double g = gravityUnesco1983(lat_deg, pressure_dbar);
  const double p = pressure_dbar;
  if (std::isnan(p)) return p;
  return ((((-1.82e-15 * p + 2.279e-10) * p - 2.2512e-5) * p + 9.72659) * p) / g;
}

std::vector<double> depthFromPressureUnesco1983(const std::vector<double>& pressure_dbar,
                                                double lat_deg) {
  checkLatitude(lat_deg);
  std::vector<double> z(pressure_dbar.size());
  for (std::size_t i = 0; i < z.size(); ++i)
    z[i] = depthFromPressureUnesco1983(pressure_dbar[i], lat_deg);
  return z;
}

}  // namespace compasscal
