#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "compasscal/solvers/joint_fit.h"

using namespace compasscal;

namespace {

/// Synthetic stations: each virtual cast samples headings around a kiting
/// direction theta0 (informative for one combination of a, b) with a strong
/// flow past the package; S = V(x_true) + noise.
struct Synthetic {
  std::vector<VirtualCast> casts;  // 2 per station
  std::vector<JointStation> st;
  std::vector<std::array<double, 2>> truth;
};

Synthetic synthetic(int n, unsigned seed, double noise_ms,
                    const std::function<std::array<double, 2>(int)>& truth,
                    const std::function<int(int)>& segment, double flow_ms = 0.5,
                    int silent_station = -1) {
  Synthetic s;
  std::mt19937 gen(seed);
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(0, 360);
  s.casts.resize(2 * n);
  for (int k = 0; k < n; ++k) {
    s.truth.push_back(truth(k));
    const double theta0 = U(gen);
    for (int v = 0; v < 2; ++v) {
      VirtualCast& vc = s.casts[2 * k + v];
      vc.window = v == 0 ? CastWindow::kDown : CastWindow::kMean;
      vc.drift = {0.1 * N(gen), 0.1 * N(gen)};
      const double flow = k == silent_station ? 0.0 : flow_ms;
      const int J = 200;
      const double dir = U(gen);
      for (int j = 0; j < J; ++j) {
        vc.heading_deg.push_back(wrap360(theta0 + 90.0 * v + 25.0 * N(gen)));
        vc.weight.push_back(flow * unitAlongBearing(dir + 30 * N(gen)) / double(J));
      }
      vc.compress();
      vc.sadcp = vc.evaluate(HeadingModel::sinusoid(s.truth[k][0], s.truth[k][1])) +
                 Complex(N(gen), N(gen)) * noise_ms;
      vc.sadcp_sigma = std::max(noise_ms, 1e-3);
    }
    JointStation js;
    js.segment = segment(k);
    js.time_days = 0.2 * k;
    js.casts.push_back(&s.casts[2 * k]);
    js.casts.push_back(&s.casts[2 * k + 1]);
    s.st.push_back(js);
  }
  return s;
}

JointFitSettings plainSettings(double q) {
  JointFitSettings s;
  s.loss = RobustLoss::kNone;
  s.q_deg = q;
  s.scale_by_noise = false;
  s.start = JointStart::kZero;
  s.auto_q = false;
  s.drift_prior = 0;
  s.heading_oscillation = false;
  return s;
}

}  // namespace

