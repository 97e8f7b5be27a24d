// compasscal: sea pressure -> depth.
//
// The formula is the one of Fofonoff & Millard (1983), "Algorithms for
// computation of fundamental properties of seawater", UNESCO Technical Papers
// in Marine Science 44, section "Depth" (after Saunders & Fofonoff 1976: a
// standard ocean of 0 degC and 35 PSU, the international gravity formula in
// latitude, and a 1.092e-6 * p term for the increase of gravity with depth):
//
//     g(phi, p) = 9.780318 (1 + (5.2788e-3 + 2.36e-5 x) x) + 1.092e-6 p,
//                 x = sin^2(phi)
//     z = (((-1.82e-15 p + 2.279e-10) p - 2.2512e-5) p + 9.72659) p / g
//
// with p the sea pressure in dbar (absolute pressure minus 10.1325 dbar) and
// z in metres.  It is what Sea-Bird's software writes as "depSM" (depth, salt
// water).  Check value (UNESCO 44): p = 10000 dbar at 30 deg latitude ->
// z = 9712.653 m.  A real ocean differs from the standard one; the resulting
// depth error grows with depth but stays far below an LADCP bin (metres) at
// cast depths.
#pragma once

#include <vector>

namespace compasscal {

/// Depth (m, positive down) of sea pressure p (dbar, >= 0 at the surface;
/// small negative values from sensor offsets give small negative depths) at
/// latitude lat_deg (degrees, [-90, 90]), by the UNESCO 1983 (Fofonoff &
/// Millard) formula.  The formula is fitted for 0..10000 dbar.
/// NaN pressure gives NaN.  Throws std::invalid_argument when lat_deg is not
/// finite or outside [-90, 90].
double depthFromPressureUnesco1983(double pressure_dbar, double lat_deg);

/// The same for a series of pressures (dbar) at one latitude (degrees).
std::vector<double> depthFromPressureUnesco1983(const std::vector<double>& pressure_dbar,
                                                double lat_deg);

/// Gravity (m/s^2) of the UNESCO 1983 depth formula at latitude lat_deg
/// (degrees, [-90, 90]) and sea pressure p (dbar), including the
/// 1.092e-6 * p term that stands for the mean vertical gradient of gravity.
double gravityUnesco1983(double lat_deg, double pressure_dbar);

}  // namespace compasscal
