#include "compasscal/core/geodesy.h"

#include <GeographicLib/Geodesic.hpp>
#include <cmath>

namespace compasscal {

Complex geodesicDisplacement(double lat1, double lon1, double lat2,
                             double lon2) {
  const auto& g = GeographicLib::Geodesic::WGS84();
  double s12, azi1, azi2;
  g.Inverse(lat1, lon1, lat2, lon2, s12, azi1, azi2);
  if (s12 == 0) return {0, 0};
  // mean of the forward azimuths at both ends (on a circle, robust to wrap)
  const double x = std::sin(azi1 * kDegToRad) + std::sin(azi2 * kDegToRad);
  const double y = std::cos(azi1 * kDegToRad) + std::cos(azi2 * kDegToRad);
  const double az = std::atan2(x, y);
  return {s12 * std::sin(az), s12 * std::cos(az)};
}

void geodesicOffset(double lat, double lon, Complex d, double* lat2,
                    double* lon2) {
  const double s = std::abs(d);
  if (s == 0) {
    *lat2 = lat;
    *lon2 = lon;
    return;
  }
  const double az = std::atan2(d.real(), d.imag()) * kRadToDeg;
  // Direct along azimuth az reaches the end; for short distances the mean
  // azimuth of the inverse equals az to O(s/R).
  GeographicLib::Geodesic::WGS84().Direct(lat, lon, az, s, *lat2, *lon2);
}

}  // namespace compasscal
