#include "compasscal/solvers/model_comparison.h"

#include <algorithm>
#include <cmath>

namespace compasscal {

namespace {

/// Huber's rho of one virtual cast's misfit |r|^2 (r in sigma units), as
/// the fits' robust loss: r^2 inside the scale k, 2 k |r| - k^2 outside.
double castScore(const VirtualCast& c, const HeadingModel& model, double loss_scale_ms) {
  const Complex v = c.evaluate(model);
  const double e2 = std::norm(v - c.sadcp) / (c.sadcp_sigma * c.sadcp_sigma);
  if (!std::isfinite(e2)) return INFINITY;
  const double k = loss_scale_ms / c.sadcp_sigma;
  return e2 <= k * k ? e2 : 2 * k * std::sqrt(e2) - k * k;
}

/// The held-out station's parameters: linear in time between its nearest
/// fitted neighbours in the segment (nearest at an end).
bool interpolate(const std::vector<JointStation>& st, const std::vector<int>& fitted_index,
                 const std::vector<std::vector<double>>& params, std::size_t k,
                 std::vector<double>* out) {
  int before = -1, after = -1;
  for (int j = static_cast<int>(k) - 1; j >= 0 && st[j].segment == st[k].segment; --j)
    if (fitted_index[j] >= 0) {
      before = j;
      break;
    }
  for (std::size_t j = k + 1; j < st.size() && st[j].segment == st[k].segment; ++j)
    if (fitted_index[j] >= 0) {
      after = static_cast<int>(j);
      break;
    }
  if (before < 0 && after < 0) return false;
  if (before < 0 || after < 0) {
    *out = params[fitted_index[before >= 0 ? before : after]];
    return true;
  }
  const auto& p0 = params[fitted_index[before]];
  const auto& p1 = params[fitted_index[after]];
  const double t0 = st[before].time_days, t1 = st[after].time_days;
  const double w = t1 > t0 ? (st[k].time_days - t0) / (t1 - t0) : 0.5;
  out->resize(p0.size());
  for (std::size_t i = 0; i < p0.size(); ++i) (*out)[i] = p0[i] + w * (p1[i] - p0[i]);
  return true;
}

}  // namespace

std::vector<SegmentComparison> compareModels(const std::vector<JointStation>& st, int segments,
                                             const std::vector<ModelCandidate>& candidates,
                                             const ComparisonSettings& s) {
  const std::size_t n = st.size(), nc = candidates.size();
  const int K = std::max(2, s.folds);
  // fold of each station: its position within its segment, mod K
  std::vector<int> fold(n, 0), position(segments, 0);
  for (std::size_t k = 0; k < n; ++k)
    if (st[k].segment >= 0 && st[k].segment < segments) fold[k] = position[st[k].segment]++ % K;
  // per candidate and station: the held-out score (NaN: not scored)
  std::vector<std::vector<double>> score(nc, std::vector<double>(n, NAN));
  std::vector<std::string> note(nc);
  std::vector<bool> ok(nc, true);
  for (std::size_t c = 0; c < nc; ++c) {
    for (int f = 0; f < K && ok[c]; ++f) {
      std::vector<JointStation> train;
      std::vector<int> fitted_index(n, -1);
      bool any_held = false;
      for (std::size_t k = 0; k < n; ++k) {
        if (fold[k] == f) {
          any_held = true;
          continue;
        }
        fitted_index[k] = static_cast<int>(train.size());
        train.push_back(st[k]);
      }
      if (!any_held) continue;
      if (train.empty()) {
        ok[c] = false;
        note[c] = "too few stations for cross-validation";
        break;
      }
      const CandidateFit fit = candidates[c].fit(train);
      if (!fit.ok || fit.params.size() != train.size()) {
        ok[c] = false;
        note[c] = fit.note.empty() ? "fit failed in a cross-validation fold" : fit.note;
        break;
      }
      for (std::size_t k = 0; k < n; ++k) {
        if (fold[k] != f) continue;
        std::vector<double> p;
        if (!interpolate(st, fitted_index, fit.params, k, &p)) continue;
        const HeadingModel m = candidates[c].model(p, st[k].H_nT);
        double sum = 0;
        for (const auto* v : st[k].casts) sum += castScore(*v, m, s.loss_scale_cm_s / 100.0);
        score[c][k] = sum;
      }
    }
  }
  std::vector<SegmentComparison> out(segments);
  for (int g = 0; g < segments; ++g) {
    SegmentComparison& sc = out[g];
    sc.segment = g;
    // stations scored by every candidate that is ok, so that sums compare
    std::vector<std::size_t> common;
    for (std::size_t k = 0; k < n; ++k) {
      if (st[k].segment != g) continue;
      bool all = true;
      for (std::size_t c = 0; c < nc; ++c) all = all && (!ok[c] || std::isfinite(score[c][k]));
      if (all) common.push_back(k);
    }
    sc.score.resize(nc);
    double best = INFINITY;
    for (std::size_t c = 0; c < nc; ++c) {
      ModelScore& m = sc.score[c];
      m.model = candidates[c].name;
      m.ok = ok[c] && !common.empty();
      m.note = ok[c] ? (common.empty() ? "no station could be scored" : "") : note[c];
      if (!m.ok) continue;
      m.cv = 0;
      for (std::size_t k : common) m.cv += score[c][k];
      m.stations = static_cast<int>(common.size());
      if (m.cv < best) {
        best = m.cv;
        sc.best = static_cast<int>(c);
      }
    }
    if (sc.best < 0) continue;
    for (std::size_t c = 0; c < nc; ++c) {
      ModelScore& m = sc.score[c];
      if (!m.ok) continue;
      m.delta = m.cv - best;
      // standard error of the summed difference over the stations
      const double nk = static_cast<double>(common.size());
      double mean = 0, var = 0;
      for (std::size_t k : common) mean += score[c][k] - score[sc.best][k];
      mean /= nk;
      for (std::size_t k : common) {
        const double d = score[c][k] - score[sc.best][k] - mean;
        var += d * d;
      }
      m.delta_se = nk > 1 ? std::sqrt(nk * var / (nk - 1)) : NAN;
    }
  }
  return out;
}

}  // namespace compasscal
