#include "compasscal/core/navigation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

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

Navigation navigationFromSadcp(const SadcpProfiles& sadcp, double max_gap_s) {
  Navigation nav;
  nav.source = sadcp.source;
  nav.row_name = "profile";
  for (std::size_t k = 0; k < sadcp.profiles(); ++k)
    if (std::isfinite(sadcp.time[k]))
      nav.fixes.push_back({sadcp.time[k], sadcp.lat[k], sadcp.lon[k], k});
  screenNavigation(&nav, max_gap_s);
  return nav;
}

namespace {

/// Great-circle distance on the mean sphere, m (the screen's speed test:
/// cheap, and exact enough for a bound).
double sphereDistanceM(const NavFix& a, const NavFix& b) {
  constexpr double kEarthRadiusM = 6371008.8;
  const double p1 = a.lat * kDegToRad, p2 = b.lat * kDegToRad;
  const double dp = p2 - p1, dl = (b.lon - a.lon) * kDegToRad;
  const double h = std::sin(dp / 2) * std::sin(dp / 2) +
                   std::cos(p1) * std::cos(p2) * std::sin(dl / 2) * std::sin(dl / 2);
  return 2 * kEarthRadiusM * std::asin(std::min(1.0, std::sqrt(h)));
}

/// Speed implied from fix a to fix b, m/s (infinite for one time at two
/// positions); positions within kFixNoiseM count as one.
double impliedSpeedMs(const NavFix& a, const NavFix& b) {
  const double d = std::max(0.0, sphereDistanceM(a, b) - kFixNoiseM);
  const double dt = std::fabs(b.time - a.time);
  if (d == 0) return 0;
  return dt > 0 ? d / dt : INFINITY;
}

/// The first fix left out, for the message.
void noteFirst(const Navigation& nav, const NavFix& f, const std::string& why, NavScreen* s) {
  if (!s->first.empty()) return;
  s->first = isoTime(f.time) + " (" + nav.row_name + " " + std::to_string(f.row) + ": lat " +
             numberText(f.lat) + ", lon " + numberText(f.lon) + ") " + why;
}

/// The position tests: NaN, 0 N 0 E, out of range.  Keeps the others.
void screenPositions(Navigation* nav) {
  NavScreen& s = nav->screened;
  std::vector<NavFix> kept;
  kept.reserve(nav->fixes.size());
  for (const NavFix& f : nav->fixes) {
    if (!std::isfinite(f.lat) || !std::isfinite(f.lon)) {
      ++s.missing;
      noteFirst(*nav, f, "without a position (NaN or a fill value)", &s);
    } else if (f.lat == 0 && f.lon == 0) {
      ++s.zero;
      noteFirst(*nav, f, "at exactly 0 N 0 E (what a CTD logger writes without GPS)", &s);
    } else if (std::fabs(f.lat) > 90 || std::fabs(f.lon) > 360) {
      ++s.out_of_range;
      noteFirst(*nav, f, "not a position in degrees (|lat| > 90 or |lon| > 360)", &s);
    } else {
      kept.push_back(f);
    }
  }
  nav->fixes = std::move(kept);
}

/// Fixes of one time at positions more than kFixNoiseM apart: which one
/// is right is unknown, so all of them are left out.
void screenDuplicateTimes(Navigation* nav) {
  NavScreen& s = nav->screened;
  std::vector<NavFix> kept;
  const std::vector<NavFix>& f = nav->fixes;
  for (std::size_t i = 0; i < f.size();) {
    std::size_t j = i + 1;
    bool apart = false;
    for (; j < f.size() && f[j].time == f[i].time; ++j) apart |= impliedSpeedMs(f[i], f[j]) > 0;
    if (!apart) {
      kept.insert(kept.end(), f.begin() + static_cast<std::ptrdiff_t>(i),
                  f.begin() + static_cast<std::ptrdiff_t>(j));
    } else {
      s.duplicate_time += static_cast<int>(j - i);
      noteFirst(*nav, f[i], "one of " + std::to_string(j - i) + " fixes of this time at positions up to " +
                                numberText(std::round(sphereDistanceM(f[i], f[j - 1]))) +
                                " m apart", &s);
    }
    i = j;
  }
  nav->fixes = std::move(kept);
}

/// Runs of fixes joined by speeds <= max_speed_ms; a run lasting at most
/// kMaxGlitchS with fewer fixes than each neighbouring run is a glitch, left
/// out, until none is left (a longer one is a track of its own: the
/// simulator's ship jumps between stations).
/// Fixes more than max_gap_s apart are not compared (positionAt does not
/// interpolate between them): the runs either side are no neighbours.
void screenSpeeds(Navigation* nav, double max_speed_ms, double max_gap_s) {
  NavScreen& s = nav->screened;
  std::vector<NavFix>& f = nav->fixes;
  while (f.size() > 1) {
    std::vector<std::size_t> start{0};  // the runs' first fixes
    std::vector<bool> fast{false};      // the run begins at a speed above the bound
    for (std::size_t i = 1; i < f.size(); ++i) {
      const bool gap = f[i].time - f[i - 1].time > max_gap_s;
      const bool too_fast = !gap && impliedSpeedMs(f[i - 1], f[i]) > max_speed_ms;
      if (gap || too_fast) {
        start.push_back(i);
        fast.push_back(too_fast);
      }
    }
    const std::size_t runs = start.size();
    start.push_back(f.size());
    fast.push_back(false);
    auto size = [&](std::size_t r) { return start[r + 1] - start[r]; };
    std::vector<bool> drop(runs, false);
    bool any = false;
    for (std::size_t r = 0; r < runs; ++r) {
      const bool has_prev = fast[r], has_next = fast[r + 1];
      const bool brief = f[start[r + 1] - 1].time - f[start[r]].time <= kMaxGlitchS;
      drop[r] = brief && (has_prev || has_next) && (!has_prev || size(r) < size(r - 1)) &&
                (!has_next || size(r) < size(r + 1));
      any |= drop[r];
    }
    if (!any) return;  // runs of equal size: no majority to tell the glitch
    std::vector<NavFix> kept;
    for (std::size_t r = 0; r < runs; ++r) {
      const std::size_t a = start[r], b = start[r + 1];
      if (!drop[r]) {
        kept.insert(kept.end(), f.begin() + static_cast<std::ptrdiff_t>(a),
                    f.begin() + static_cast<std::ptrdiff_t>(b));
        continue;
      }
      s.too_fast += static_cast<int>(b - a);
      const NavFix& other = fast[r] ? f[a - 1] : f[b];  // across the fast boundary
      const NavFix& own = fast[r] ? f[a] : f[b - 1];
      char why[160];
      std::snprintf(why, sizeof why, "implying %.0f m/s to the fix at %s, above %.0f m/s",
                    impliedSpeedMs(other, own), isoTime(other.time).c_str(), max_speed_ms);
      noteFirst(*nav, f[a], why, &s);
    }
    f = std::move(kept);
  }
}

}  // namespace