// Linearized at the solution, the joint fit is a linear-Gaussian state-space
// problem: random walk x_{k+1} = x_k + w (var q^2 dt), observations
// y_k = J_k x_k + e (J_k: Jacobian of the station misfit) and x_k = 0 + e0
// (the weak prior).  A Kalman filter + Rauch-Tung-Striebel smoother, written
// here independently, must give the same means and covariances.
TEST(JointFit, EqualsKalmanRtsSmootherWhenLinearized) {
  const int n = 30;
  Synthetic s = synthetic(n, 3, 0.01, [](int k) {
    return std::array<double, 2>{2.0 + 0.1 * k, -1.5 + 0.05 * k};
  }, [](int) { return 0; });
  JointFitSettings set = plainSettings(2.0);
  set.function_tolerance = 1e-14;  // the oracle comparison wants the exact optimum
  const JointFitResult R = fitJointSinusoid(s.st, set);  // tridiagonal covariance
  ASSERT_TRUE(R.converged) << R.termination;
  set.covariance = CovarianceMethod::kCeres;
  const JointFitResult Rc = fitJointSinusoid(s.st, set);
  ASSERT_TRUE(Rc.converged) << Rc.termination;
  EXPECT_NE(R.covariance_method, Rc.covariance_method);

  using V2 = Eigen::Vector2d;
  using M2 = Eigen::Matrix2d;
  // pseudo-observations linearized at the joint solution x*
  std::vector<Eigen::MatrixXd> H(n);
  std::vector<Eigen::VectorXd> y(n);
  for (int k = 0; k < n; ++k) {
    const double a = R.station[k].a_deg, b = R.station[k].b_deg;
    const int m = 2 * static_cast<int>(s.st[k].casts.size());
    H[k].resize(m, 2);
    y[k].resize(m);
    for (std::size_t v = 0; v < s.st[k].casts.size(); ++v) {
      const VirtualCast& c = *s.st[k].casts[v];
      const double w = 1.0 / c.sadcp_sigma, h = 1e-4;
      const Complex f0 = c.evaluateSinusoid(a, b);
      const Complex da = (c.evaluateSinusoid(a + h, b) - c.evaluateSinusoid(a - h, b)) / (2 * h);
      const Complex db = (c.evaluateSinusoid(a, b + h) - c.evaluateSinusoid(a, b - h)) / (2 * h);
      H[k](2 * v, 0) = da.real() * w;
      H[k](2 * v, 1) = db.real() * w;
      H[k](2 * v + 1, 0) = da.imag() * w;
      H[k](2 * v + 1, 1) = db.imag() * w;
      const Complex r0 = (c.sadcp - f0) * w;  // y = H x* + (S - V(x*))/sigma
      y[k](2 * v) = r0.real() + H[k].row(2 * v).dot(V2(a, b));
      y[k](2 * v + 1) = r0.imag() + H[k].row(2 * v + 1).dot(V2(a, b));
    }
  }
  // forward filter (unit observation noise: residuals are already scaled)
  std::vector<V2> xf(n), xp(n);
  std::vector<M2> Pf(n), Pp(n);
  const M2 prior0 = M2::Identity() * set.zero_prior_deg * set.zero_prior_deg;
  for (int k = 0; k < n; ++k) {
    if (k == 0) {
      xp[k].setZero();
      Pp[k] = M2::Identity() * 1e12;  // diffuse start
    } else {
      const double dt = s.st[k].time_days - s.st[k - 1].time_days;
      xp[k] = xf[k - 1];
      Pp[k] = Pf[k - 1] + M2::Identity() * set.q_deg * set.q_deg * dt;
    }
    // observations: the station misfit and the zero prior, in information form
    const M2 info = Pp[k].inverse() + H[k].transpose() * H[k] + prior0.inverse();
    Pf[k] = info.inverse();
    xf[k] = Pf[k] * (Pp[k].inverse() * xp[k] + H[k].transpose() * y[k]);
  }
  // RTS smoother
  std::vector<V2> xs(n);
  std::vector<M2> Ps(n);
  xs[n - 1] = xf[n - 1];
  Ps[n - 1] = Pf[n - 1];
  for (int k = n - 2; k >= 0; --k) {
    const M2 G = Pf[k] * Pp[k + 1].inverse();
    xs[k] = xf[k] + G * (xs[k + 1] - xp[k + 1]);
    Ps[k] = Pf[k] + G * (Ps[k + 1] - Pp[k + 1]) * G.transpose();
  }
  double worst_x = 0, worst_s = 0;
  for (const JointFitResult* F : {&R, &Rc}) {
    for (int k = 0; k < n; ++k) {
      worst_x = std::max(worst_x, std::fabs(xs[k](0) - F->station[k].a_deg));
      worst_x = std::max(worst_x, std::fabs(xs[k](1) - F->station[k].b_deg));
      worst_s = std::max(worst_s, std::fabs(std::sqrt(Ps[k](0, 0)) / F->station[k].sa_deg - 1));
      worst_s = std::max(worst_s, std::fabs(std::sqrt(Ps[k](1, 1)) / F->station[k].sb_deg - 1));
    }
  }
  EXPECT_LT(worst_x, 1e-6) << "deg";
  EXPECT_LT(worst_s, 1e-4) << "relative sigma (tridiagonal and ceres::Covariance)";
}

// A segment with no SADCP comparison and no oscillation evidence (an
// LADCP-only cruise whose package kited) is not identifiable for that
// reason, not because "its headings cover 0 deg" (nothing is compared).
TEST(JointFit, WithoutSadcpOrOscillationTheReasonSaysSo) {
  Synthetic s = synthetic(3, 6, 0.01, [](int) { return std::array<double, 2>{10, -5}; },
                          [](int) { return 0; }, 0.5, 10);
  for (JointStation& st : s.st) {
    st.casts.clear();
    st.has_oscillation = false;
  }
  const JointFitResult R = fitJointSinusoid(s.st, plainSettings(20.0));
  ASSERT_EQ(R.segment_step.size(), 1u);
  const std::string& why = R.segment_step[0].not_identifiable;
  EXPECT_NE(why.find("3 stations with no SADCP comparison and no heading-oscillation evidence"),
            std::string::npos) << why;
  EXPECT_EQ(why.find("headings cover"), std::string::npos) << why;
  for (const auto& f : R.station) EXPECT_TRUE(std::isnan(f.a_deg) && std::isnan(f.sa_deg));
}

