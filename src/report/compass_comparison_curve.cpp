// The compass comparison's curve per segment (compass_comparison_curve.h).
#include "compasscal/report/compass_comparison_curve.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>

#include <Eigen/Dense>

#include "compasscal/core/conventions.h"

namespace compasscal {

namespace {

constexpr int kMaxTerms = 5;

/// The terms 1, cos θ, sin θ, cos 2θ, sin 2θ.
std::array<double, kMaxTerms> terms(double theta_deg) {
  const double t = theta_deg * kDegToRad;
  return {1.0, std::cos(t), std::sin(t), std::cos(2 * t), std::sin(2 * t)};
}

/// Weighted least squares of the curve's y with 1 + 2 * harmonics terms;
/// false where the normal equations are singular (the terms not separable
/// on these headings).
bool fitTerms(const ComparisonCurve& c, const std::vector<double>& w, int harmonics,
              std::array<double, kMaxTerms>* x) {
  const int n = 1 + 2 * harmonics;
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
  for (std::size_t i = 0; i < c.heading_deg.size(); ++i) {
    const auto f = terms(c.heading_deg[i]);
    const Eigen::Map<const Eigen::VectorXd> fi(f.data(), n);
    N += w[i] * fi * fi.transpose();
    r += w[i] * c.up_minus_down_deg[i] * fi;
  }
  x->fill(0.0);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(N);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-9)) return false;
  Eigen::Map<Eigen::VectorXd>(x->data(), n) = ldlt.solve(r);
  return true;
}

/// The segment's bins unwrapped around their weighted circular mean, then
/// fitted with the harmonics its sectors support (fewer where the terms
/// cannot be separated).
void fitCurve(ComparisonCurve* c, const std::vector<double>& w) {
  double sx = 0, sy = 0;
  std::set<int> sectors;
  for (std::size_t i = 0; i < w.size(); ++i) {
    sx += w[i] * std::cos(c->up_minus_down_deg[i] * kDegToRad);
    sy += w[i] * std::sin(c->up_minus_down_deg[i] * kDegToRad);
    sectors.insert(std::min(35, static_cast<int>(wrap360(c->heading_deg[i]) / 10.0)));
  }
  const double mean = std::atan2(sy, sx) * kRadToDeg;
  for (double& y : c->up_minus_down_deg) y = mean + wrap180(y - mean);
  c->sectors = static_cast<int>(sectors.size());
  int harmonics = c->sectors >= 18 ? 2 : c->sectors >= 9 ? 1 : 0;
  std::array<double, kMaxTerms> x{};
  while (harmonics > 0 && !fitTerms(*c, w, harmonics, &x)) --harmonics;
  if (harmonics == 0) fitTerms(*c, w, 0, &x);  // the weighted mean: always separable
  c->harmonics = harmonics;
  c->constant_deg = x[0];
  c->a1_deg = x[1];
  c->b1_deg = x[2];
  c->a2_deg = x[3];
  c->b2_deg = x[4];
}

}  // namespace

double ComparisonCurve::at(double theta_deg) const {
  const auto f = terms(theta_deg);
  return constant_deg + a1_deg * f[1] + b1_deg * f[2] + a2_deg * f[3] + b2_deg * f[4];
}

std::vector<ComparisonCurve> compassComparisonCurves(const CsvTable& comparison,
                                                     const CsvTable& stations) {
  std::map<std::string, std::string> segment_of;  // station (as written) -> segment
  for (std::size_t i = 0; i < stations.rows.size(); ++i)
    segment_of[stations.text(i, "station")] = stations.text(i, "segment");
  std::vector<ComparisonCurve> curves;
  std::vector<std::vector<double>> weights;
  for (std::size_t i = 0; i < comparison.rows.size(); ++i) {
    const double th = comparison.number(i, "down_heading_deg");
    const double d = comparison.number(i, "up_minus_down_deg");
    const double w = comparison.number(i, "pairs");
    if (!std::isfinite(th) || !std::isfinite(d) || !(w > 0) || !std::isfinite(w)) continue;
    const auto it = segment_of.find(comparison.text(i, "station"));
    const std::string seg = it == segment_of.end() ? "" : it->second;
    auto c = std::find_if(curves.begin(), curves.end(),
                          [&](const ComparisonCurve& x) { return x.segment == seg; });
    if (c == curves.end()) {
      curves.push_back({});
      curves.back().segment = seg;
      weights.emplace_back();
      c = curves.end() - 1;
    }
    c->heading_deg.push_back(th);
    c->up_minus_down_deg.push_back(d);
    weights[c - curves.begin()].push_back(w);
  }
  for (std::size_t g = 0; g < curves.size(); ++g) fitCurve(&curves[g], weights[g]);
  return curves;
}

}  // namespace compasscal
