#include "compasscal/reduce/time_alignment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "compasscal/core/conventions.h"
#include "compasscal/core/ladcp_cast.h"

namespace compasscal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void checkIncreasing(const std::vector<double>& t, const char* what) {
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]))
      throw std::invalid_argument(std::string(what) + ": time[" + std::to_string(i) +
                                  "] is not finite");
    if (i > 0 && !(t[i] > t[i - 1]))
      throw std::invalid_argument(std::string(what) + ": time not strictly increasing at index " +
                                  std::to_string(i));
  }
}

// Linear interpolation of y(t) at x; NaN outside [t.front(), t.back()], when a
// bracketing value is NaN, or when the bracket is wider than max_gap.
double interpolate(const std::vector<double>& t, const std::vector<double>& y, double x,
                   double max_gap) {
  if (t.empty() || !(x >= t.front()) || !(x <= t.back())) return kNaN;
  auto it = std::lower_bound(t.begin(), t.end(), x);
  std::size_t b = static_cast<std::size_t>(it - t.begin());
  if (t[b] == x) return y[b];
  const std::size_t a = b - 1;
  if (t[b] - t[a] > max_gap) return kNaN;
  const double f = (x - t[a]) / (t[b] - t[a]);
  return y[a] + f * (y[b] - y[a]);  // NaN propagates
}

constexpr std::size_t kNoBracket = static_cast<std::size_t>(-1);

// The same at x, for x that never decreases between calls with one *at
// (kNoBracket at first): the bracket search continues from the previous
// call's, so that a sweep over increasing x costs O(1) a step.
double interpolateForward(const std::vector<double>& t, const std::vector<double>& y, double x,
                          double max_gap, std::size_t* at) {
  if (t.empty() || !(x >= t.front()) || !(x <= t.back())) return kNaN;
  std::size_t b = *at;
  if (b == kNoBracket) b = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), x) - t.begin());
  while (t[b] < x) ++b;  // ends at the first t[b] >= x, as lower_bound would
  *at = b;
  if (t[b] == x) return y[b];
  const std::size_t a = b - 1;
  if (t[b] - t[a] > max_gap) return kNaN;
  const double f = (x - t[a]) / (t[b] - t[a]);
  return y[a] + f * (y[b] - y[a]);  // NaN propagates
}


/// The sums behind one lag's Pearson correlation of LADCP w (a) and CTD
/// w (b).
struct LagSums {
  double n = 0, sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  void add(double a, double b) {
    n += 1;
    sa += a;
    sb += b;
    saa += a * a;
    sbb += b * b;
    sab += a * b;
  }
  /// r in [-1, 1]; NaN with fewer than min_pairs pairs or no variance.
  double correlation(std::size_t min_pairs) const {
    if (n < static_cast<double>(min_pairs)) return kNaN;
    const double va = saa - sa * sa / n, vb = sbb - sb * sb / n, cab = sab - sa * sb / n;
    return va > 0 && vb > 0 ? cab / std::sqrt(va * vb) : kNaN;
  }
  /// The RMS about its mean of b over that of a (NaN without variance).
  double rmsRatio() const {
    const double va = saa - sa * sa / n, vb = sbb - sb * sb / n;
    return va > 0 && vb >= 0 ? std::sqrt(vb / va) : kNaN;
  }
};

/// "no lag in +-X s gives N overlapping <what>": the start of both
/// estimators' no-lag errors.
std::string noLagText(const LagSearchOptions& options, const char* what) {
  return "no lag in +-" + numberText(options.max_lag_s) + " s gives " +
         std::to_string(options.min_overlap) + " overlapping " + what;
}

/// Why no lag has min_overlap pairs: too few LADCP ensembles with a usable
/// vertical velocity (every velocity bad, every ensemble tilted: the
/// LADCP's data, not its clock), or records that do not overlap.
std::string noLagReason(const std::vector<double>& ladcp_time, const std::vector<double>& ladcp_w,
                        const std::vector<double>& ctd_time, const LagSearchOptions& options) {
  std::size_t usable = 0;
  double t0 = INFINITY, t1 = -INFINITY;
  for (std::size_t j = 0; j < ladcp_time.size(); ++j) {
    if (!std::isfinite(ladcp_time[j])) continue;
    t0 = std::min(t0, ladcp_time[j]);
    t1 = std::max(t1, ladcp_time[j]);
    if (std::isfinite(ladcp_w[j])) ++usable;
  }
  const std::string usable_text = std::to_string(usable) + " of " +
                                  std::to_string(ladcp_time.size()) +
                                  " LADCP ensembles have a usable vertical velocity";
  const bool overlap = t0 <= ctd_time.back() + options.max_lag_s &&
                       t1 >= ctd_time.front() - options.max_lag_s;
  if (usable < options.min_overlap)
    return "only " + usable_text + " (a lag needs " + std::to_string(options.min_overlap) + ")" +
           (overlap ? ": the cause is the LADCP's velocities, not the clocks (the records overlap)"
                    : ", and the records do not overlap");
  return noLagText(options, "LADCP/CTD values") + " (" + usable_text +
         (overlap ? "; the records overlap, so the CTD's depth rate is missing there (gaps, "
                    "bad scans) or neither series varies)"
                  : "; the records do not overlap within the search: do the clocks?)");
}

}  // namespace

