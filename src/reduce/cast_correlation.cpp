// The casts' correlation: estimated from the misfits, and the casts
// decorrelated for the fits (docs/design.md §3).
#include "compasscal/reduce/cast_correlation.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace compasscal {

const std::vector<EnumName<CastCorrelationMode>>& enumNames(CastCorrelationMode) {
  static const std::vector<EnumName<CastCorrelationMode>> names = {
      {CastCorrelationMode::kEstimate, "estimate"}, {CastCorrelationMode::kNone, "none"}};
  return names;
}

double CastCorrelation::correlation(CastWindow v, CastWindow w) const {
  const int i = static_cast<int>(v), j = static_cast<int>(w);
  return shape[i][j] / std::sqrt(shape[i][i] * shape[j][j]);
}

double CastCorrelation::relativeVariance(CastWindow v) const {
  const int i = static_cast<int>(v);
  return shape[i][i];
}

namespace {

/// One real component of a station's casts' misfits, the casts it has.
struct ComponentRow {
  double x[3] = {0, 0, 0};
  bool present[3] = {false, false, false};
  double weight = 1;
  bool counts = true;  ///< the station's first row (its second: false)
};

bool usable(const CastMisfitSample& s, int v) {
  return s.present[v] && std::isfinite(s.misfit[v].real()) && std::isfinite(s.misfit[v].imag());
}

/// The samples as rows of the component they name (along their direction;
/// both components without one), each weighted so that an outlier's pull
/// is bounded: 1, or 9 x the median mean-square row over the row's own.
std::vector<ComponentRow> componentRows(const std::vector<CastMisfitSample>& samples) {
  std::vector<ComponentRow> rows;
  for (const CastMisfitSample& s : samples) {
    const bool both = s.direction == Complex(0, 0);
    const Complex turn = both ? Complex(1, 0) : std::conj(s.direction);
    ComponentRow re, im;
    for (int v = 0; v < 3; ++v) {
      if (!usable(s, v)) continue;
      const Complex e = s.misfit[v] * turn;
      re.x[v] = e.real();
      im.x[v] = e.imag();
      re.present[v] = im.present[v] = true;
    }
    rows.push_back(re);
    im.counts = false;
    if (both) rows.push_back(im);
  }
  std::vector<double> ms;
  for (const ComponentRow& r : rows) {
    double sum = 0;
    int n = 0;
    for (int v = 0; v < 3; ++v)
      if (r.present[v]) sum += r.x[v] * r.x[v], ++n;
    ms.push_back(n > 0 ? sum / n : 0.0);
  }
  std::vector<double> sorted = ms;
  if (sorted.empty()) return rows;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  for (std::size_t k = 0; k < rows.size(); ++k)
    if (ms[k] > 9 * median && ms[k] > 0) rows[k].weight = 9 * median / ms[k];
  return rows;
}

/// Each cast's rows about their weighted mean.
void centre(std::vector<ComponentRow>* rows) {
  for (int v = 0; v < 3; ++v) {
    double sum = 0, wsum = 0;
    for (const ComponentRow& r : *rows)
      if (r.present[v]) sum += r.weight * r.x[v], wsum += r.weight;
    if (wsum > 0)
      for (ComponentRow& r : *rows)
        if (r.present[v]) r.x[v] -= sum / wsum;
  }
}

/// Shrinks the off-diagonal of the block of the used casts towards 0 until
/// it is positive definite.
void makePositiveDefinite(const std::array<bool, 3>& used, CastCorrelation* c) {
  for (int pass = 0; pass < 40; ++pass) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
    for (int v = 0; v < 3; ++v)
      for (int w = 0; w < 3; ++w)
        if (used[v] && used[w]) A(v, w) = c->shape[v][w];
    if (A.llt().info() == Eigen::Success && A.ldlt().rcond() > 1e-6) return;
    for (int v = 0; v < 3; ++v)
      for (int w = 0; w < 3; ++w)
        if (v != w) c->shape[v][w] *= 0.9;
  }
}

}  // namespace

