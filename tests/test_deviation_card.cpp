// The deviation card (deviation_card.h): its exact error against the
// simulator's compass physics and its identifiable parameters; the card
// fits against the simulator's truth.  (The five-term card through the
// moments: test_virtual_cast.cpp.)
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "compasscal/core/conventions.h"
#include "compasscal/core/deviation_card.h"
#include "compasscal/core/heading_model.h"
#include "compasscal/simulate/simulator.h"

using namespace compasscal;

// The identifiable card (c, b*, E*) of any (S, b, mounting) gives exactly the
// error of the simulator's compass: the trace and the antisymmetric part of
// S are absorbed as the derivation in deviation_card.h says.
TEST(DeviationCard, ExactErrorMatchesCompassPhysics) {
  std::mt19937 gen(17);
  std::uniform_real_distribution<double> U(0, 1);
  double worst = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const double H = 12000 + 20000 * U(gen);
    double S[4];
    for (double& e : S) e = 0.3 * (U(gen) - 0.5);
    const double q = 0.6 * U(gen), phi = 2 * kPi * U(gen);
    const double bf = q * H * std::cos(phi), br = q * H * std::sin(phi);
    const double mount = 40 * (U(gen) - 0.5);
    const DeviationCard c = deviationCardFromPhysics(S, bf, br, mount);
    const HeadingModel m =
        HeadingModel::deviationCard(c.constant_deg, c.bf_nT, c.br_nT, c.soft_diag, c.soft_off, H);
    if (!m.valid()) continue;
    for (int h = 0; h < 8; ++h) {
      const double actual = 360 * U(gen);
      const double meas = cardCompassReading(actual, S, bf, br, H, mount);
      const double err = std::fabs(wrap180(m.correction(meas) - (actual - meas)));
      worst = std::max(worst, err);
    }
  }
  EXPECT_LT(worst, 1e-8);  // deg
}

// Without soft iron the card is the hard-iron asin; to first order the soft
// iron is the second harmonic so cos 2θ + sd sin 2θ (radians).
TEST(DeviationCard, ReducesToHardIronAndToTheClassicCard) {
  const double H = 21000;
  const HeadingModel card = HeadingModel::deviationCard(2.5, 3000, -1500, 0, 0, H);
  const HeadingModel hi = HeadingModel::hardIron(3000, -1500, H);
  for (double t = 0; t < 360; t += 7.5)
    EXPECT_NEAR(card.correction(t), 2.5 + hi.correction(t), 1e-10) << t;
  const double sd = 0.004, so = -0.003;
  const HeadingModel soft = HeadingModel::deviationCard(0, 0, 0, sd, so, H);
  for (double t = 0; t < 360; t += 7.5) {
    const double th = t * kDegToRad;
    const double first = (so * std::cos(2 * th) + sd * std::sin(2 * th)) * kRadToDeg;
    EXPECT_NEAR(soft.correction(t), first, 2e-3) << t;  // O(e^2) ~ 1e-3 deg
  }
  // a field the soft iron lets reach H is refused
  EXPECT_FALSE(HeadingModel::deviationCard(0, 0.99 * H, 0, -0.05, 0, H).valid());
  EXPECT_TRUE(HeadingModel::deviationCard(0, 0.99 * H, 0, 0.05, 0, H).valid());
}