// A station with no flow past the package carries no information: its
// covariance comes from the prior and its neighbours, wide but finite.
TEST(JointFit, SilentStationGetsPriorCovariance) {
  Synthetic s = synthetic(21, 5, 0.01, [](int) { return std::array<double, 2>{10, -5}; },
                          [](int) { return 0; }, 0.5, 10);
  JointFitSettings set = plainSettings(20.0);
  const JointFitResult R = fitJointSinusoid(s.st, set);
  ASSERT_TRUE(R.converged) << R.termination;
  const auto& silent = R.station[10];
  ASSERT_TRUE(std::isfinite(silent.sa_deg)) << silent.covariance_note;
  EXPECT_GT(silent.sa_deg, 3 * R.station[3].sa_deg);
  EXPECT_GT(silent.sa_deg, 2.0);
  EXPECT_LT(silent.sa_deg, set.zero_prior_deg);
  // all stations silent, or one station per segment: not identifiable, said
  // with the reason (stations, heading coverage), no numbers
  for (bool silent_all : {true, false}) {
    Synthetic all = synthetic(3, 6, 0.01, [](int) { return std::array<double, 2>{0, 0}; },
                              [&](int k) { return silent_all ? 0 : k; }, silent_all ? 0.0 : 0.5);
    const JointFitResult R0 = fitJointSinusoid(all.st, set);
    ASSERT_EQ(R0.segment_step.size(), silent_all ? 1u : 3u);
    for (const auto& g : R0.segment_step) {
      EXPECT_NE(g.not_identifiable.find("not identifiable"), std::string::npos);
      EXPECT_NE(g.not_identifiable.find(silent_all ? "headings cover 0 deg of the circle (too little)" : "1 station (too few),"),
                std::string::npos) << g.not_identifiable;
    }
    for (const auto& f : R0.station) {
      EXPECT_TRUE(std::isnan(f.a_deg) && std::isnan(f.sa_deg));
      EXPECT_NE(f.covariance_note.find("not identifiable"), std::string::npos);
    }
  }
}

// An instrument change is a break in the chain: the jump in (a, b) is
// recovered on both sides without smearing.
TEST(JointFit, SegmentBoundaryIsNotSmeared) {
  Synthetic s = synthetic(40, 7, 0.01, [](int k) {
    return k < 20 ? std::array<double, 2>{30, -20} : std::array<double, 2>{-25, 15};
  }, [](int k) { return k < 20 ? 0 : 1; });
  const JointFitResult R = fitJointSinusoid(s.st, plainSettings(1.0));
  ASSERT_TRUE(R.converged);
  for (int k : {18, 19, 20, 21}) {
    EXPECT_NEAR(R.station[k].a_deg, s.truth[k][0], 1.5) << k;
    EXPECT_NEAR(R.station[k].b_deg, s.truth[k][1], 1.5) << k;
  }
  // with the break removed the prior drags the neighbours towards each other
  for (auto& st : s.st) st.segment = 0;
  const JointFitResult Rs = fitJointSinusoid(s.st, plainSettings(1.0));
  EXPECT_GT(std::fabs(Rs.station[19].a_deg - s.truth[19][0]), 3.0);
}

// The constant-offset model with the same prior recovers a constant.
TEST(JointFit, ConstantModelJointly) {
  Synthetic s = synthetic(10, 8, 0.005, [](int) { return std::array<double, 2>{0, 0}; },
                          [](int) { return 0; });
  for (auto& vc : s.casts) vc.sadcp = vc.evaluateConstant(12.0);
  const JointFitResult R = fitJointConstant(s.st, plainSettings(1.0));
  for (const auto& f : R.station) {
    EXPECT_NEAR(f.a_deg, 12.0, 0.05);
    EXPECT_TRUE(std::isfinite(f.sa_deg));
  }
}

TEST(JointFit, BadNumbersAreExcludedWithReason) {
  Synthetic s = synthetic(3, 9, 0.01, [](int) { return std::array<double, 2>{0, 0}; },
                          [](int) { return 0; });
  std::string why;
  EXPECT_TRUE(jointFitUsable(s.st[0], &why));
  s.casts[2].sadcp = Complex(NAN, 0);
  EXPECT_FALSE(jointFitUsable(s.st[1], &why));
  EXPECT_NE(why.find("non-finite"), std::string::npos);
  s.casts[4].sadcp_sigma = 0;
  EXPECT_FALSE(jointFitUsable(s.st[2], &why));
  // a station without SADCP is usable: its LADCP-only evidence and the
  // prior carry it (docs/design.md §14)
  JointStation empty;
  EXPECT_TRUE(jointFitUsable(empty, &why));
}