CastCorrelation estimateCastCorrelation(const std::vector<CastMisfitSample>& samples) {
  CastCorrelation c;
  std::vector<ComponentRow> rows = componentRows(samples);
  centre(&rows);
  double sum[3][3] = {}, wsum[3][3] = {};
  int count[3][3] = {};
  for (const ComponentRow& r : rows)
    for (int v = 0; v < 3; ++v)
      for (int w = v; w < 3; ++w)
        if (r.present[v] && r.present[w]) {
          sum[v][w] += r.weight * r.x[v] * r.x[w];
          wsum[v][w] += r.weight;
          count[v][w] += r.counts;
        }
  std::array<bool, 3> used{};
  int casts = 0;
  for (int v = 0; v < 3; ++v) casts += used[v] = count[v][v] > 0;
  if (casts < 2) {
    c.note = "one virtual cast: nothing to decorrelate";
    return c;
  }
  const int pair_of[3][3] = {{-1, 0, 1}, {0, -1, 2}, {1, 2, -1}};
  for (int v = 0; v < 3; ++v)
    for (int w = v + 1; w < 3; ++w)
      if (used[v] && used[w]) {
        c.stations[pair_of[v][w]] = count[v][w];
        if (count[v][w] < kCastCorrelationMinStations) {
          c.note = std::string("the ") + windowName(CastWindow(v)) + " and " +
                   windowName(CastWindow(w)) + " casts' correlation not estimated: " +
                   std::to_string(count[v][w]) + " stations have both (at least " +
                   std::to_string(kCastCorrelationMinStations) +
                   " needed); the casts are treated as independent and the ellipses may be too small";
          c.warn = true;
          return c;
        }
      }
  double var[3] = {1, 1, 1}, mean_var = 0;
  for (int v = 0; v < 3; ++v)
    if (used[v]) mean_var += (var[v] = sum[v][v] / wsum[v][v]) / casts;
  if (!(mean_var > 0)) {
    c.note = "every misfit is zero: nothing to decorrelate";
    return c;
  }
  for (int v = 0; v < 3; ++v)
    if (used[v]) c.shape[v][v] = var[v] / mean_var;
  for (int v = 0; v < 3; ++v) {
    if (!used[v]) continue;
    for (int w = v + 1; w < 3; ++w) {
      if (!used[w]) continue;
      double rho = (sum[v][w] / wsum[v][w]) / std::sqrt(var[v] * var[w]);
      rho = std::clamp(rho, -kCastCorrelationMaxAbs, kCastCorrelationMaxAbs);
      c.shape[v][w] = c.shape[w][v] = rho * std::sqrt(c.shape[v][v] * c.shape[w][w]);
    }
  }
  makePositiveDefinite(used, &c);
  c.estimated = true;
  return c;
}

namespace {

bool isIdentity(const CastCorrelation& c) {
  for (int v = 0; v < 3; ++v)
    for (int w = 0; w < 3; ++w)
      if (c.shape[v][w] != (v == w ? 1.0 : 0.0)) return false;
  return true;
}

/// Appends the contributors of one head (0: primary, 1: second) of cast x,
/// their weights times k.
void appendContributors(const VirtualCast& x, int head, double k, VirtualCast* out) {
  const std::size_t n = x.weight.size();
  const std::size_t first_second = n - std::min(x.second_count, n);
  const std::size_t from = head == 0 ? 0 : first_second, to = head == 0 ? first_second : n;
  for (std::size_t j = from; j < to; ++j) {
    out->heading_deg.push_back(x.heading_deg[j]);
    out->weight.push_back(k * x.weight[j]);
  }
  if (head == 1) out->second_count += to - from;
}

}  // namespace

std::vector<VirtualCast> decorrelateCasts(const std::vector<const VirtualCast*>& casts,
                                          const CastCorrelation& correlation) {
  std::vector<VirtualCast> out;
  if (isIdentity(correlation)) {
    for (const VirtualCast* c : casts) out.push_back(*c);
    return out;
  }
  const int n = static_cast<int>(casts.size());
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      A(i, j) = correlation.shape[static_cast<int>(casts[i]->window)][static_cast<int>(casts[j]->window)];
  const Eigen::MatrixXd L = A.llt().matrixL();
  const Eigen::MatrixXd T = L.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(n, n));
  for (int i = 0; i < n; ++i) {
    const VirtualCast& own = *casts[i];
    VirtualCast d;
    d.window = own.window;
    d.t_start = own.t_start;
    d.t_end = own.t_end;
    d.sadcp_sigma = own.sadcp_sigma;
    d.sadcp_profiles = own.sadcp_profiles;
    d.moments.assign(own.moments.size(), Complex(0, 0));
    std::vector<double> k(n, 0.0);
    for (int j = 0; j <= i; ++j) k[j] = T(i, j) * own.sadcp_sigma / casts[j]->sadcp_sigma;
    for (int head = 0; head < 2; ++head)
      for (int j = 0; j <= i; ++j)
        if (k[j] != 0) appendContributors(*casts[j], head, k[j], &d);
    for (int j = 0; j <= i; ++j) {
      if (k[j] == 0) continue;
      d.drift += k[j] * casts[j]->drift;
      d.sadcp += k[j] * casts[j]->sadcp;
      for (std::size_t m = 0; m < d.moments.size() && m < casts[j]->moments.size(); ++m)
        d.moments[m] += k[j] * casts[j]->moments[m];
    }
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace compasscal
