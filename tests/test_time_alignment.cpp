// LADCP <-> CTD lag by vertical-velocity correlation, on synthetic series
// with a known (closed-form) lag and on the real WS1501 CTD record.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "compasscal/core/conventions.h"
#include "compasscal/io/ctd_cnv.h"
#include "compasscal/core/ladcp_cast.h"
#include "compasscal/core/pressure_depth.h"
#include "compasscal/reduce/time_alignment.h"

namespace compasscal {
namespace {

constexpr double kT0 = 1421129274.0;  // 2015-01-13T06:07:54Z
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Package depth (m, down) at CTD time t: a 600 m cast lasting 2000 s plus
// ship heave, a sum of incommensurate periods (so no lag within +-60 s
// aliases the true one).  dzdt is its exact derivative.
struct Wave { double amp, period, phase; };
const Wave kHeave[] = {{0.30, 5.3, 0.0}, {0.45, 7.1, 1.0}, {0.25, 9.7, 2.1}, {0.20, 12.9, 0.4}, {0.15, 17.3, 2.9}};
double z(double t) {
  const double s = t - kT0;
  double h = 0;
  for (const Wave& w : kHeave) h += w.amp * std::sin(2.0 * kPi * s / w.period + w.phase);
  return 300.0 * (1.0 - std::cos(2.0 * kPi * s / 2000.0)) + h;
}
double dzdt(double t) {
  const double s = t - kT0;
  double h = 0;
  for (const Wave& w : kHeave) h += w.amp * (2.0 * kPi / w.period) * std::cos(2.0 * kPi * s / w.period + w.phase);
  return 300.0 * (2.0 * kPi / 2000.0) * std::sin(2.0 * kPi * s / 2000.0) + h;
}

struct Series {
  std::vector<double> ctd_t, ctd_z, ladcp_t, ladcp_w;
};

// CTD at 1 Hz; LADCP ensembles every 1.13 s on its own clock, the instant
// stamped t_l having happened at CTD time t_l + lag (t_ctd = t_ladcp + lag).
Series makeSeries(double lag, double noise = 0.0, unsigned seed = 1) {
  Series s;
  for (int k = 0; k <= 2000; ++k) {
    s.ctd_t.push_back(kT0 + k);
    s.ctd_z.push_back(z(kT0 + k));
  }
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int j = 0; j * 1.13 < 2000.0; ++j) {
    const double tl = kT0 + 0.4 + 1.13 * j;
    s.ladcp_t.push_back(tl);
    s.ladcp_w.push_back(dzdt(tl + lag) + noise * n(rng));
  }
  return s;
}

TEST(TimeAlignment, RecoversIntegerLag) {
  const Series s = makeSeries(17.0);
  const LagEstimate e = estimateLadcpCtdLag(s.ladcp_t, s.ladcp_w, s.ctd_t, s.ctd_z);
  EXPECT_DOUBLE_EQ(e.grid_lag_s, 17.0);
  EXPECT_NEAR(e.lag_s, 17.0, 0.05);
  EXPECT_GT(e.correlation, 0.99);
  EXPECT_FALSE(e.at_edge);
  EXPECT_EQ(e.lags.size(), 121u);  // -60..60 s at the 1 s CTD scan interval
  EXPECT_DOUBLE_EQ(e.lags.front(), -60.0);
  EXPECT_GT(e.overlap, 1700u);
}

TEST(TimeAlignment, RecoversFractionalNegativeLag) {
  // The provenance of the real cast reports about -1 s; use -1.4 s here.
  const Series s = makeSeries(-1.4);
  const LagEstimate e = estimateLadcpCtdLag(s.ladcp_t, s.ladcp_w, s.ctd_t, s.ctd_z);
  EXPECT_DOUBLE_EQ(e.grid_lag_s, -1.0);
  EXPECT_NEAR(e.lag_s, -1.4, 0.1);
  EXPECT_GT(e.correlation, 0.95);  // at the grid lag, 0.4 s from the truth
}

// Two heads of one package, each w the package's descent rate (dzdt) at
// its own ensembles (the main head's every 1.13 s, the other's every 1.3 s),
// the other head's clock 37.3 s ahead: t_main = t_other +
// L with L = -37.3 s, found to a tenth of a second in +-300 s (the coarse
// grid steps 1.13 s; the fine search a twentieth of that around it).
TEST(TimeAlignment, HeadLagBetweenTwoHeads) {
  const Series s = makeSeries(0.0);
  std::vector<double> other_t, other_w;
  for (int j = 0; 1.3 * j < 1900.0; ++j) {
    const double tau = kT0 + 50.0 + 1.3 * j;  // the main clock's time of the ping
    other_t.push_back(tau + 37.3);             // what the fast clock stamps
    other_w.push_back(dzdt(tau));
  }
  std::vector<double> main_w;  // the main head's w at its own times
  for (double t : s.ladcp_t) main_w.push_back(dzdt(t));
  LagSearchOptions o;
  o.max_lag_s = 300;
  const LagEstimate e = estimateHeadLag(s.ladcp_t, main_w, other_t, other_w, o);
  EXPECT_NEAR(e.lag_s, -37.3, 0.1);
  EXPECT_GT(e.correlation, 0.99);
  EXPECT_FALSE(e.at_edge);
  std::vector<double> back = s.ladcp_t;
  back[10] = back[9];  // the main head's times must increase
  EXPECT_THROW(estimateHeadLag(back, main_w, other_t, other_w, o), std::invalid_argument);
}

TEST(TimeAlignment, SignConventionLadcpClockBehind) {
  // The LADCP clock is 5 s behind the CTD's: an event at CTD time tau is
  // stamped tau - 5 by the LADCP, so t_ctd = t_ladcp + 5 and the lag is +5.
  Series s = makeSeries(0.0);
  for (std::size_t j = 0; j < s.ladcp_t.size(); ++j) {
    const double tau = s.ladcp_t[j];          // true (CTD clock) time of the ensemble
    s.ladcp_w[j] = dzdt(tau);
    s.ladcp_t[j] = tau - 5.0;                 // what the slow LADCP clock stamps
  }
  const LagEstimate e = estimateLadcpCtdLag(s.ladcp_t, s.ladcp_w, s.ctd_t, s.ctd_z);
  EXPECT_NEAR(e.lag_s, 5.0, 0.05);
  // Package depth of the ensembles from the CTD at t + lag is the true depth.
  const auto d = packageDepthAtEnsembles(s.ladcp_t, s.ctd_t, s.ctd_z, e.lag_s);
  for (std::size_t j = 100; j < 200; ++j) EXPECT_NEAR(d[j], z(s.ladcp_t[j] + 5.0), 0.15) << j;
}

TEST(TimeAlignment, RobustToNoiseAndGaps) {
  Series s = makeSeries(3.3, 0.05, 42);
  for (std::size_t j = 300; j < 500; ++j) s.ladcp_w[j] = kNaN;  // a data gap
  for (std::size_t k = 700; k < 720; ++k) s.ctd_z[k] = kNaN;    // bad CTD scans
  const LagEstimate e = estimateLadcpCtdLag(s.ladcp_t, s.ladcp_w, s.ctd_t, s.ctd_z);
  EXPECT_DOUBLE_EQ(e.grid_lag_s, 3.0);
  EXPECT_NEAR(e.lag_s, 3.3, 0.15);
  EXPECT_GT(e.correlation, 0.9);
}

TEST(TimeAlignment, PeakAtEdgeIsFlagged) {
  // A slow 400 s oscillation, true lag 30 s, searched only over +-8 s: the
  // correlation rises all the way to the +8 s edge.
  std::vector<double> ct, cz, lt, lw;
  for (int k = 0; k <= 2000; ++k) {
    ct.push_back(kT0 + k);
    cz.push_back(50.0 * std::sin(2.0 * kPi * k / 400.0));
  }
  for (int j = 0; j < 1700; ++j) {
    lt.push_back(kT0 + 1.13 * j);
    lw.push_back(50.0 * (2.0 * kPi / 400.0) * std::cos(2.0 * kPi * (1.13 * j + 30.0) / 400.0));
  }
  LagSearchOptions o;
  o.max_lag_s = 8.0;
  const LagEstimate e = estimateLadcpCtdLag(lt, lw, ct, cz, o);
  EXPECT_TRUE(e.at_edge);
  EXPECT_DOUBLE_EQ(e.grid_lag_s, 8.0);
  EXPECT_DOUBLE_EQ(e.lag_s, 8.0);  // no refinement at the edge
  o.max_lag_s = 60.0;
  const LagEstimate e2 = estimateLadcpCtdLag(lt, lw, ct, cz, o);
  EXPECT_FALSE(e2.at_edge);
  EXPECT_NEAR(e2.lag_s, 30.0, 0.1);
}

TEST(TimeAlignment, FinerStepThanScans) {
  const Series s = makeSeries(-2.25);
  LagSearchOptions o;
  o.max_lag_s = 10.0;
  o.step_s = 0.25;
  const LagEstimate e = estimateLadcpCtdLag(s.ladcp_t, s.ladcp_w, s.ctd_t, s.ctd_z, o);
  EXPECT_EQ(e.lags.size(), 81u);
  EXPECT_NEAR(e.lag_s, -2.25, 0.1);
}

TEST(TimeAlignment, CtdDescentRateExactForPolynomials) {
  std::vector<double> t, zl, zq;
  for (int k = 0; k < 50; ++k) {
    t.push_back(100.0 + 0.5 * k + (k % 3) * 0.01);  // slightly uneven scans
    zl.push_back(3.0 + 0.8 * t.back());
    zq.push_back(0.02 * (t.back() - 100.0) * (t.back() - 100.0));
  }
  const auto rl = ctdDescentRate(t, zl, 3.0);
  for (double r : rl) EXPECT_NEAR(r, 0.8, 1e-9);  // least-squares slope of a line is exact
  // Quadratic: the centred slope equals the derivative where the window is
  // symmetric; an even-spaced copy makes the window symmetric at interior points.
  std::vector<double> te, ze;
  for (int k = 0; k < 50; ++k) {
    te.push_back(0.5 * k);
    ze.push_back(0.02 * te.back() * te.back());
  }
  const auto rq = ctdDescentRate(te, ze, 3.0);
  for (int k = 3; k < 47; ++k) EXPECT_NEAR(rq[k], 0.04 * te[k], 1e-9) << k;
  // NaN depths are skipped; windows with fewer than 3 finite points give NaN.
  std::vector<double> zn = zl;
  zn[10] = kNaN;
  EXPECT_NEAR(ctdDescentRate(t, zn, 3.0)[10], 0.8, 1e-9);
  const auto r1 = ctdDescentRate(t, zl, 0.6);  // window holds 1-2 scans
  EXPECT_TRUE(std::isnan(r1[5]));
}

TEST(TimeAlignment, PackageDepthInterpolationAndLimits) {
  const std::vector<double> ct{10, 11, 12, 13, 20, 21};
  std::vector<double> cz;
  for (double x : ct) cz.push_back(2.0 + 0.5 * x);
  cz[5] = kNaN;
  const std::vector<double> lt{8.0, 9.5, 10.2, 11.75, 15.0, 19.5, 20.5, 30.0};
  const auto d = packageDepthAtEnsembles(lt, ct, cz, 0.5, 5.0);
  EXPECT_TRUE(std::isnan(d[0]));                      // 8.5: before the CTD record
  EXPECT_DOUBLE_EQ(d[1], 2.0 + 0.5 * 10.0);           // 10.0: exactly a scan
  EXPECT_DOUBLE_EQ(d[2], 2.0 + 0.5 * 10.7);
  EXPECT_DOUBLE_EQ(d[3], 2.0 + 0.5 * 12.25);
  EXPECT_TRUE(std::isnan(d[4]));                      // 15.5: scans 13 and 20 are 7 s apart
  EXPECT_DOUBLE_EQ(d[5], 2.0 + 0.5 * 20.0);
  EXPECT_TRUE(std::isnan(d[6]));                      // 21.0: a NaN CTD depth
  EXPECT_TRUE(std::isnan(d[7]));                      // after the record
}

TEST(TimeAlignment, LadcpDescentRateIsMedianOverGoodBins) {
  LadcpCast c;
  c.time = {0, 1, 2, 3};
  c.bin_distance = {8, 16, 24, 32};
  c.w = {0.5, 0.7, 0.6, kNaN,     // median of 3 -> 0.6
         -0.2, -0.4, -0.1, -0.3,  // median of 4 -> (-0.3 + -0.2)/2
         kNaN, kNaN, kNaN, kNaN,  // none
         1.0, kNaN, kNaN, 5.0};   // (1 + 5)/2
  const auto r = ladcpDescentRate(c);
  ASSERT_EQ(r.size(), 4u);
  EXPECT_DOUBLE_EQ(r[0], 0.6);
  EXPECT_DOUBLE_EQ(r[1], -0.25);
  EXPECT_TRUE(std::isnan(r[2]));
  EXPECT_DOUBLE_EQ(r[3], 3.0);
  c.w.pop_back();
  EXPECT_THROW(ladcpDescentRate(c), std::invalid_argument);
}

TEST(TimeAlignment, BadInput) {
  const Series s = makeSeries(0.0);
  std::vector<double> short_w(s.ladcp_w.begin(), s.ladcp_w.end() - 1);
  EXPECT_THROW(estimateLadcpCtdLag(s.ladcp_t, short_w, s.ctd_t, s.ctd_z), std::invalid_argument);
  std::vector<double> bad_t = s.ctd_t;
  bad_t[100] = bad_t[99];
  EXPECT_THROW(estimateLadcpCtdLag(s.ladcp_t, s.ladcp_w, bad_t, s.ctd_z), std::invalid_argument);
  EXPECT_THROW(packageDepthAtEnsembles(s.ladcp_t, bad_t, s.ctd_z, 0.0), std::invalid_argument);
  LagSearchOptions o;
  o.max_lag_s = -1;
  EXPECT_THROW(estimateLadcpCtdLag(s.ladcp_t, s.ladcp_w, s.ctd_t, s.ctd_z, o), std::invalid_argument);
  // Clocks a day apart: nothing overlaps.
  std::vector<double> far_t = s.ladcp_t;
  for (double& x : far_t) x += 86400.0;
  EXPECT_THROW(estimateLadcpCtdLag(far_t, s.ladcp_w, s.ctd_t, s.ctd_z), std::runtime_error);
  EXPECT_THROW(ctdDescentRate(s.ctd_t, s.ctd_z, 0.0), std::invalid_argument);
}

// The real WS1501 CTD record (1 Hz, heave visible): a pseudo-LADCP series
// made from its own descent rate, stamped with a known clock offset.  This
// checks that the real heave gives one sharp, unambiguous peak; the real
// LADCP lag needs the PD0 reader and is not tested here.
TEST(TimeAlignment, RealCtdRecordWithKnownOffset) {
  const std::string path = COMPASSCAL_SOURCE_DIR "/../shared/data/ladcp/WS1501_time_004.cnv";
  if (!std::ifstream(path)) GTEST_SKIP() << "real data not found: " << path;
  const CtdCast c = readCtdCnv(path);
  const std::vector<double> depth = depthFromPressureUnesco1983(c.pressure_dbar, c.lat);
  const std::vector<double> w = ctdDescentRate(c.time, depth, 3.0);
  // Real descent: the deepest point 634.6 m (639.953 dbar) is reached at mid-cast.
  double zmax = 0;
  for (double x : depth) zmax = std::max(zmax, x);
  EXPECT_NEAR(zmax, depthFromPressureUnesco1983(639.953, c.lat), 1e-9);
  const double true_lag = -1.3;
  std::vector<double> lt, lw;
  for (double t = c.time.front() + 5.0; t < c.time.back() - 5.0; t += 1.17) {
    // LADCP stamp t, CTD time t + lag: linear interpolation of the CTD rate.
    const double tc = t + true_lag;
    const auto it = std::lower_bound(c.time.begin(), c.time.end(), tc);
    const std::size_t b = static_cast<std::size_t>(it - c.time.begin());
    const double f = (tc - c.time[b - 1]) / (c.time[b] - c.time[b - 1]);
    lt.push_back(t);
    lw.push_back(w[b - 1] + f * (w[b] - w[b - 1]));
  }
  const LagEstimate e = estimateLadcpCtdLag(lt, lw, c.time, depth);
  EXPECT_NEAR(e.lag_s, true_lag, 0.2);
  EXPECT_DOUBLE_EQ(e.grid_lag_s, -1.0);
  EXPECT_GT(e.correlation, 0.99);
  // The peak is unique: every lag 3 s or more away correlates clearly less.
  for (std::size_t i = 0; i < e.lags.size(); ++i)
    if (std::fabs(e.lags[i] - e.grid_lag_s) >= 3.0) {
      EXPECT_LT(e.correlations[i], e.correlation - 0.05) << e.lags[i];
    }
}

}  // namespace
}  // namespace compasscal

