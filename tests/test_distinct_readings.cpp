// The physical misfits rotate each distinct reading of a station once
// (solvers/joint/hard_iron_rotation.h DistinctReadings), with the weights of
// a cast's contributors at one reading summed first (ReadingTerm): their
// residuals are those of rotating every contributor of every cast, to
// rounding, also with headings shared between casts, 0 against -0 and a NaN
// heading.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "../solvers/joint/deviation_card_misfit.h"
#include "../solvers/joint/hard_iron_rotation.h"

using namespace compasscal;

namespace {

/// Three casts of one station: down and up windows of the mean cast, with
/// headings repeated (every 10 deg), 0 and -0.
std::vector<VirtualCast> stationCasts() {
  std::vector<VirtualCast> c(3);
  for (int j = 0; j < 300; ++j) {
    const double h = j == 7 ? -0.0 : std::fmod(10.0 * j, 360.0);  // 36 headings, and -0
    const Complex w = std::polar(0.01 + 1e-4 * j, 0.21 * j);
    auto add = [&](VirtualCast& v) {
      v.heading_deg.push_back(h);
      v.weight.push_back(w);
    };
    add(c[2]);
    if (j < 100) add(c[0]);
    if (j >= 200) add(c[1]);
  }
  for (int v = 0; v < 3; ++v) {
    c[v].drift = Complex(0.02 * v, -0.01);
    c[v].sadcp = Complex(0.1, -0.05 * v);
    c[v].sadcp_sigma = 0.01 + 0.001 * v;
  }
  return c;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(DistinctReadings, SharedHeadingsOnceEveryContributorMapped) {
  const std::vector<VirtualCast> c = stationCasts();
  const std::vector<const VirtualCast*> casts = {&c[0], &c[1], &c[2]};
  std::vector<HeadingTable> tables;
  for (const auto* v : casts) tables.emplace_back(*v);
  DistinctReadings d;
  d.build(casts, tables);
  EXPECT_LE(d.cos_t.size(), 38u);  // 36 headings and -0 (0 and -0 may not merge), not 500 contributors
  for (std::size_t v = 0; v < 3; ++v) {
    ASSERT_EQ(d.index[v].size(), c[v].weight.size());
    for (std::size_t j = 0; j < c[v].weight.size(); ++j) {
      EXPECT_TRUE(sameBits(d.cos_t[d.index[v][j]], tables[v].cos_t[j]));
      EXPECT_TRUE(sameBits(d.sin_t[d.index[v][j]], tables[v].sin_t[j]));  // -0 kept apart from 0
    }
  }
}

TEST(DistinctReadings, HardIronResidualsAsEveryContributorRotated) {
  const std::vector<VirtualCast> c = stationCasts();
  const std::vector<const VirtualCast*> casts = {&c[0], &c[1], &c[2]};
  HardIronMisfitCore f;
  f.init(casts, 20000, 1.3);
  const double x[2] = {3000, -1500};
  double r[6];
  ASSERT_TRUE(f(x, r));
  for (int v = 0; v < 3; ++v) {
    double re, im;
    ASSERT_TRUE(hardIronCast(c[v], f.headings->tables[v], x[0] / 20000, x[1] / 20000, &re, &im));
    const double w = 1.0 / (1.3 * c[v].sadcp_sigma);
    // the summed weights per reading: the same sum in another order
    EXPECT_NEAR(r[2 * v], (re - c[v].sadcp.real()) * w, 1e-13 * w) << v;
    EXPECT_NEAR(r[2 * v + 1], (im - c[v].sadcp.imag()) * w, 1e-13 * w) << v;
  }
  const double too_strong[2] = {30000, 0};  // |b| >= H: no reading possible
  EXPECT_FALSE(f(too_strong, r));
}

TEST(DistinctReadings, CardResidualsAsEveryContributorRotated) {
  const std::vector<VirtualCast> c = stationCasts();
  const std::vector<const VirtualCast*> casts = {&c[0], &c[1], &c[2]};
  DeviationCardMisfitCore f;
  const double H = 20000;
  f.init(casts, H, 1.0, false, {{1, 1000, 1000, 0.01, 0.01}});
  const double x[5] = {2.0, 3.0, -1.5, 4.0, -2.0};  // c deg, b nT / 1000, soft iron / 100
  double r[6];
  ASSERT_TRUE(f(x, r));
  const double c0 = x[0] * kDegToRad;
  for (int v = 0; v < 3; ++v) {
    double sr = 0, si = 0;
    for (std::size_t j = 0; j < c[v].weight.size(); ++j) {
      double cj, sj;
      ASSERT_TRUE(deviationCardRotation(f.headings->tables[v].cos_t[j], f.headings->tables[v].sin_t[j], 3000 / H,
                                        -1500 / H, 0.04, -0.02, &cj, &sj));
      const Complex& w = c[v].weight[j];
      sr = sr + w.real() * cj + w.imag() * sj;
      si = si + w.imag() * cj - w.real() * sj;
    }
    const double re = c[v].drift.real() + std::cos(c0) * sr + std::sin(c0) * si;
    const double im = c[v].drift.imag() + std::cos(c0) * si - std::sin(c0) * sr;
    const double w = 1.0 / c[v].sadcp_sigma;
    // the summed weights per reading: the same sum in another order
    EXPECT_NEAR(r[2 * v], (re - c[v].sadcp.real()) * w, 1e-13 * w) << v;
    EXPECT_NEAR(r[2 * v + 1], (im - c[v].sadcp.imag()) * w, 1e-13 * w) << v;
  }
}

// The physical misfits' Jacobians by hand (the Jet overloads) against
// Ceres' automatic derivatives of the same residuals (evaluate), at random
// fields, cards and seeds of the Jets' derivative parts.
namespace {

/// At x (P parameters, Jets of N parts): the functor's analytic Jets
/// against its automatic ones (evaluate) and its double residuals.  False
/// where the model cannot give the readings (both must agree on that).
template <int P, int N, typename F>
bool expectAnalyticAsAutomatic(const F& f, const ceres::Jet<double, N>* x, int trial) {
  using J = ceres::Jet<double, N>;
  J ra[6], rb[6];
  const bool ok = f(x, ra);
  EXPECT_EQ(ok, f.evaluate(x, rb));
  if (!ok) return false;
  double xd[P], rd[6];
  for (int i = 0; i < P; ++i) xd[i] = x[i].a;
  EXPECT_TRUE(f(xd, rd));
  double s = 0;  // the largest automatic derivative
  for (int i = 0; i < 6; ++i) s = std::max(s, rb[i].v.cwiseAbs().maxCoeff());
  for (int i = 0; i < 6; ++i) {
    EXPECT_TRUE(sameBits(ra[i].a, rd[i])) << trial;  // as the double functor
    EXPECT_NEAR(ra[i].a, rb[i].a, 1e-12 * (1 + std::fabs(rb[i].a))) << trial;
    for (int k = 0; k < N; ++k) EXPECT_NEAR(ra[i].v[k], rb[i].v[k], 1e-9 * s) << trial << " " << k;
  }
  return true;
}

}  // namespace

TEST(AnalyticJacobian, CardRotationDerivativeAsJets) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  using J = ceres::Jet<double, 4>;
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const double q[4] = {0.6 * u(rng), 0.6 * u(rng), 0.15 * u(rng), 0.15 * u(rng)};
    const double th = 3.2 * u(rng);
    const CardRotationDerivative d(q[0], q[1], q[2], q[3]);
    if (!d.field.valid) continue;
    double c, s, dC[4];
    d.rotation(std::cos(th), std::sin(th), &c, &s, dC);
    const DeviationCardField<J> f(J(q[0], 0), J(q[1], 1), J(q[2], 2), J(q[3], 3));
    J cj, sj;
    f.rotation(std::cos(th), std::sin(th), &cj, &sj);
    EXPECT_NEAR(c, cj.a, 1e-14);
    EXPECT_NEAR(s, sj.a, 1e-14);
    for (int k = 0; k < 4; ++k) {
      const double auto_dC = cj.a * sj.v[k] - sj.a * cj.v[k];
      EXPECT_NEAR(dC[k], auto_dC, 1e-10 * (1 + std::fabs(auto_dC))) << trial << " " << k;
    }
    ++checked;
  }
  EXPECT_GT(checked, 150);
}

