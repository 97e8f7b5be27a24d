#include <gtest/gtest.h>

#include <random>

#include "compasscal/core/conventions.h"
#include "compasscal/reduce/cast_correlation.h"
#include "compasscal/reduce/virtual_cast.h"

using namespace compasscal;

namespace {
VirtualCast randomCast(unsigned seed, int J) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(0, 360);
  VirtualCast vc;
  vc.drift = {0.3, -0.1};
  for (int j = 0; j < J; ++j) {
    vc.heading_deg.push_back(U(gen));
    vc.weight.push_back(Complex(N(gen), N(gen)) * (1.0 / J));
  }
  vc.compress();
  return vc;
}
}  // namespace

// Jacobi-Anger through the moments equals the direct sum over ensembles.
TEST(VirtualCast, CompressedMatchesDirectSum) {
  const VirtualCast vc = randomCast(11, 3000);
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> U(-80, 80);
  double worst = 0;
  for (int k = 0; k < 300; ++k) {
    const double a = U(gen), b = U(gen);
    const Complex d = vc.evaluate(HeadingModel::sinusoid(a, b));
    const Complex c = vc.evaluateSinusoid(a, b);
    worst = std::max(worst, std::abs(d - c));
  }
  EXPECT_LT(worst, 1e-6);  // m/s; in practice ~1e-15
  EXPECT_LT(worst, 1e-12);
  // extreme amplitudes still inside the documented range (170 deg)
  EXPECT_NEAR(std::abs(vc.evaluate(HeadingModel::sinusoid(120, -110)) -
                       vc.evaluateSinusoid(120, -110)), 0, 1e-9);
}

TEST(VirtualCast, ConstantIsExact) {
  const VirtualCast vc = randomCast(2, 100);
  for (double c : {-170.0, -3.0, 0.0, 45.0})
    EXPECT_NEAR(std::abs(vc.evaluate(HeadingModel::constant(c)) - vc.evaluateConstant(c)), 0,
                1e-14);
  EXPECT_NEAR(std::abs(vc.evaluateSinusoid(0, 0) - vc.evaluateConstant(0)), 0, 1e-14);
}

// The first-order information about (a, b) at zero against its closed
// form: a kiting cast (every ensemble at one heading) pins one direction
// only; two kiting casts at 0 and 90 deg pin both with sigma_v / |w| rad; a
// uniform spin pins nothing (its mean sees (a, b) only through J_0).
TEST(VirtualCast, FirstOrderInformationClosedForm) {
  auto kite = [](double heading_deg, Complex w, double sigma) {
    VirtualCast c;
    c.heading_deg = {heading_deg, heading_deg};
    c.weight = {0.5 * w, 0.5 * w};
    c.sadcp_sigma = sigma;
    return c;
  };
  double F[3] = {0, 0, 0};
  addFirstOrderInformation(kite(30, Complex(0.3, 0.4), 0.02), F);
  EXPECT_TRUE(std::isinf(firstOrderSigmaDeg(F)));
  // along the kite heading's direction (cos 30, sin 30): |w|^2 / sigma^2 per rad^2
  const double c = std::cos(30 * kDegToRad), sn = std::sin(30 * kDegToRad);
  const double along = F[0] * c * c + 2 * F[1] * c * sn + F[2] * sn * sn;
  EXPECT_NEAR(along, 0.25 / 0.0004 * kDegToRad * kDegToRad, 1e-9);
  double G[3] = {0, 0, 0};
  addFirstOrderInformation(kite(0, Complex(0.5, 0), 0.02), G);
  addFirstOrderInformation(kite(90, Complex(0, -0.5), 0.02), G);
  EXPECT_NEAR(firstOrderSigmaDeg(G), 0.02 / 0.5 * kRadToDeg, 1e-9);
  // a compressed cast gives the same through its first moments
  VirtualCast k = kite(30, Complex(0.3, 0.4), 0.02);
  k.compress();
  double K[3] = {0, 0, 0};
  addFirstOrderInformation(k, K);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(K[i], F[i], 1e-9 * (F[0] + F[2]));
  VirtualCast spin;
  spin.sadcp_sigma = 0.02;
  for (int k = 0; k < 360; ++k) {
    spin.heading_deg.push_back(k);
    spin.weight.push_back(Complex(0.4, 0.1) / 360.0);
  }
  double S[3] = {0, 0, 0};
  addFirstOrderInformation(spin, S);
  EXPECT_GT(firstOrderSigmaDeg(S), 1e4);
  // a cast without SADCP adds nothing
  VirtualCast none = kite(0, Complex(1, 0), 0);
  double Z[3] = {0, 0, 0};
  addFirstOrderInformation(none, Z);
  EXPECT_EQ(Z[0] + Z[1] + Z[2], 0.0);
}

TEST(VirtualCast, WindowNames) {
  EXPECT_EQ(windowFromName("down"), CastWindow::kDown);
  EXPECT_STREQ(windowName(CastWindow::kUp), "up");
  EXPECT_THROW(windowFromName("sideways"), std::invalid_argument);
}

