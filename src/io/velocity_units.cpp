#include "compasscal/io/velocity_units.h"


#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "compasscal/core/printable_text.h"

namespace compasscal {

namespace {

std::string trimmedLower(const std::string& s) {
  std::string out;
  for (char c : s)
    if (!std::isspace(static_cast<unsigned char>(c)) || (!out.empty() && out.back() != ' '))
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

}  // namespace

double velocityUnitsToMetersPerSecond(const std::string& units, double fallback) {
  const std::string u = trimmedLower(units);
  if (u.empty()) return fallback;
  struct Prefix {
    const char* short_name;
    const char* long_name;
    double factor;
  };
  static const Prefix prefixes[] = {{"m", "meter", 1.0}, {"cm", "centimeter", 0.01},
                                    {"mm", "millimeter", 0.001}};
  for (const Prefix& p : prefixes) {
    const std::string s = p.short_name, l = p.long_name;
    for (const std::string& form :
         {s + "/s", s + " s-1", s + " s^-1", s + "/sec", s + "s-1", l + " second-1",
          l + "s second-1", l + "/second", l + "s/second", l + "s per second",
          l + " per second"})
      if (u == form) return p.factor;
  }
  throw std::invalid_argument("velocity units " + quotedText(units) +
                              " are not m/s, cm/s or mm/s (e.g. 'm s-1', 'cm/s')");
}

void requireSomeVelocity(const std::vector<double>& u, const std::vector<double>& v,
                         const std::string& what) {
  for (std::size_t i = 0; i < u.size() && i < v.size(); ++i)
    if (std::isfinite(u[i]) && std::isfinite(v[i])) return;
  throw std::runtime_error(what + ": no valid velocity: all " + std::to_string(u.size()) +
                           " values are missing or fill values");
}

void checkVelocityMagnitudes(const std::vector<double>& u, const std::vector<double>& v,
                             const std::string& what, double max_median_m_s,
                             double max_abs_m_s, double min_median_m_s) {
  std::vector<double> speed;
  speed.reserve(u.size());
  auto number = [](double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", x);
    return std::string(b);
  };
  std::size_t worst = 0;
  double worst_abs = -1;
  for (std::size_t i = 0; i < u.size() && i < v.size(); ++i) {
    // each component on its own for the bound (a value whose partner is
    // missing is still a value the fits would use); both for the speed
    const bool fu = std::isfinite(u[i]), fv = std::isfinite(v[i]);
    if (!fu && !fv) continue;
    const double big = std::max(fu ? std::fabs(u[i]) : 0.0, fv ? std::fabs(v[i]) : 0.0);
    if (big > worst_abs) {
      worst_abs = big;
      worst = i;
    }
    if (fu && fv) speed.push_back(std::hypot(u[i], v[i]));
  }
  auto value = [&](std::size_t i) {
    const double a = std::isfinite(u[i]) ? u[i] : 0.0, b = std::isfinite(v[i]) ? v[i] : 0.0;
    return std::fabs(a) >= std::fabs(b) ? a : b;
  };
  double median = 0;
  if (!speed.empty()) {
    auto mid = speed.begin() + static_cast<std::ptrdiff_t>(speed.size() / 2);
    std::nth_element(speed.begin(), mid, speed.end());
    median = *mid;
    if (median > max_median_m_s)
      throw std::runtime_error(what + ": median speed " + number(median) + " m/s is above " +
                               number(max_median_m_s) +
                               " m/s, more than any ocean current (cm/s labelled as m/s?)");
  }
  if (worst_abs > max_abs_m_s)
    throw std::runtime_error(what + ": velocity " + number(value(worst)) + " m/s at value " +
                             std::to_string(worst) + " is beyond " + number(max_abs_m_s) +
                             " m/s (an undeclared fill value, or the wrong units attribute?)");
  if (min_median_m_s > 0 && speed.size() >= 20 && median < min_median_m_s)
    throw std::runtime_error(what + ": median speed " + number(median) + " m/s is below " +
                             number(min_median_m_s) +
                             " m/s, less than any ocean current (m/s read as cm/s?)");
}

}  // namespace compasscal
