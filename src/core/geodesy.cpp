#include "compasscal/core/geodesy.h"

#include <GeographicLib/Geodesic.hpp>
#include <cmath>
#include <cstdio>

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

std::string positionText(double lat_deg, double lon_deg) {
  auto part = [](double v, char plus, char minus) {
    if (!std::isfinite(v)) return std::string("nan");
    char b[32];
    std::snprintf(b, sizeof b, "%.5f %c", std::fabs(v), v < 0 ? minus : plus);
    return std::string(b);
  };
  const double lon = std::isfinite(lon_deg) ? std::remainder(lon_deg, 360.0) : lon_deg;
  return part(lat_deg, 'N', 'S') + " " + part(lon, 'E', 'W');
}

}  // namespace compasscal
