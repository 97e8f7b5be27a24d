#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "compasscal/core/conventions.h"
#include "compasscal/core/heading_model.h"
#include "compasscal/simulate/simulator.h"

using namespace compasscal;

// The exact hard-iron form (docs/design.md §2) against the compass physics of the
// simulator (the field added in package axes, heading from atan2).
TEST(HeadingModel, HardIronMatchesCompassPhysics) {
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> U(0, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const double H = 12000 + 20000 * U(gen);
    const double q = 0.95 * U(gen);
    const double phi = 2 * kPi * U(gen);
    const double bf = q * H * std::cos(phi), br = q * H * std::sin(phi);
    const HeadingModel m = HeadingModel::hardIron(bf, br, H);
    ASSERT_TRUE(m.valid());
    const double actual = 360 * U(gen);
    const double meas = compassReading(actual, bf, br, H);
    const double c_true = wrap180(actual - meas);
    EXPECT_NEAR(m.correction(meas), c_true, 1e-9) << "q=" << q;
  }
}

TEST(HeadingModel, StrongFieldIsRefused) {
  const HeadingModel m = HeadingModel::hardIron(15000, 10000, 17000);
  EXPECT_FALSE(m.valid());
  EXPECT_TRUE(std::isnan(m.correction(10)));
}

TEST(HeadingModel, SinusoidHarmonicIsItself) {
  double a, b;
  firstHarmonic(HeadingModel::sinusoid(12.5, -33.0), &a, &b);
  EXPECT_NEAR(a, 12.5, 1e-9);
  EXPECT_NEAR(b, -33.0, 1e-9);
  double amp, ph;
  amplitudePhase(3, 4, &amp, &ph);
  EXPECT_DOUBLE_EQ(amp, 5);
  EXPECT_NEAR(ph, std::atan2(4, 3) * kRadToDeg, 1e-12);
}

// To first order the hard-iron error is the sinusoid a = b_r/H, b = b_f/H
// (radians); the sinusoid's error grows as q^3/6 (docs/design.md §2).
TEST(HeadingModel, HardIronFirstOrderIsPaperSinusoid) {
  const double H = 20000, bf = 400, br = -300;
  double a, b;
  firstHarmonic(HeadingModel::hardIron(bf, br, H), &a, &b);
  EXPECT_NEAR(a, br / H * kRadToDeg, 1e-3);
  EXPECT_NEAR(b, bf / H * kRadToDeg, 1e-3);
  // at q = 0.8 the peak difference between asin and the sinusoid is ~7 deg
  const HeadingModel strong = HeadingModel::hardIron(0.8 * H, 0, H);
  const double peak = strong.correction(90.0);
  EXPECT_NEAR(peak - 0.8 * kRadToDeg, 7.28, 0.05);
}

TEST(HeadingModel, SinusoidCompassReadingInverts) {
  for (double act = 0; act < 360; act += 7.3) {
    const double m = sinusoidCompassReading(act, 20, -35);
    const double c = 20 * std::cos(m * kDegToRad) - 35 * std::sin(m * kDegToRad);
    EXPECT_NEAR(wrap180(m + c - act), 0, 1e-9);
  }
  EXPECT_THROW(sinusoidCompassReading(0, 50, 40), std::invalid_argument);
}
