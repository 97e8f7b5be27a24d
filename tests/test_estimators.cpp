#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "compasscal/reduce/cast_reduction.h"
#include "compasscal/solvers/constant_offset.h"
#include "compasscal/solvers/grid_search.h"
#include "compasscal/core/navigation.h"

using namespace compasscal;

// Closed form and scan of the constant offset on a noise-free virtual cast.
TEST(ConstantOffset, RecoversConstantExactly) {
  std::mt19937 gen(1);
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(0, 360);
  for (double c_true : {-150.0, -20.0, 7.5, 63.0}) {
    std::vector<VirtualCast> casts(3);
    for (auto& vc : casts) {
      vc.drift = {N(gen) * 0.2, N(gen) * 0.2};
      for (int j = 0; j < 200; ++j) {
        vc.heading_deg.push_back(U(gen));
        vc.weight.push_back(Complex(0.4 + 0.1 * N(gen), 0.2 * N(gen)) / 200.0);
      }
      vc.compress();
      vc.sadcp = vc.evaluateConstant(c_true);
      vc.sadcp_sigma = 0.01;
    }
    std::vector<const VirtualCast*> p{&casts[0], &casts[1], &casts[2]};
    const ConstantFit f = fitConstantOffset(p);
    EXPECT_NEAR(f.c_deg, c_true, 1e-10);
    EXPECT_NEAR(f.cost, 0, 1e-18);
    const ConstantFit s = scanConstantOffset(p, 1.0);
    EXPECT_LE(std::fabs(wrap180(s.c_deg - c_true)), 0.5);
  }
}

// With noise the closed form and the paper's 1-degree scan agree to the
// scan's resolution.
TEST(ConstantOffset, ScanAgreesWithClosedForm) {
  std::mt19937 gen(4);
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(0, 360);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<VirtualCast> casts(3);
    for (auto& vc : casts) {
      vc.drift = {N(gen) * 0.2, N(gen) * 0.2};
      for (int j = 0; j < 50; ++j) {
        vc.heading_deg.push_back(U(gen));
        vc.weight.push_back(Complex(N(gen), N(gen)) / 50.0);
      }
      vc.compress();
      vc.sadcp = vc.drift + Complex(N(gen), N(gen)) * 0.1;
      vc.sadcp_sigma = 0.01 + 0.01 * std::fabs(N(gen));
    }
    std::vector<const VirtualCast*> p{&casts[0], &casts[1], &casts[2]};
    const ConstantFit f = fitConstantOffset(p);
    const ConstantFit s = scanConstantOffset(p, 1.0);
    EXPECT_LE(std::fabs(wrap180(s.c_deg - f.c_deg)), 0.5 + 1e-9);
    EXPECT_LE(f.cost, s.cost + 1e-12);
  }
}

// The closed form's sigma against its scatter over noise realisations: the
// SADCP of three casts rotated by a known constant plus Gaussian noise of
// 2 cm/s per component (the stated sigma 1 cm/s, so the residual level must
// carry the factor 2).  The RMS of c - c_true over 4000 trials is the
// truth; the sigma's RMS over them (from each trial's own residual, 5
// degrees of freedom) matches it to 10%, and a misfit four times the
// stated sigma is not hidden by the stated sigma.
TEST(ConstantOffset, SigmaMatchesTheScatterOverNoise) {
  std::mt19937 gen(11);
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(0, 360);
  const double c_true = 12.0, noise_ms = 0.02;
  std::vector<VirtualCast> casts(3);
  for (auto& vc : casts) {
    for (int j = 0; j < 100; ++j) {
      vc.heading_deg.push_back(U(gen));
      vc.weight.push_back(Complex(0.05, 0.02) / 100.0);  // |M| ~ 5 cm/s: a weak flow
    }
    vc.compress();
    vc.sadcp_sigma = 0.01;
  }
  double err2 = 0, sd2 = 0;
  const int trials = 4000;
  for (int t = 0; t < trials; ++t) {
    for (auto& vc : casts)
      vc.sadcp = vc.evaluateConstant(c_true) + Complex(N(gen), N(gen)) * noise_ms;
    const ConstantFit f = fitConstantOffset({&casts[0], &casts[1], &casts[2]});
    err2 += std::pow(wrap180(f.c_deg - c_true), 2);
    sd2 += f.sd_deg * f.sd_deg;
  }
  const double rms_err = std::sqrt(err2 / trials), rms_sd = std::sqrt(sd2 / trials);
  // closed form: noise / (|M| sqrt(3)) rad
  EXPECT_NEAR(rms_err, noise_ms / (std::abs(Complex(0.05, 0.02)) * std::sqrt(3.0)) * kRadToDeg,
              0.05 * rms_err);
  EXPECT_NEAR(rms_sd / rms_err, 1.0, 0.1) << rms_sd << " deg against " << rms_err;
}