TEST(AnalyticJacobian, HardIronMisfitAsAutomaticDerivatives) {
  const std::vector<VirtualCast> c = stationCasts();
  const std::vector<const VirtualCast*> casts = {&c[0], &c[1], &c[2]};
  HardIronMisfitCore f;
  f.init(casts, 20000, 1.3);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  using J = ceres::Jet<double, 3>;  // a seeding other than the identity
  for (int trial = 0; trial < 50; ++trial) {
    J x[2];
    x[0] = J(12000 * u(rng), 0);
    x[1] = J(12000 * u(rng), 1);
    x[0].v[2] = u(rng);
    x[1].v[2] = u(rng);
    expectAnalyticAsAutomatic<2>(f, x, trial);
  }
}

TEST(AnalyticJacobian, PhysicalCardMisfitAsAutomaticDerivatives) {
  const std::vector<VirtualCast> c = stationCasts();
  const std::vector<const VirtualCast*> casts = {&c[0], &c[1], &c[2]};
  DeviationCardMisfitCore f;
  const double H = 20000;
  f.init(casts, H, 1.2, false, {{0.3, 300, 300, 0.002, 0.002}});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  using J = ceres::Jet<double, 5>;
  int checked = 0;
  for (int trial = 0; trial < 60; ++trial) {
    J x[5];
    const double span[5] = {20, 30, 30, 40, 40};  // up to 6 deg, 9000 nT, 0.08
    for (int i = 0; i < 5; ++i) x[i] = J(span[i] * u(rng), i);
    if (!expectAnalyticAsAutomatic<5>(f, x, trial)) continue;
    ++checked;
  }
  EXPECT_GT(checked, 30);
}

