// compasscal: displacements on the WGS84 ellipsoid (GeographicLib geodesics).
#pragma once

#include "compasscal/core/conventions.h"

namespace compasscal {

/// Displacement from (lat1, lon1) to (lat2, lon2), degrees, as a complex
/// east + i north vector in metres: geodesic distance along the mean of the
/// two end azimuths (exact for the distance; the direction error is of order
/// distance/earth radius, negligible for on-station drift).
Complex geodesicDisplacement(double lat1, double lon1, double lat2, double lon2);

/// The point reached from (lat, lon) by a displacement east + i north in
/// metres (the inverse of geodesicDisplacement for short distances).
void geodesicOffset(double lat, double lon, Complex displacement_m,
                    double* lat2, double* lon2);

}  // namespace compasscal
