#include "compasscal/core/navigation.h"

#include <algorithm>
#include <cmath>

#include "compasscal/core/conventions.h"
#include "compasscal/core/sadcp_profiles.h"

namespace compasscal {

bool Navigation::positionAt(double t, double max_gap_s, double* lat,
                            double* lon) const {
  if (fixes.empty()) return false;
  auto it = std::lower_bound(fixes.begin(), fixes.end(), t,
                             [](const NavFix& f, double x) { return f.time < x; });
  if (it == fixes.end()) {
    const NavFix& f = fixes.back();
    if (t - f.time > max_gap_s) return false;
    *lat = f.lat;
    *lon = f.lon;
    return true;
  }
  if (it == fixes.begin() || it->time == t) {
    if (std::fabs(it->time - t) > max_gap_s) return false;
    *lat = it->lat;
    *lon = it->lon;
    return true;
  }
  const NavFix& b = *it;
  const NavFix& a = *(it - 1);
  if (b.time - a.time > max_gap_s) return false;
  const double f = (t - a.time) / (b.time - a.time);
  double dlon = b.lon - a.lon;
  if (dlon > 180) dlon -= 360;
  if (dlon < -180) dlon += 360;
  *lat = a.lat + f * (b.lat - a.lat);
  double lo = a.lon + f * dlon;
  if (lo >= 180) lo -= 360;
  if (lo < -180) lo += 360;
  *lon = lo;
  return true;
}

Navigation navigationFromSadcp(const SadcpProfiles& sadcp) {
  Navigation nav;
  nav.source = sadcp.source;
  for (std::size_t k = 0; k < sadcp.profiles(); ++k) {
    if (std::isfinite(sadcp.time[k]) && std::isfinite(sadcp.lat[k]) &&
        std::isfinite(sadcp.lon[k]))
      nav.fixes.push_back({sadcp.time[k], sadcp.lat[k], sadcp.lon[k]});
  }
  std::sort(nav.fixes.begin(), nav.fixes.end(),
            [](const NavFix& a, const NavFix& b) { return a.time < b.time; });
  return nav;
}

std::string Navigation::whyNoPosition(double t, double max_gap_s) const {
  const std::string src = source.empty() ? "the navigation" : source;
  if (fixes.empty()) return "no navigation fixes in " + src;
  const double t0 = fixes.front().time, t1 = fixes.back().time;
  if (t < t0 - max_gap_s || t > t1 + max_gap_s)
    return isoTime(t) + " is outside the navigation of " + src + " (" + isoTime(t0) + " to " +
           isoTime(t1) + "): the files do not overlap in time (another cruise, year or clock?)";
  return "no fix within reduction.navigation_max_gap_s of " + isoTime(t) + " in " + src;
}

}  // namespace compasscal