// A station's headings prepared once (prepareStationHeadings) give the
// residuals of a preparation per fit, bit for bit; a preparation of other
// casts is not used.
TEST(StationHeadings, SharedPreparationAsOwnAndOthersIgnored) {
  const std::vector<VirtualCast> c = stationCasts();
  const std::vector<const VirtualCast*> casts = {&c[0], &c[1], &c[2]};
  const std::vector<const VirtualCast*> other = {&c[0], &c[1]};
  const auto shared = prepareStationHeadings(casts);
  const auto wrong = prepareStationHeadings(other);
  HardIronMisfitCore own, given, mismatched;
  own.init(casts, 20000, 1.3);
  given.init(casts, 20000, 1.3, shared);
  mismatched.init(casts, 20000, 1.3, wrong);
  EXPECT_EQ(given.headings.get(), shared.get());
  EXPECT_NE(mismatched.headings.get(), wrong.get());
  const double x[2] = {3000, -1500};
  double r0[6], r1[6], r2[6];
  ASSERT_TRUE(own(x, r0));
  ASSERT_TRUE(given(x, r1));
  ASSERT_TRUE(mismatched(x, r2));
  for (int i = 0; i < 6; ++i) {
    EXPECT_TRUE(sameBits(r0[i], r1[i]));
    EXPECT_TRUE(sameBits(r0[i], r2[i]));
  }
  DeviationCardMisfitCore card_own, card_given;
  card_own.init(casts, 20000, 1.0, false, {{1, 1000, 1000, 0.01, 0.01}});
  card_given.init(casts, 20000, 1.0, false, {{1, 1000, 1000, 0.01, 0.01}}, shared);
  const double xc[5] = {2.0, 3.0, -1.5, 4.0, -2.0};
  ASSERT_TRUE(card_own(xc, r0));
  ASSERT_TRUE(card_given(xc, r1));
  for (int i = 0; i < 6; ++i) EXPECT_TRUE(sameBits(r0[i], r1[i]));
}