// Robust loss: one wild station does not drag its neighbours.
TEST(JointFit, RobustLossProtectsNeighbours) {
  Synthetic s = synthetic(21, 10, 0.01, [](int) { return std::array<double, 2>{15, 5}; },
                          [](int) { return 0; });
  s.casts[20].sadcp += Complex(0.5, -0.4);  // station 10 is wild
  s.casts[21].sadcp += Complex(0.5, -0.4);
  JointFitSettings robust = plainSettings(0.5);
  robust.loss = RobustLoss::kCauchy;
  robust.loss_scale_cm_s = 3;
  const JointFitResult Rr = fitJointSinusoid(s.st, robust);
  const JointFitResult Rn = fitJointSinusoid(s.st, plainSettings(0.5));
  const double err_r = std::hypot(Rr.station[9].a_deg - 15, Rr.station[9].b_deg - 5);
  const double err_n = std::hypot(Rn.station[9].a_deg - 15, Rn.station[9].b_deg - 5);
  EXPECT_LT(err_r, 0.5 * err_n);
}

// The O(n) block-tridiagonal marginal covariance equals ceres::Covariance.
TEST(JointFit, TridiagonalCovarianceEqualsCeres) {
  Synthetic s = synthetic(120, 11, 0.01, [](int k) {
    return std::array<double, 2>{5.0 + 0.2 * k, -3.0};
  }, [](int k) { return k < 70 ? 0 : 1; }, 0.5, 40);
  JointFitSettings a = plainSettings(2.0);
  a.loss = RobustLoss::kHuber;
  a.loss_scale_cm_s = 1.0;
  a.covariance = CovarianceMethod::kCeres;
  JointFitSettings b = a;
  b.covariance = CovarianceMethod::kTridiagonal;
  const JointFitResult Ra = fitJointSinusoid(s.st, a), Rb = fitJointSinusoid(s.st, b);
  EXPECT_NE(Ra.covariance_method, Rb.covariance_method);
  double worst = 0;
  for (std::size_t k = 0; k < s.st.size(); ++k) {
    worst = std::max(worst, std::fabs(Ra.station[k].sa_deg / Rb.station[k].sa_deg - 1));
    worst = std::max(worst, std::fabs(Ra.station[k].sb_deg / Rb.station[k].sb_deg - 1));
    worst = std::max(worst, std::fabs(Ra.station[k].rho - Rb.station[k].rho));
  }
  EXPECT_LT(worst, 1e-8);
  EXPECT_NEAR(Ra.effective_parameters, Rb.effective_parameters, 1e-6);
}

// A random walk with a drift per segment (JointFitSettings::drift_prior):
// the Hessian is the block tridiagonal bordered by the drift columns.  Its
// bordered recursion must give ceres::Covariance's blocks, for the stations
// and for the drifts; and the drift recovers the linear trend of the truth.
TEST(JointFit, DriftingWalkCovarianceEqualsCeres) {
  // truth: a = 2 + 1.5 t, b = -3 - 1.0 t (deg, t in days: 0.2 per station)
  // in two segments
  Synthetic s = synthetic(
      90, 17, 0.01,
      [](int k) { return std::array<double, 2>{2.0 + 1.5 * 0.2 * k, -3.0 - 1.0 * 0.2 * k}; },
      [](int k) { return k < 50 ? 0 : 1; }, 0.5);
  JointFitSettings a = plainSettings(0.5);
  a.drift_prior = 10.0;  // deg per day
  a.function_tolerance = 1e-14;
  a.covariance = CovarianceMethod::kCeres;
  JointFitSettings b = a;
  b.covariance = CovarianceMethod::kTridiagonal;
  const JointFitResult Ra = fitJointSinusoid(s.st, a), Rb = fitJointSinusoid(s.st, b);
  ASSERT_TRUE(Ra.converged) << Ra.termination;
  ASSERT_EQ(Ra.drift.size(), 2u);
  ASSERT_EQ(Rb.drift.size(), 2u);
  EXPECT_NE(Ra.covariance_method, Rb.covariance_method);
  double worst = 0;
  for (std::size_t k = 0; k < s.st.size(); ++k) {
    ASSERT_TRUE(std::isfinite(Rb.station[k].sa_deg)) << Rb.station[k].covariance_note;
    worst = std::max(worst, std::fabs(Ra.station[k].sa_deg / Rb.station[k].sa_deg - 1));
    worst = std::max(worst, std::fabs(Ra.station[k].sb_deg / Rb.station[k].sb_deg - 1));
    worst = std::max(worst, std::fabs(Ra.station[k].rho - Rb.station[k].rho));
  }
  for (int j = 0; j < 2; ++j) {
    worst = std::max(worst, std::fabs(Ra.drift[j].sd[0] / Rb.drift[j].sd[0] - 1));
    worst = std::max(worst, std::fabs(Ra.drift[j].sd[1] / Rb.drift[j].sd[1] - 1));
    worst = std::max(worst, std::fabs(Ra.drift[j].rho - Rb.drift[j].rho));
    // the trend, within 3 sigma
    EXPECT_EQ(Rb.drift[j].segment, j);
    EXPECT_NEAR(Rb.drift[j].value[0], 1.5, 3 * Rb.drift[j].sd[0]) << j;
    EXPECT_NEAR(Rb.drift[j].value[1], -1.0, 3 * Rb.drift[j].sd[1]) << j;
    EXPECT_LT(Rb.drift[j].sd[0], 0.5) << j;
  }
  EXPECT_LT(worst, 1e-8);
  EXPECT_NEAR(Ra.effective_parameters, Rb.effective_parameters, 1e-6);
  // no drift term: no drift reported, the chain alone
  const JointFitResult R0 = fitJointSinusoid(s.st, plainSettings(0.5));
  EXPECT_TRUE(R0.drift.empty());
}

