#include "compasscal/reduce/compass_pairs.h"

#include <cmath>
#include <complex>

#include "compasscal/core/conventions.h"

namespace compasscal {

namespace {

/// The up head's heading at time t by linear interpolation of its unwrapped
/// heading between the bracketing ensembles (k: search hint, advanced).
bool upHeadingAt(const LadcpCast& up, double t, double max_gap_s, std::size_t* k, double* h) {
  const std::size_t n = up.ensembles();
  while (*k + 1 < n && !(up.time[*k + 1] >= t)) ++*k;
  if (*k + 1 >= n) return false;
  const std::size_t i = *k, j = *k + 1;
  const double t0 = up.time[i], t1 = up.time[j];
  if (!(t0 <= t && t <= t1) || !(t1 - t0 <= max_gap_s) || !std::isfinite(up.heading[i]) ||
      !std::isfinite(up.heading[j]))
    return false;
  const double f = t1 > t0 ? (t - t0) / (t1 - t0) : 0.0;
  *h = wrap360(up.heading[i] + f * wrap180(up.heading[j] - up.heading[i]));
  return true;
}

}  // namespace

std::vector<CompassPairBin> compassPairBins(const LadcpCast& down, const LadcpCast& up,
                                            double max_gap_s) {
  struct Pair {
    double down, up;
  };
  std::vector<Pair> pairs;
  std::size_t k = 0;
  Complex all(0, 0);
  for (std::size_t j = 0; j < down.ensembles(); ++j) {
    const double t = down.time[j];
    double hu;
    if (!std::isfinite(t) || !std::isfinite(down.heading[j])) continue;
    if (!upHeadingAt(up, t, max_gap_s, &k, &hu)) continue;
    pairs.push_back({down.heading[j], hu});
    all += std::polar(1.0, (hu - down.heading[j]) * kDegToRad);
  }
  std::vector<CompassPairBin> out;
  if (pairs.empty()) return out;
  const double ref = std::arg(all) * kRadToDeg;
  struct Acc {
    int n = 0;
    double d = 0, dd = 0, cd = 0, sd = 0, cu = 0, su = 0;
  };
  Acc acc[36];
  for (const Pair& p : pairs) {
    const int b = std::min(35, static_cast<int>(wrap360(p.down) / 10.0));
    const double d = ref + wrap180(p.up - p.down - ref);
    Acc& a = acc[b];
    ++a.n;
    a.d += d;
    a.dd += d * d;
    a.cd += std::cos(p.down * kDegToRad);
    a.sd += std::sin(p.down * kDegToRad);
    a.cu += std::cos(p.up * kDegToRad);
    a.su += std::sin(p.up * kDegToRad);
  }
  for (int b = 0; b < 36; ++b) {
    const Acc& a = acc[b];
    if (a.n == 0) continue;
    CompassPairBin bin;
    bin.center_deg = 10.0 * b + 5.0;
    bin.pairs = a.n;
    bin.diff_deg = a.d / a.n;
    bin.diff_sd_deg = a.n > 1 ? std::sqrt(std::max(0.0, (a.dd - a.d * a.d / a.n) / (a.n - 1))) : 0.0;
    bin.cos_down = a.cd / a.n;
    bin.sin_down = a.sd / a.n;
    bin.cos_up = a.cu / a.n;
    bin.sin_up = a.su / a.n;
    out.push_back(bin);
  }
  return out;
}

}  // namespace compasscal