// The five-term card through the moments (two Jacobi-Anger series
// convolved) equals the ensemble-by-ensemble sum, up to large first
// harmonics; beyond the moments' reach the evaluation falls back to the
// direct sum (equal by construction, still checked).
TEST(DeviationCard, FiveTermMomentsMatchDirectSum) {
  const VirtualCast vc = randomCast(23, 2500);
  std::mt19937 gen(9);
  std::uniform_real_distribution<double> U(-1, 1);
  double worst = 0;
  int through_moments = 0;
  for (int k = 0; k < 300; ++k) {
    const double c = 30 * U(gen), a = 45 * U(gen), b = 45 * U(gen);
    const double a2 = 8 * U(gen), b2 = 8 * U(gen);
    const Complex d = vc.evaluate(HeadingModel::fiveTerm(c, a, b, a2, b2));
    const Complex m = vc.evaluateFiveTerm(c, a, b, a2, b2);
    worst = std::max(worst, std::abs(d - m));
    FiveTermBasis<double> basis;
    through_moments += basis.build(c * kDegToRad, a * kDegToRad, b * kDegToRad,
                                   a2 * kDegToRad, b2 * kDegToRad);
  }
  EXPECT_LT(worst, 1e-12);       // m/s
  EXPECT_GT(through_moments, 200);  // most of them by the moments
  // pure first harmonic: the sinusoid's evaluation; pure constant: exact
  EXPECT_NEAR(std::abs(vc.evaluateFiveTerm(0, 20, -10, 0, 0) - vc.evaluateSinusoid(20, -10)), 0,
              1e-13);
  EXPECT_NEAR(std::abs(vc.evaluateFiveTerm(7, 0, 0, 0, 0) - vc.evaluateConstant(7)), 0, 1e-13);
}

// ---- the casts' correlation (cast_correlation.h) ----------------------------

namespace {

/// n stations' normalised misfits drawn with covariance A (per real
/// component), every cast present.
std::vector<CastMisfitSample> correlatedMisfits(const double A[3][3], int n, unsigned seed) {
  // Cholesky of A by hand (3x3), so the draw does not share the estimator's code
  double L[3][3] = {};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j <= i; ++j) {
      double s = A[i][j];
      for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k];
      L[i][j] = i == j ? std::sqrt(s) : s / L[j][j];
    }
  std::mt19937 gen(seed);
  std::normal_distribution<double> N(0, 1);
  std::vector<CastMisfitSample> out(n);
  for (auto& s : out) {
    double zr[3], zi[3];
    for (int i = 0; i < 3; ++i) zr[i] = N(gen), zi[i] = N(gen);
    for (int i = 0; i < 3; ++i) {
      double re = 0, im = 0;
      for (int k = 0; k <= i; ++k) re += L[i][k] * zr[k], im += L[i][k] * zi[k];
      s.misfit[i] = Complex(re, im);
      s.present[i] = true;
    }
  }
  return out;
}

}  // namespace

// The pooled estimate recovers a known covariance: correlations and the
// variances relative to their mean (the overall level is the noise scale's).
TEST(CastCorrelation, EstimateRecoversAKnownCovariance) {
  const double A[3][3] = {{3.0, -0.6, 1.5}, {-0.6, 3.0, 1.4}, {1.5, 1.4, 2.0}};
  const CastCorrelation c = estimateCastCorrelation(correlatedMisfits(A, 4000, 3));
  ASSERT_TRUE(c.estimated) << c.note;
  const CastWindow d = CastWindow::kDown, u = CastWindow::kUp, m = CastWindow::kMean;
  EXPECT_NEAR(c.correlation(d, u), -0.6 / 3.0, 0.03);
  EXPECT_NEAR(c.correlation(d, m), 1.5 / std::sqrt(6.0), 0.03);
  EXPECT_NEAR(c.correlation(u, m), 1.4 / std::sqrt(6.0), 0.03);
  EXPECT_NEAR(c.relativeVariance(d), 3.0 / (8.0 / 3), 0.05);
  EXPECT_NEAR(c.relativeVariance(m), 2.0 / (8.0 / 3), 0.05);
  EXPECT_EQ(c.stations[1], 4000);
}

// One station far off does not decide the estimate (its weight is bounded).
TEST(CastCorrelation, AnOutlierStationIsBounded) {
  const double A[3][3] = {{1, 0, 0.5}, {0, 1, 0.5}, {0.5, 0.5, 1}};
  auto samples = correlatedMisfits(A, 200, 4);
  samples[7].misfit = {Complex(300, 0), Complex(-300, 0), Complex(0, 0)};
  const CastCorrelation c = estimateCastCorrelation(samples);
  ASSERT_TRUE(c.estimated);
  EXPECT_NEAR(c.correlation(CastWindow::kDown, CastWindow::kUp), 0.0, 0.15);
}