namespace {

/// The SADCP rows linearised at x0 = 0, whitened: J (top rows) and
/// z = (S - V(0))/sigma, by central differences; extra_rows zero rows below.
void denseSadcpRows(const Synthetic& s, int extra_rows, Eigen::MatrixXd* J, Eigen::VectorXd* z) {
  const int n = static_cast<int>(s.st.size());
  int m = 0;
  for (const auto& st : s.st) m += 2 * static_cast<int>(st.casts.size());
  *J = Eigen::MatrixXd::Zero(m + extra_rows, 2 * n);
  *z = Eigen::VectorXd::Zero(m + extra_rows);
  int row = 0;
  for (int k = 0; k < n; ++k)
    for (const VirtualCast* c : s.st[k].casts) {
      const double w = 1.0 / c->sadcp_sigma, h = 1e-5;
      const Complex f0 = c->evaluateSinusoid(0, 0);
      const Complex da = (c->evaluateSinusoid(h, 0) - c->evaluateSinusoid(-h, 0)) / (2 * h);
      const Complex db = (c->evaluateSinusoid(0, h) - c->evaluateSinusoid(0, -h)) / (2 * h);
      (*J)(row, 2 * k) = da.real() * w;
      (*J)(row, 2 * k + 1) = db.real() * w;
      (*J)(row + 1, 2 * k) = da.imag() * w;
      (*J)(row + 1, 2 * k + 1) = db.imag() * w;
      (*z)(row) = (c->sadcp - f0).real() * w;
      (*z)(row + 1) = (c->sadcp - f0).imag() * w;
      row += 2;
    }
}

/// The prior's precision: the weak zero prior plus the walk of step q per sqrt(day).
Eigen::MatrixXd denseWalkPrecision(const Synthetic& s, double q, double zero_prior_deg) {
  const int n = static_cast<int>(s.st.size());
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(2 * n, 2 * n) / std::pow(zero_prior_deg, 2);
  for (int k = 1; k < n; ++k) {
    const double w2 = 1.0 / (q * q * (s.st[k].time_days - s.st[k - 1].time_days));
    for (int a = 0; a < 2; ++a) {
      P(2 * k + a, 2 * k + a) += w2;
      P(2 * (k - 1) + a, 2 * (k - 1) + a) += w2;
      P(2 * k + a, 2 * (k - 1) + a) -= w2;
      P(2 * (k - 1) + a, 2 * k + a) -= w2;
    }
  }
  return P;
}

/// z^T (I + J P^-1 J^T)^-1 z + log det(I + J P^-1 J^T).
double denseM2LogEvidence(const Eigen::MatrixXd& J, const Eigen::VectorXd& z, const Eigen::MatrixXd& P) {
  const Eigen::Index m = J.rows();
  const Eigen::MatrixXd Cz = Eigen::MatrixXd::Identity(m, m) + J * P.inverse() * J.transpose();
  const Eigen::LLT<Eigen::MatrixXd> llt(Cz);
  double logdet = 0;
  for (Eigen::Index i = 0; i < m; ++i) logdet += 2 * std::log(llt.matrixL()(i, i));
  return z.dot(llt.solve(z)) + logdet;
}

/// The fit's step of its one segment (empty, and a failure, if not one).
JointSegmentStep fittedStep(const Synthetic& s, const JointFitSettings& set) {
  const JointFitResult R = fitJointSinusoid(s.st, set);
  EXPECT_EQ(R.segment_step.size(), 1u);
  return R.segment_step.size() == 1 ? R.segment_step[0] : JointSegmentStep();
}

}  // namespace