void screenNavigation(Navigation* nav, double max_gap_s, double max_speed_ms) {
  nav->screened = NavScreen();
  nav->screened.total = nav->fixes.size();
  nav->screened.max_speed_ms = max_speed_ms;
  std::stable_sort(nav->fixes.begin(), nav->fixes.end(),
                   [](const NavFix& a, const NavFix& b) { return a.time < b.time; });
  screenPositions(nav);
  screenDuplicateTimes(nav);
  screenSpeeds(nav, max_speed_ms, max_gap_s);
}

std::string navigationScreenText(const Navigation& nav) {
  const NavScreen& s = nav.screened;
  if (s.dropped() == 0) return "";
  std::string parts;
  auto part = [&](int n, const char* what) {
    if (n > 0) parts += (parts.empty() ? "" : ", ") + std::to_string(n) + " " + what;
  };
  part(s.missing, "without a position");
  part(s.zero, "at 0 N 0 E");
  part(s.out_of_range, "out of range");
  part(s.duplicate_time, "of a duplicate time at another position");
  char fast[80];
  std::snprintf(fast, sizeof fast, "implying a ship speed above %.0f m/s", s.max_speed_ms);
  part(s.too_fast, fast);
  return nav.source + ": " + std::to_string(s.dropped()) + " of " + std::to_string(s.total) +
         " navigation fixes left out (" + parts + "; first: " + s.first + ")";
}

std::string Navigation::whyNoPosition(double t, double max_gap_s) const {
  const std::string src = source.empty() ? "the navigation" : source;
  const std::string left_out = screened.dropped() ? " (" + navigationScreenText(*this) + ")" : "";
  if (fixes.empty()) return "no navigation fixes in " + src + left_out;
  const double t0 = fixes.front().time, t1 = fixes.back().time;
  if (t < t0 - max_gap_s || t > t1 + max_gap_s)
    return isoTime(t) + " is outside the navigation of " + src + " (" + isoTime(t0) + " to " +
           isoTime(t1) + "): the files do not overlap in time (another cruise, year or clock?)" +
           left_out;
  return "no fix within reduction.navigation_max_gap_s of " + isoTime(t) + " in " + src + left_out;
}

}  // namespace compasscal
