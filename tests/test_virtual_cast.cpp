#include <gtest/gtest.h>

#include <random>

#include "compasscal/core/conventions.h"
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