// The evidence for the random-walk step (docs/design.md §4.3), against a
// dense computation written here: linearised at the start x0 = 0 the data are
// z = J x + e with z = (S - V(0))/sigma, x ~ N(0, P(q)^-1), so
//   -2 log p(z | q) = z^T (I + J P^-1 J^T)^-1 z + log det(I + J P^-1 J^T)
// (+ m log 2 pi).  The fit's per-candidate values must differ by the same
// amounts, and the most probable candidate is the one the fit uses.
TEST(JointFit, EvidenceForTheStepEqualsDenseMarginalLikelihood) {
  const int n = 12;
  Synthetic s = synthetic(n, 5, 0.02, [](int k) {
    return std::array<double, 2>{3.0 + 0.8 * k, -2.0 + 0.5 * k};
  }, [](int) { return 0; });
  JointFitSettings set = plainSettings(1.0);
  set.auto_q = true;
  set.q_candidates_deg = {0.5, 2.0, 8.0, 32.0};
  const JointSegmentStep g = fittedStep(s, set);
  ASSERT_EQ(g.m2_log_evidence.size(), set.q_candidates_deg.size());
  // dense J and z at x0 = 0
  Eigen::MatrixXd J;
  Eigen::VectorXd z;
  denseSadcpRows(s, 0, &J, &z);
  const double m = static_cast<double>(J.rows());
  std::vector<double> dense;
  for (double q : set.q_candidates_deg)
    dense.push_back(denseM2LogEvidence(J, z, denseWalkPrecision(s, q, set.zero_prior_deg)));
  int best = 0;
  for (std::size_t c = 0; c < dense.size(); ++c) {
    EXPECT_NEAR(g.m2_log_evidence[c] - g.m2_log_evidence[0], dense[c] - dense[0], 1e-5 * m)
        << "q = " << set.q_candidates_deg[c];
    if (dense[c] < dense[best]) best = static_cast<int>(c);
  }
  EXPECT_DOUBLE_EQ(g.q, set.q_candidates_deg[best]);
  double sum = 0;
  for (double w : g.weight) sum += w;
  EXPECT_NEAR(sum, 1.0, 1e-12);
}

// The same with four stations' heading-oscillation evidence and candidate
// factors s on its sigmas (JointFitSettings::oscillation_sigma_factors): the
// pairs (q, s) are candidates of one evidence, whose dense form has the
// oscillation rows divided by s and 2 m_osc log s added (the rows'
// normalisation); the fit's m2_log_evidence per q is its marginal over s,
// and the pair it uses the most probable one.
TEST(JointFit, EvidenceOverStepAndOscillationSigmaFactorEqualsDenseMarginalLikelihood) {
  const int n = 12, n_osc = 4;
  Synthetic s = synthetic(n, 5, 0.02, [](int k) {
    return std::array<double, 2>{3.0 + 0.8 * k, -2.0 + 0.5 * k};
  }, [](int) { return 0; });
  const double osc_sd = 4.0;  // deg: every row within the Huber loss's quadratic part at x = 0
  for (int k = 0; k < n_osc; ++k) {
    JointStation& j = s.st[k];
    j.has_oscillation = true;
    j.osc_a_deg = s.truth[k][0] + 0.3 * std::sin(k);
    j.osc_b_deg = s.truth[k][1] - 0.2 * std::cos(k);
    j.osc_info[0] = j.osc_info[2] = 1.0 / (osc_sd * osc_sd);
    j.osc_info[1] = 0;
  }
  JointFitSettings set = plainSettings(1.0);
  set.auto_q = true;
  set.heading_oscillation = true;
  set.q_candidates_deg = {0.5, 2.0, 8.0};
  set.oscillation_sigma_factors = {0.5, 1.0, 2.0};
  const JointSegmentStep g = fittedStep(s, set);
  ASSERT_EQ(g.m2_log_evidence.size(), set.q_candidates_deg.size());
  // dense J and z at x0 = 0, the oscillation rows (at factor 1) below the SADCP's
  Eigen::MatrixXd J;
  Eigen::VectorXd z;
  denseSadcpRows(s, 2 * n_osc, &J, &z);
  const Eigen::Index m = J.rows();
  for (int k = 0; k < n_osc; ++k) {
    const Eigen::Index row = m - 2 * n_osc + 2 * k;
    J(row, 2 * k) = J(row + 1, 2 * k + 1) = 1.0 / osc_sd;
    z(row) = s.st[k].osc_a_deg / osc_sd;
    z(row + 1) = s.st[k].osc_b_deg / osc_sd;
  }
  auto dense = [&](double q, double f) {
    Eigen::MatrixXd Js = J;
    Eigen::VectorXd zs = z;
    Js.bottomRows(2 * n_osc) /= f;
    zs.tail(2 * n_osc) /= f;
    return denseM2LogEvidence(Js, zs, denseWalkPrecision(s, q, set.zero_prior_deg)) +
           2.0 * (2 * n_osc) * std::log(f);
  };
  std::vector<double> marginal;
  double best = INFINITY, best_q = 0, best_f = 0;
  const double reference = dense(set.q_candidates_deg[0], 1.0);
  for (double q : set.q_candidates_deg) {
    double sum = 0;
    for (double f : set.oscillation_sigma_factors) {
      const double d = dense(q, f);
      sum += std::exp(-0.5 * (d - reference));
      if (d < best) {
        best = d;
        best_q = q;
        best_f = f;
      }
    }
    marginal.push_back(-2.0 * std::log(sum));
  }
  for (std::size_t c = 0; c < marginal.size(); ++c)
    EXPECT_NEAR(g.m2_log_evidence[c] - g.m2_log_evidence[0], marginal[c] - marginal[0], 1e-5 * m)
        << "q = " << set.q_candidates_deg[c];
  EXPECT_DOUBLE_EQ(g.q, best_q);
  EXPECT_DOUBLE_EQ(g.oscillation_sigma_factor, best_f);
  double sum = 0;
  for (double w : g.weight) sum += w;
  EXPECT_NEAR(sum, 1.0, 1e-12);
}