namespace {
// A designed station, built here independently of the simulator: ocean with a
// surface-intensified current, the ship steaming a full circle so the flow
// past the package turns through 360 deg, the package kiting into it, and a
// compass wrong by the sinusoid (a, b).
struct Designed {
  LadcpCast cast;
  SadcpProfiles sadcp;
  Navigation nav;
};
Designed designedStation(double a_deg, double b_deg, bool kite) {
  Designed d;
  const double T = 4000, dt = 2, speed = 0.5, t0 = 1e9;
  auto ocean = [](double z) { return Complex(0.15, -0.05) * std::exp(-z / 300.0); };
  auto shipVel = [&](double t) { return speed * std::polar(1.0, 2 * kPi * t / T); };
  auto shipPos = [&](double t) {  // integral of shipVel
    return speed * T / (2 * kPi) * Complex(0, -1) * (std::polar(1.0, 2 * kPi * t / T) - 1.0);
  };
  LadcpCast& c = d.cast;
  for (int b = 0; b < 12; ++b) c.bin_distance.push_back(8.0 + 8.0 * b);
  const double zmax = 0.5 * T * 0.9;
  for (double t = 0; t <= T; t += dt) {
    const double z = 10 + (t < T / 2 ? 0.9 * t : 0.9 * (T - t));
    (void)zmax;
    const Complex flow = ocean(z) - shipVel(t);
    double actual = kite ? bearingDeg(-flow) : wrap360(360.0 * t / 120.0);
    // measured heading: solve theta_M + C(theta_M) = actual by iteration
    double m = actual;
    for (int it = 0; it < 100; ++it)
      m = actual - (a_deg * std::cos(m * kDegToRad) + b_deg * std::sin(m * kDegToRad));
    const double C = actual - m;
    c.time.push_back(t0 + t);
    c.depth.push_back(z);
    c.heading.push_back(wrap360(m));
    c.pitch.push_back(0);
    c.roll.push_back(0);
    for (double r : c.bin_distance) {
      const Complex rel = ocean(z + r) - shipVel(t);
      const Complex recorded = rel * std::polar(1.0, C * kDegToRad);  // compass error
      c.u.push_back(recorded.real());
      c.v.push_back(recorded.imag());
      c.w.push_back(0);
    }
  }
  d.sadcp.cells = 20;
  // SADCP every minute so that the navigation (from its positions) follows
  // the circle closely: linear interpolation of 5-minute fixes on a 318 m
  // circle would be off by ~9 m (0.7 cm/s over 20 minutes)
  for (double t = -600; t <= T + 600; t += 60) {
    d.sadcp.time.push_back(t0 + t);
    double la, lo;
    const Complex X = shipPos(t);  // the ship keeps circling
    la = 40 + X.imag() / 111195.0;
    lo = -30 + X.real() / (111195.0 * std::cos(40 * kDegToRad));
    d.sadcp.lat.push_back(la);
    d.sadcp.lon.push_back(lo);
    for (int k = 0; k < 20; ++k) {
      const double z = 20 + 15 * k;
      d.sadcp.depth.push_back(z);
      d.sadcp.u.push_back(ocean(z).real());
      d.sadcp.v.push_back(ocean(z).imag());
    }
  }
  d.nav = navigationFromSadcp(d.sadcp);
  return d;
}
}  // namespace

