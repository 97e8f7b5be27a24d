// The pooled second harmonic of a segment's heading-oscillation evidence
// (docs/design.md §3).
#include "compasscal/reduce/second_harmonic_pool.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace compasscal {

namespace {

/// Huber's weight at Mahalanobis distance d (threshold 2).
double huberWeight(double d) { return d <= 2.0 ? 1.0 : 2.0 / d; }

}  // namespace

SecondHarmonicPool poolSecondHarmonic(const std::vector<const HeadingOscillation*>& evidence) {
  std::vector<Eigen::Vector2d> x;
  std::vector<Eigen::Matrix2d> info;
  for (const HeadingOscillation* h : evidence) {
    if (!h || !h->ok || !h->second_regressed) continue;
    Eigen::Matrix2d C;
    C << h->second_cov[0], h->second_cov[1], h->second_cov[1], h->second_cov[2];
    if (!(C.determinant() > 0) || !(C(0, 0) > 0) || !C.allFinite()) continue;
    x.emplace_back(h->second_a_deg, h->second_b_deg);
    info.push_back(C.inverse());
  }
  SecondHarmonicPool P;
  P.stations = static_cast<int>(x.size());
  if (x.empty()) {
    P.a2_sd_deg = P.b2_sd_deg = P.rho = NAN;
    return P;
  }
  std::vector<double> w(x.size(), 1.0);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d I = Eigen::Matrix2d::Zero();
  for (int pass = 0; pass < 5; ++pass) {  // iteratively reweighted
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    I.setZero();
    for (std::size_t k = 0; k < x.size(); ++k) {
      I += w[k] * info[k];
      g += w[k] * info[k] * x[k];
    }
    mean = I.ldlt().solve(g);
    for (std::size_t k = 0; k < x.size(); ++k) {
      const Eigen::Vector2d e = x[k] - mean;
      w[k] = huberWeight(std::sqrt(std::max(0.0, e.dot(info[k] * e))));
    }
  }
  const Eigen::Matrix2d cov = I.inverse();
  P.a2_deg = mean(0);
  P.b2_deg = mean(1);
  P.a2_sd_deg = std::sqrt(cov(0, 0));
  P.b2_sd_deg = std::sqrt(cov(1, 1));
  P.rho = cov(0, 1) / (P.a2_sd_deg * P.b2_sd_deg);
  P.chi2 = mean.dot(I * mean);
  P.present = P.chi2 >= kSecondHarmonicChi2;
  return P;
}

}  // namespace compasscal
