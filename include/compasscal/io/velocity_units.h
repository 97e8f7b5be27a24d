// compasscal: velocity units as files state them, and the magnitudes no
// ocean current or ADCP has (a mislabelled or missing units attribute, an
// undeclared fill value): the readers' plausibility check.
#pragma once

#include <string>
#include <vector>

namespace compasscal {

/// Factor that converts a velocity with this units attribute to m/s:
/// 1 for m/s ("m/s", "m s-1", "meter second-1", "meters/second", "m/sec"),
/// 0.01 for cm/s, 0.001 for mm/s (the same spellings); fallback when units
/// is empty; throws std::invalid_argument naming the units otherwise.
double velocityUnitsToMetersPerSecond(const std::string& units, double fallback);

/// Refuse a file without a single velocity: throws std::runtime_error
/// "WHAT: no valid velocity: ..." when no u(i) and v(i) are both finite
/// (every value missing or a fill value).  An SADCP file of nothing but
/// fill otherwise leaves every station "without an SADCP profile".
void requireSomeVelocity(const std::vector<double>& u, const std::vector<double>& v,
                         const std::string& what);

/// Refuse velocities whose magnitudes no ocean current or ADCP has: throws
/// std::runtime_error "WHAT: ..." when the median speed sqrt(u^2 + v^2) over
/// the finite pairs exceeds max_median_m_s, or any |u|, |v| exceeds
/// max_abs_m_s (naming the index and value: an undeclared fill value or the
/// wrong units), or (min_median_m_s > 0, at least 20 pairs) the median is
/// below min_median_m_s (m/s read as cm/s).  u and v in m/s, same length.
void checkVelocityMagnitudes(const std::vector<double>& u, const std::vector<double>& v,
                             const std::string& what, double max_median_m_s,
                             double max_abs_m_s, double min_median_m_s);

}  // namespace compasscal