// The heading-oscillation rows' scatter about the fit as a floor on their
// sigmas in the covariance (JointFitSettings::oscillation_scatter_floor,
// docs/design.md §4.3).  Forty stations whose oscillation estimates scatter
// at 1.6 times their stated sigma of 1 deg: the floor leaves the estimates
// as they were; its scatter is chi^2/(m - p_eff) of those rows computed
// here from the solution and the covariance without the floor; and the
// covariance with it is the dense inverse of J^T J + P with the rows'
// information divided by that scatter (J the SADCP rows linearised at the
// solution), as the one without it is with the information as stated.
TEST(JointFit, OscillationScatterFloorsTheCovariance) {
  const int n = 40;
  const double sd = 1.0;  // the stated sigma of each oscillation estimate, deg
  Synthetic s = synthetic(n, 7, 0.05, [](int k) {
    return std::array<double, 2>{2.0 + 0.05 * k, -1.0 + 0.03 * k};
  }, [](int) { return 0; });
  for (int k = 0; k < n; ++k) {
    JointStation& j = s.st[k];
    j.has_oscillation = true;
    j.osc_a_deg = s.truth[k][0] + 1.6 * sd * (k % 3 == 0 ? 1 : -1);
    j.osc_b_deg = s.truth[k][1] + 1.6 * sd * (k % 4 < 2 ? 1 : -1);
    j.osc_info[0] = j.osc_info[2] = 1.0 / (sd * sd);
    j.osc_info[1] = 0;
  }
  JointFitSettings set = plainSettings(1.0);
  set.heading_oscillation = true;
  set.oscillation_sigma_factors = {1.0};
  set.function_tolerance = 1e-14;
  const JointFitResult with = fitJointSinusoid(s.st, set);
  set.oscillation_scatter_floor = false;
  const JointFitResult without = fitJointSinusoid(s.st, set);
  ASSERT_TRUE(with.converged && without.converged) << with.termination;
  ASSERT_EQ(with.segment_step.size(), 1u);
  // the estimates are the same; the scatter from the solution and the
  // covariance without the floor
  double chi2 = 0, peff = 0;
  for (int k = 0; k < n; ++k) {
    const JointStationFit& f = with.station[k];
    EXPECT_EQ(f.a_deg, without.station[k].a_deg) << k;
    EXPECT_EQ(f.b_deg, without.station[k].b_deg) << k;
    const double ra = (f.a_deg - s.st[k].osc_a_deg) / sd, rb = (f.b_deg - s.st[k].osc_b_deg) / sd;
    ASSERT_LT(ra * ra + rb * rb, 9.0) << k;  // inside the Huber loss's quadratic part
    chi2 += ra * ra + rb * rb;
    peff += (without.station[k].cov[0] + without.station[k].cov[3]) / (sd * sd);
  }
  const double scatter = chi2 / (2 * n - peff);
  const JointSegmentStep& g = with.segment_step[0];
  EXPECT_NEAR(g.oscillation_scatter, scatter, 1e-9 * scatter);
  EXPECT_GT(scatter, 1.5);
  EXPECT_NEAR(g.oscillation_covariance_factor, std::sqrt(scatter), 1e-9);
  EXPECT_TRUE(std::isnan(without.segment_step[0].oscillation_scatter));
  EXPECT_EQ(without.segment_step[0].oscillation_covariance_factor, 1.0);
  // dense covariances at the solution
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(4 * n, 2 * n);
  int row = 0;
  for (int k = 0; k < n; ++k) {
    const double a = with.station[k].a_deg, b = with.station[k].b_deg;
    for (const VirtualCast* c : s.st[k].casts) {
      const double w = 1.0 / c->sadcp_sigma, h = 1e-4;
      const Complex da = (c->evaluateSinusoid(a + h, b) - c->evaluateSinusoid(a - h, b)) / (2 * h);
      const Complex db = (c->evaluateSinusoid(a, b + h) - c->evaluateSinusoid(a, b - h)) / (2 * h);
      J(row, 2 * k) = da.real() * w;
      J(row, 2 * k + 1) = db.real() * w;
      J(row + 1, 2 * k) = da.imag() * w;
      J(row + 1, 2 * k + 1) = db.imag() * w;
      row += 2;
    }
  }
  const Eigen::MatrixXd P = denseWalkPrecision(s, set.q_deg, set.zero_prior_deg);
  auto denseCovariance = [&](double info_factor) {
    Eigen::MatrixXd H = J.transpose() * J + P;
    H.diagonal().array() += info_factor / (sd * sd);
    return Eigen::MatrixXd(H.inverse());
  };
  const Eigen::MatrixXd C1 = denseCovariance(1.0), Cs = denseCovariance(1.0 / scatter);
  double worst = 0;
  for (int k = 0; k < n; ++k)
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) {
        const double c1 = C1(2 * k + i, 2 * k + j), cs = Cs(2 * k + i, 2 * k + j);
        const double scale1 = std::sqrt(C1(2 * k, 2 * k) * C1(2 * k + 1, 2 * k + 1));
        const double scales = std::sqrt(Cs(2 * k, 2 * k) * Cs(2 * k + 1, 2 * k + 1));
        worst = std::max(worst, std::fabs(without.station[k].cov[2 * i + j] - c1) / scale1);
        worst = std::max(worst, std::fabs(with.station[k].cov[2 * i + j] - cs) / scales);
      }
  EXPECT_LT(worst, 1e-5);
  // the floor widens every station's ellipse
  for (int k = 0; k < n; ++k) EXPECT_GT(with.station[k].sa_deg, without.station[k].sa_deg) << k;
}

