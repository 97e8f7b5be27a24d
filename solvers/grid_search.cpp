#include "compasscal/solvers/grid_search.h"

#include <algorithm>
#include <cmath>

namespace compasscal {

bool GridSettings::IsValid(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error) *error = what;
    return false;
  };
  if (!(step_deg > 0)) return fail("step_deg must be > 0");
  if (!(range_deg > 0 && range_deg <= 170)) return fail("range_deg must be in (0, 170]");
  if (range_deg / step_deg > 200)
    return fail("step_deg too small: more than 401 x 401 grid points (range_deg / step_deg > 200)");
  if (running_mean < 1) return fail("running_mean must be >= 1");
  return true;
}

ErrorGrid stationErrorGrid(const std::vector<const VirtualCast*>& casts,
                           double range_deg, double step_deg) {
  ErrorGrid g;
  g.range_deg = range_deg;
  g.step_deg = step_deg;
  g.n = static_cast<int>(std::floor(2 * range_deg / step_deg + 1e-9)) + 1;
  g.error.assign(static_cast<std::size_t>(g.n) * g.n, 0.0);
  for (int i = 0; i < g.n; ++i)
    for (int k = 0; k < g.n; ++k) {
      // one Jacobi-Anger basis per grid point, shared by the virtual casts
      const double a = g.a(i) * kDegToRad, b = g.b(k) * kDegToRad;
      int order, terms;
      sinusoidSeriesLength(a * a + b * b, &order, &terms);
      SinusoidBasis<double> basis;
      basis.build(a, b, order, terms);
      double s = 0;
      for (const VirtualCast* v : casts) {
        double re, im;
        basis.apply(v->moments.data(), kMomentOrder, v->drift, &re, &im);
        s += std::norm(Complex(re, im) - v->sadcp);
      }
      g.error[static_cast<std::size_t>(i) * g.n + k] =
          std::sqrt(s / std::max<std::size_t>(1, casts.size()));
    }
  return g;
}

void gridMinimum(const ErrorGrid& g, double* a_deg, double* b_deg, double* error) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < g.error.size(); ++i)
    if (g.error[i] < g.error[best]) best = i;
  *a_deg = g.a(static_cast<int>(best / g.n));
  *b_deg = g.b(static_cast<int>(best % g.n));
  if (error) *error = g.error[best];
}

void runningMeanMinimum(const std::vector<const ErrorGrid*>& seg, int window,
                        std::vector<double>* a_deg, std::vector<double>* b_deg) {
  const int K = static_cast<int>(seg.size());
  a_deg->assign(K, 0.0);
  b_deg->assign(K, 0.0);
  const int half = std::max(0, (window - 1) / 2);
  for (int k = 0; k < K; ++k) {
    const int lo = std::max(0, k - half), hi = std::min(K - 1, k + (window - 1 - half));
    ErrorGrid mean = *seg[k];
    std::fill(mean.error.begin(), mean.error.end(), 0.0);
    for (int m = lo; m <= hi; ++m)
      for (std::size_t i = 0; i < mean.error.size(); ++i) mean.error[i] += seg[m]->error[i];
    gridMinimum(mean, &(*a_deg)[k], &(*b_deg)[k], nullptr);
  }
}

double gridContrast(const ErrorGrid& g) {
  double a, b, e;
  gridMinimum(g, &a, &b, &e);
  const int i0 = static_cast<int>(std::lround((a + g.range_deg) / g.step_deg));
  const int k0 = static_cast<int>(std::lround((b + g.range_deg) / g.step_deg));
  double mx = e;
  for (int i = std::max(0, i0 - 2); i <= std::min(g.n - 1, i0 + 2); ++i)
    for (int k = std::max(0, k0 - 2); k <= std::min(g.n - 1, k0 + 2); ++k)
      mx = std::max(mx, g.error[static_cast<std::size_t>(i) * g.n + k]);
  return mx - e;
}

}  // namespace compasscal