// On a designed station where (a, b) is identifiable (kiting into a flow that
// turns through 360 deg) the grid recovers (a, b) to within its step.
TEST(GridSearch, RecoversIdentifiableStation) {
  for (auto ab : {std::pair<double, double>{20, -12}, {-35, 28}, {6, 41}}) {
    Designed d = designedStation(ab.first, ab.second, true);
    ReductionSettings s;
    const StationReduction red = reduceStation(d.cast, 0.0, d.nav, d.sadcp, s);
    ASSERT_TRUE(red.ok) << red.reason;
    std::vector<const VirtualCast*> casts{&red.cast[0], &red.cast[1], &red.cast[2]};
    const ErrorGrid g = stationErrorGrid(casts, 80, 4);
    double a, b, e;
    gridMinimum(g, &a, &b, &e);
    EXPECT_LE(std::fabs(a - ab.first), 4.0) << "a " << a << " vs " << ab.first;
    EXPECT_LE(std::fabs(b - ab.second), 4.0) << "b " << b << " vs " << ab.second;
    // the true (a, b) explains the data to the processing's precision
    Complex worst = 0;
    for (const auto* vc : casts)
      worst = std::max(std::abs(worst),
                       std::abs(vc->evaluateSinusoid(ab.first, ab.second) - vc->sadcp));
    EXPECT_LT(std::abs(worst), 0.005);
  }
}

// docs/design.md §3: a package spinning in a steady flow only shrinks the cast mean by
// J0(A): the error surface is flat in phase.  The grid is poorly determined
// there, and we say so: its contrast is far below the kiting case.
TEST(GridSearch, SpinningStationIsPoorlyDetermined) {
  Designed kite = designedStation(20, -12, true);
  Designed spin = designedStation(20, -12, false);
  auto contrast = [](const Designed& d) {
    const StationReduction red = reduceStation(d.cast, 0.0, d.nav, d.sadcp, ReductionSettings());
    EXPECT_TRUE(red.ok) << red.reason;
    const VirtualCast* m = &red.cast[2];
    return gridContrast(stationErrorGrid({m}, 80, 4));
  };
  const double ck = contrast(kite), cs = contrast(spin);
  EXPECT_GT(ck, 0.01);
  EXPECT_LT(cs, 0.25 * ck) << "spin " << cs << " kite " << ck;
}

TEST(GridSearch, RunningMeanAveragesNeighbours) {
  // three stations whose own minima differ; the running mean over 3 picks the
  // minimum of the summed grids
  std::vector<ErrorGrid> g(3);
  const double mins[3][2] = {{-40, 0}, {0, 0}, {40, 0}};
  for (int s = 0; s < 3; ++s) {
    g[s].range_deg = 80;
    g[s].step_deg = 4;
    g[s].n = 41;
    g[s].error.resize(41 * 41);
    for (int i = 0; i < 41; ++i)
      for (int k = 0; k < 41; ++k)
        g[s].error[i * 41 + k] = std::hypot(g[s].a(i) - mins[s][0], g[s].b(k) - mins[s][1]) *
                                 (s == 1 ? 3.0 : 1.0);
  }
  std::vector<double> a, b;
  runningMeanMinimum({&g[0], &g[1], &g[2]}, 3, &a, &b);
  EXPECT_DOUBLE_EQ(a[1], 0);  // middle: summed grid minimum at the heavy one
  EXPECT_DOUBLE_EQ(b[1], 0);
  runningMeanMinimum({&g[0], &g[1], &g[2]}, 1, &a, &b);
  EXPECT_DOUBLE_EQ(a[0], -40);
  EXPECT_DOUBLE_EQ(a[2], 40);
}