// Amplitude and phase of a first harmonic with their sigmas, against the
// closed form for an isotropic covariance s^2 I: sigma_A = s and
// sigma_phase = s / A (rad); and the amplitude within its sigma says so.
TEST(JointFit, AmplitudeAndPhaseByLinearPropagation) {
  JointStationFit f;
  f.a_deg = 3.0;
  f.b_deg = 4.0;
  const double s = 0.5, C[4] = {s * s, 0, 0, s * s};
  setAmplitudeAndPhase(C, &f);
  EXPECT_NEAR(f.amp_deg, 5.0, 1e-12);
  EXPECT_NEAR(f.phase_deg, std::atan2(4.0, 3.0) * 180 / M_PI, 1e-12);
  EXPECT_NEAR(f.amp_sd_deg, s, 1e-12);
  EXPECT_NEAR(f.phase_sd_deg, s / 5.0 * 180 / M_PI, 1e-10);
  EXPECT_TRUE(f.covariance_note.empty());
  // along the harmonic the amplitude's variance is C projected on (a, b)/A
  const double Ca[4] = {1.0, 0.0, 0.0, 4.0};
  setAmplitudeAndPhase(Ca, &f);
  EXPECT_NEAR(f.amp_sd_deg, std::sqrt(0.36 * 1.0 + 0.64 * 4.0), 1e-12);
  // an amplitude within its own sigma: no phase sigma, and the reason
  const double wide[4] = {36.0, 0, 0, 36.0};
  setAmplitudeAndPhase(wide, &f);
  EXPECT_TRUE(std::isnan(f.phase_sd_deg));
  EXPECT_NE(f.covariance_note.find("phase undetermined"), std::string::npos);
}
