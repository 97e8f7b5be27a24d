// compasscal: displacements on the WGS84 ellipsoid (GeographicLib geodesics).
#pragma once

#include <string>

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

/// A position as a seagoing log writes it, hemispheres by letter and five
/// decimals of a degree: "27.00000 N 79.60000 W" (longitude wrapped to
/// -180..180; "nan" parts where not finite).
std::string positionText(double lat_deg, double lon_deg);

}  // namespace compasscal