// Too few stations: nothing estimated, said as a problem; one cast: nothing
// to decorrelate, not a problem.
TEST(CastCorrelation, TooFewStationsOrOneCastLeaveTheCastsIndependent) {
  const double A[3][3] = {{1, 0, 0.5}, {0, 1, 0.5}, {0.5, 0.5, 1}};
  CastCorrelation c = estimateCastCorrelation(correlatedMisfits(A, kCastCorrelationMinStations - 1, 5));
  EXPECT_FALSE(c.estimated);
  EXPECT_TRUE(c.warn);
  EXPECT_NE(c.note.find("7 stations have both"), std::string::npos) << c.note;
  auto one = correlatedMisfits(A, 50, 6);
  for (auto& s : one) s.present = {{false, false, true}};
  c = estimateCastCorrelation(one);
  EXPECT_FALSE(c.estimated);
  EXPECT_FALSE(c.warn);
  EXPECT_EQ(c.shape[0][1], 0.0);
}

// A decorrelated cast is the stated combination of the station's casts for
// any heading model (direct sums, the moments, the second head's place), and
// misfits drawn with the shape's covariance come out independent with the
// casts' stated variances.
TEST(CastCorrelation, DecorrelatedCastsAreTheCombinationAndWhiten) {
  VirtualCast c[3] = {randomCast(21, 300), randomCast(22, 200), randomCast(23, 900)};
  const double sig[3] = {0.02, 0.03, 0.015};
  for (int v = 0; v < 3; ++v) {
    c[v].window = static_cast<CastWindow>(v);
    c[v].sadcp = Complex(0.1 * v, -0.05);
    c[v].sadcp_sigma = sig[v];
  }
  c[2].second_count = 100;  // its last 100 contributors from a second head
  CastCorrelation cc;
  const double A[3][3] = {{1.2, -0.3, 0.6}, {-0.3, 1.1, 0.5}, {0.6, 0.5, 1.0}};
  for (int v = 0; v < 3; ++v)
    for (int w = 0; w < 3; ++w) cc.shape[v][w] = A[v][w];
  const auto d = decorrelateCasts({&c[0], &c[1], &c[2]}, cc);
  ASSERT_EQ(d.size(), 3u);
  // T = inverse Cholesky factor of A by hand: T A T^T = I
  const double l00 = std::sqrt(A[0][0]), l10 = A[1][0] / l00, l20 = A[2][0] / l00;
  const double l11 = std::sqrt(A[1][1] - l10 * l10), l21 = (A[2][1] - l20 * l10) / l11;
  const double l22 = std::sqrt(A[2][2] - l20 * l20 - l21 * l21);
  const double T[3][3] = {{1 / l00, 0, 0},
                          {-l10 / (l00 * l11), 1 / l11, 0},
                          {(l10 * l21 / l11 - l20) / (l00 * l22), -l21 / (l11 * l22), 1 / l22}};
  const HeadingModel models[] = {HeadingModel::sinusoid(12, -7), HeadingModel::hardIron(3000, -2000, 20000),
                                 HeadingModel::fiveTerm(2, 5, -3, 1.5, -1)};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(d[i].window, c[i].window);
    EXPECT_DOUBLE_EQ(d[i].sadcp_sigma, sig[i]);
    for (const HeadingModel& model : models) {
      Complex want(0, 0), want_s(0, 0);
      for (int j = 0; j <= i; ++j) {
        want += sig[i] * T[i][j] / sig[j] * c[j].evaluate(model);
        want_s += sig[i] * T[i][j] / sig[j] * c[j].sadcp;
      }
      EXPECT_NEAR(std::abs(d[i].evaluate(model) - want), 0, 1e-12);
      EXPECT_NEAR(std::abs(d[i].sadcp - want_s), 0, 1e-12);
    }
    EXPECT_NEAR(std::abs(d[i].evaluateSinusoid(12, -7) - d[i].evaluate(models[0])), 0, 1e-10);
  }
  // the second head's contributors are last, and only the mean cast has any
  EXPECT_EQ(d[0].second_count, 0u);
  EXPECT_EQ(d[2].second_count, 100u);
  const auto second = d[2].headMoments(1);
  const auto own = c[2].headMoments(1);
  for (std::size_t n = 0; n < own.size(); ++n)
    EXPECT_NEAR(std::abs(second[n] - sig[2] * T[2][2] / sig[2] * own[n]), 0, 1e-12);
  // noise with the shape's covariance, scaled by sigma_v, is white after it
  std::mt19937 gen(9);
  std::normal_distribution<double> N(0, 1);
  double S[3][3] = {};
  const int draws = 20000;
  for (int k = 0; k < draws; ++k) {
    double z[3] = {N(gen), N(gen), N(gen)}, e[3] = {l00 * z[0], l10 * z[0] + l11 * z[1],
                                                    l20 * z[0] + l21 * z[1] + l22 * z[2]};
    double w[3] = {0, 0, 0};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j <= i; ++j) w[i] += T[i][j] * e[j];  // (sig_i T_ij / sig_j) (sig_j e_j) / sig_i
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) S[i][j] += w[i] * w[j] / draws;
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(S[i][j], i == j ? 1.0 : 0.0, 0.03);
}

// The identity shape (correlation: none) gives exact copies.
TEST(CastCorrelation, IdentityGivesCopies) {
  const VirtualCast c = randomCast(31, 50);
  const auto d = decorrelateCasts({&c}, CastCorrelation{});
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].weight, c.weight);
  EXPECT_EQ(d[0].moments, c.moments);
}