// Pressure spikes: single and double scans far off the descent are set NaN
// and counted; the descent itself, a heave of 3 m at 8 s and the NaNs
// already there are left alone (closed form: a 1 m/s descent).
TEST(TimeAlignment, RemoveDepthSpikesLeavesTheMotionAlone) {
  std::vector<double> t, z;
  for (int i = 0; i < 600; ++i) {
    t.push_back(i * 0.5);
    z.push_back(1.0 * t.back() + 3.0 * std::sin(2 * M_PI * t.back() / 8.0));
  }
  z[100] = 9999.0;                  // a single-scan spike
  z[300] = z[301] = -50.0;          // a two-scan spike
  z[400] = NAN;                     // a bad scan already
  std::vector<double> d = z;
  EXPECT_EQ(compasscal::removeDepthSpikes(t, &d), 3u);
  for (std::size_t i = 0; i < z.size(); ++i) {
    const bool spike = i == 100 || i == 300 || i == 301 || i == 400;
    if (spike) EXPECT_TRUE(std::isnan(d[i])) << i;
    else EXPECT_EQ(d[i], z[i]) << i;
  }
  // a clean record loses nothing
  std::vector<double> clean(z.size());
  for (std::size_t i = 0; i < z.size(); ++i) clean[i] = 1.0 * t[i] + 3.0 * std::sin(2 * M_PI * t[i] / 8.0);
  std::vector<double> c = clean;
  EXPECT_EQ(compasscal::removeDepthSpikes(t, &c), 0u);
  EXPECT_EQ(c, clean);
  std::vector<double> bad_t = t;
  bad_t[5] = bad_t[4];
  EXPECT_THROW(compasscal::removeDepthSpikes(bad_t, &c), std::invalid_argument);
}