double medianInterval(const std::vector<double>& t) {
  std::vector<double> d;
  d.reserve(t.size());
  for (std::size_t i = 1; i < t.size(); ++i) d.push_back(t[i] - t[i - 1]);
  if (d.empty()) return kNaN;
  std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

/// Scans the spike screen's median takes from a window (removeDepthSpikes).
constexpr std::size_t kSpikeMedianPoints = 21;

std::size_t removeDepthSpikes(const std::vector<double>& time, std::vector<double>* depth,
                              double window_s, double max_speed_m_s, double min_jump_m) {
  std::vector<double>& z = *depth;
  if (time.size() != z.size())
    throw std::invalid_argument("removeDepthSpikes: time and depth differ in size");
  if (!(window_s > 0) || !std::isfinite(window_s))
    throw std::invalid_argument("removeDepthSpikes: window_s must be > 0");
  checkIncreasing(time, "removeDepthSpikes");
  const double half = 0.5 * window_s;
  const double limit = std::max(min_jump_m, max_speed_m_s * half);
  const std::size_t n = time.size();
  std::vector<bool> spike(n, false);
  std::vector<double> w;
  std::size_t lo = 0, hi = 0;
  for (std::size_t i = 0; i < n; ++i) {
    while (hi < n && time[hi] - time[i] <= half) ++hi;
    while (time[i] - time[lo] > half) ++lo;
    if (!std::isfinite(z[i])) continue;
    // the median of at most ~21 of the window's scans (every stride-th): as
    // robust against a spike of a few scans, and cheap at 24 Hz
    const std::size_t stride = std::max<std::size_t>(1, (hi - lo) / kSpikeMedianPoints);
    w.clear();
    for (std::size_t k = lo; k < hi; k += stride)
      if (std::isfinite(z[k])) w.push_back(z[k]);
    if (w.size() < 3) continue;
    auto mid = w.begin() + static_cast<std::ptrdiff_t>(w.size() / 2);
    std::nth_element(w.begin(), mid, w.end());
    spike[i] = std::fabs(z[i] - *mid) > limit;
  }
  std::size_t removed = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (spike[i]) {
      z[i] = kNaN;
      ++removed;
    }
  return removed;
}

std::vector<double> ctdDescentRate(const std::vector<double>& time,
                                   const std::vector<double>& depth,
                                   double smooth_window_s) {
  if (time.size() != depth.size())
    throw std::invalid_argument("ctdDescentRate: time and depth differ in size");
  if (!(smooth_window_s > 0) || !std::isfinite(smooth_window_s))
    throw std::invalid_argument("ctdDescentRate: smooth_window_s must be > 0");
  checkIncreasing(time, "ctdDescentRate");
  const std::size_t n = time.size();
  std::vector<double> rate(n, kNaN);
  const double half = 0.5 * smooth_window_s;
  // Window [lo, hi) found with two pointers; the slope is computed directly
  // about the window's mean time (no running sums, so no drift over long
  // records).
  std::size_t lo = 0, hi = 0;
  for (std::size_t i = 0; i < n; ++i) {
    while (hi < n && time[hi] - time[i] <= half) ++hi;
    while (time[i] - time[lo] > half) ++lo;
    double m = 0, mt = 0, mz = 0;
    for (std::size_t k = lo; k < hi; ++k) {
      if (!std::isfinite(depth[k])) continue;
      m += 1;
      mt += time[k] - time[i];
      mz += depth[k];
    }
    if (m < 3) continue;
    mt /= m;
    mz /= m;
    double var = 0, cov = 0;
    for (std::size_t k = lo; k < hi; ++k) {
      if (!std::isfinite(depth[k])) continue;
      const double dt = time[k] - time[i] - mt;
      var += dt * dt;
      cov += dt * (depth[k] - mz);
    }
    if (var > 0) rate[i] = cov / var;
  }
  return rate;
}

std::vector<double> ladcpDescentRate(const LadcpCast& cast) {
  const std::size_t ne = cast.ensembles(), nb = cast.bins();
  if (cast.w.size() != ne * nb)
    throw std::invalid_argument("ladcpDescentRate: " + cast.source + ": w has " +
                                std::to_string(cast.w.size()) + " values, expected ensembles x bins = " +
                                std::to_string(ne * nb));
  std::vector<double> out(ne, kNaN), good;
  good.reserve(nb);
  for (std::size_t j = 0; j < ne; ++j) {
    good.clear();
    for (std::size_t b = 0; b < nb; ++b) {
      const double w = cast.w[j * nb + b];
      if (std::isfinite(w)) good.push_back(w);
    }
    if (good.empty()) continue;
    const std::size_t m = good.size() / 2;
    std::nth_element(good.begin(), good.begin() + static_cast<long>(m), good.end());
    double med = good[m];
    if (good.size() % 2 == 0) {
      const double lower = *std::max_element(good.begin(), good.begin() + static_cast<long>(m));
      med = 0.5 * (med + lower);
    }
    out[j] = med;
  }
  return out;
}

namespace {

/// The lag search of both estimators: the Pearson correlation of a_w (at
/// a_time) with b_w interpolated (brackets at most gap_s wide) at a_time +
/// lag, for lags -nhalf..nhalf steps of step_s; the best grid lag refined
/// by a parabola; the lags centred on center_s (s).  Where no lag has
/// min_overlap pairs, lag_s is NaN (each estimator says why).
LagEstimate searchLag(const std::vector<double>& a_time, const std::vector<double>& a_w,
                      const std::vector<double>& b_time, const std::vector<double>& b_w,
                      double step, double gap, long nhalf, const LagSearchOptions& options,
                      double center_s = 0.0) {
  // the sums of every lag, ensemble by ensemble: each ensemble sweeps the
  // lags upwards with one bracket search (its CTD neighbours stay in
  // cache), and each lag's sums still add the ensembles in their order
  const std::size_t nlag = static_cast<std::size_t>(2 * nhalf + 1);
  std::vector<LagSums> sums(nlag);
  for (std::size_t j = 0; j < a_time.size(); ++j) {
    const double a = a_w[j];
    if (!std::isfinite(a) || !std::isfinite(a_time[j])) continue;
    std::size_t at = kNoBracket;
    for (std::size_t i = 0; i < nlag; ++i) {
      const double lag = center_s + static_cast<double>(static_cast<long>(i) - nhalf) * step;
      const double b = interpolateForward(b_time, b_w, a_time[j] + lag, gap, &at);
      if (std::isfinite(b)) sums[i].add(a, b);
    }
  }
  LagEstimate est;
  long best = -1;
  double best_r = -2.0;
  for (std::size_t i = 0; i < nlag; ++i) {
    const double lag = center_s + static_cast<double>(static_cast<long>(i) - nhalf) * step;
    const double r = sums[i].correlation(std::max<std::size_t>(options.min_overlap, 3));
    est.lags.push_back(lag);
    est.correlations.push_back(r);
    if (std::isfinite(r) && r > best_r) {
      best_r = r;
      best = static_cast<long>(i);
      est.overlap = static_cast<std::size_t>(sums[i].n);
    }
  }
  if (best < 0) {  // no lag with min_overlap pairs: the caller says why
    est.lag_s = est.grid_lag_s = kNaN;
    return est;
  }
  const std::size_t ib = static_cast<std::size_t>(best);
  est.rate_ratio = sums[ib].rmsRatio();
  est.grid_lag_s = est.lags[ib];
  est.correlation = best_r;
  est.lag_s = est.grid_lag_s;
  est.at_edge = (ib == 0 || ib + 1 == est.lags.size());
  if (!est.at_edge) {
    const double cm = est.correlations[ib - 1], c0 = best_r, cp = est.correlations[ib + 1];
    const double curv = cm - 2.0 * c0 + cp;
    if (std::isfinite(cm) && std::isfinite(cp) && curv < 0) {
      const double delta = std::clamp(0.5 * (cm - cp) / curv, -0.5, 0.5);
      est.lag_s = est.grid_lag_s + delta * step;
    }
  }
  return est;
}

/// The lags -nhalf..nhalf steps of step (s, > 0) cover +-max_lag_s.
long halfLags(double max_lag_s, double step, const char* who) {
  if (!(step > 0) || !std::isfinite(step))
    throw std::invalid_argument(std::string(who) + ": lag step must be > 0");
  const long nhalf = static_cast<long>(std::floor(max_lag_s / step + 1e-9));
  if (nhalf > 100000) throw std::invalid_argument(std::string(who) + ": more than 200001 lags to search");
  return nhalf;
}

}  // namespace

LagEstimate estimateLadcpCtdLag(const std::vector<double>& ladcp_time,
                                const std::vector<double>& ladcp_w,
                                const std::vector<double>& ctd_time,
                                const std::vector<double>& ctd_depth,
                                const LagSearchOptions& options) {
  if (ladcp_time.size() != ladcp_w.size())
    throw std::invalid_argument("estimateLadcpCtdLag: LADCP time and w differ in size");
  if (!(options.max_lag_s > 0) || !std::isfinite(options.max_lag_s))
    throw std::invalid_argument("estimateLadcpCtdLag: max_lag_s must be > 0");
  if (ctd_time.size() < 3) throw std::invalid_argument("estimateLadcpCtdLag: fewer than 3 CTD scans");
  const std::vector<double> ctd_w = ctdDescentRate(ctd_time, ctd_depth, options.smooth_window_s);
  double step = options.step_s;
  if (step == 0.0) step = medianInterval(ctd_time);
  const long nhalf = halfLags(options.max_lag_s, step, "estimateLadcpCtdLag");
  const double gap = 3.0 * step + options.smooth_window_s;
  LagEstimate est = searchLag(ladcp_time, ladcp_w, ctd_time, ctd_w, step, gap, nhalf, options);
  if (!std::isfinite(est.lag_s)) throw std::runtime_error(noLagReason(ladcp_time, ladcp_w, ctd_time, options));
  return est;
}

LagEstimate estimateHeadLag(const std::vector<double>& main_time,
                            const std::vector<double>& main_w,
                            const std::vector<double>& other_time,
                            const std::vector<double>& other_w,
                            const LagSearchOptions& options) {
  if (main_time.size() != main_w.size() || other_time.size() != other_w.size())
    throw std::invalid_argument("estimateHeadLag: a head's time and w differ in size");
  if (!(options.max_lag_s > 0) || !std::isfinite(options.max_lag_s))
    throw std::invalid_argument("estimateHeadLag: max_lag_s must be > 0");
  if (main_time.size() < 3) throw std::invalid_argument("estimateHeadLag: fewer than 3 ensembles");
  checkIncreasing(main_time, "estimateHeadLag: main head");
  double step = options.step_s;
  if (step == 0.0) step = medianInterval(main_time);
  const long nhalf = halfLags(options.max_lag_s, step, "estimateHeadLag");
  // the main head's w as it is (a bracket up to 3 ensembles wide): both
  // heads' w carry the heave's seconds, which smoothing would blur
  LagEstimate coarse =
      searchLag(other_time, other_w, main_time, main_w, step, 3.0 * step, nhalf, options);
  if (!std::isfinite(coarse.lag_s))
    throw std::runtime_error(noLagText(options, "ensemble pairs of the two heads' values") +
                             " (do the clocks overlap at all?)");
  if (coarse.at_edge) return coarse;
  // then a twentieth of the step over a step either side of it: the
  // parabola through three coarse lags is off by a tenth of a step where
  // the lag falls between them, and the package turns degrees a second
  LagEstimate fine = searchLag(other_time, other_w, main_time, main_w, step / 20.0, 3.0 * step, 20,
                               options, coarse.lag_s);
  if (!std::isfinite(fine.lag_s)) return coarse;  // (none finer with enough pairs)
  fine.at_edge = false;
  return fine;
}

std::vector<double> packageDepthAtEnsembles(const std::vector<double>& ladcp_time,
                                            const std::vector<double>& ctd_time,
                                            const std::vector<double>& ctd_depth,
                                            double lag_s, double max_gap_s) {
  if (ctd_time.size() != ctd_depth.size())
    throw std::invalid_argument("packageDepthAtEnsembles: CTD time and depth differ in size");
  if (!std::isfinite(lag_s)) throw std::invalid_argument("packageDepthAtEnsembles: lag is not finite");
  checkIncreasing(ctd_time, "packageDepthAtEnsembles");
  std::vector<double> z(ladcp_time.size(), kNaN);
  for (std::size_t j = 0; j < z.size(); ++j)
    if (std::isfinite(ladcp_time[j]))
      z[j] = interpolate(ctd_time, ctd_depth, ladcp_time[j] + lag_s, max_gap_s);
  return z;
}

}  // namespace compasscal
