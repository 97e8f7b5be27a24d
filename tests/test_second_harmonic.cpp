// The heading oscillation's second harmonic pooled per segment
// (reduce/second_harmonic_pool.h) and the run's choice of evidence with it
// (reduction.oscillation_harmonics auto; docs/design.md §3).
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <string>
#include <vector>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/reduce/second_harmonic_pool.h"
#include "compasscal/simulate/simulator.h"
#include "fixtures.h"

using namespace compasscal;

namespace {

HeadingOscillation evidence(double a2, double b2, double saa, double sab, double sbb) {
  HeadingOscillation h;
  h.ok = true;
  h.second_regressed = true;
  h.second_a_deg = a2;
  h.second_b_deg = b2;
  h.second_cov[0] = saa;
  h.second_cov[1] = sab;
  h.second_cov[2] = sbb;
  return h;
}

std::vector<const HeadingOscillation*> pointers(const std::vector<HeadingOscillation>& v) {
  std::vector<const HeadingOscillation*> p;
  for (const auto& h : v) p.push_back(&h);
  return p;
}

}  // namespace

// Stations that agree within their sigmas pool to the information-weighted
// mean, its covariance the inverse of the summed information (closed form).
TEST(SecondHarmonicPool, AgreeingStationsPoolToTheWeightedMean) {
  const std::vector<HeadingOscillation> v = {evidence(2.0, -1.0, 1.0, 0.2, 0.5),
                                             evidence(1.5, -0.5, 0.5, -0.1, 1.0),
                                             evidence(2.5, -1.2, 2.0, 0.0, 2.0)};
  Eigen::Matrix2d I = Eigen::Matrix2d::Zero();
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  for (const auto& h : v) {
    Eigen::Matrix2d C;
    C << h.second_cov[0], h.second_cov[1], h.second_cov[1], h.second_cov[2];
    I += C.inverse();
    g += C.inverse() * Eigen::Vector2d(h.second_a_deg, h.second_b_deg);
  }
  const Eigen::Vector2d m = I.inverse() * g;
  const SecondHarmonicPool P = poolSecondHarmonic(pointers(v));
  EXPECT_EQ(P.stations, 3);
  EXPECT_NEAR(P.a2_deg, m(0), 1e-12);
  EXPECT_NEAR(P.b2_deg, m(1), 1e-12);
  EXPECT_NEAR(P.a2_sd_deg, std::sqrt(I.inverse()(0, 0)), 1e-12);
  EXPECT_NEAR(P.b2_sd_deg, std::sqrt(I.inverse()(1, 1)), 1e-12);
  EXPECT_NEAR(P.chi2, m.dot(I * m), 1e-9);
  EXPECT_EQ(P.present, P.chi2 >= kSecondHarmonicChi2);
  EXPECT_TRUE(P.present);  // about 2.1 deg at 0.45 deg sigma
}

// One confident station far from the rest (its flow turned with the
// package) cannot make a second harmonic alone: its weight is bounded.
TEST(SecondHarmonicPool, OneConfidentOutlierCannotCarryTheTest) {
  std::vector<HeadingOscillation> v;
  for (int k = 0; k < 20; ++k) v.push_back(evidence(0.1 * ((k % 5) - 2), 0.1 * ((k % 3) - 1), 1, 0, 1));
  const SecondHarmonicPool clean = poolSecondHarmonic(pointers(v));
  EXPECT_FALSE(clean.present);
  v.push_back(evidence(30, -30, 0.25, 0, 0.25));  // 120 sigma from zero on its own
  const SecondHarmonicPool P = poolSecondHarmonic(pointers(v));
  EXPECT_EQ(P.stations, 21);
  EXPECT_FALSE(P.present) << P.chi2;
  EXPECT_LT(std::hypot(P.a2_deg, P.b2_deg), 1.0);
}

// Evidence without the second harmonic, or not ok, is left out; none left
// gives no pool.
TEST(SecondHarmonicPool, EvidenceWithoutItIsLeftOut) {
  std::vector<HeadingOscillation> v = {evidence(5, 5, 1, 0, 1), evidence(5, 5, 1, 0, 1)};
  v[0].second_regressed = false;
  v[1].ok = false;
  const SecondHarmonicPool P = poolSecondHarmonic(pointers(v));
  EXPECT_EQ(P.stations, 0);
  EXPECT_FALSE(P.present);
  EXPECT_TRUE(std::isnan(P.a2_sd_deg));
}

namespace {

/// A spinning cruise of one compass, with soft iron or without.
CruiseConfig spinningCruise(bool soft_iron) {
  const std::string text =
      std::string("scenario: spin\nseed: 21\nstart_time: 2001-05-01T00:00:00Z\n"
                  "station_interval_h: 3\ntrack: [[50, -30], [52, -32]]\n"
                  "magnetic: {horizontal_field_nT: 18000, declination_deg: -12.5}\n"
                  "compasses:\n"
                  "  - {name: C1, stations: 24, spurious_field_nT: {forward: [6000, 6000], "
                  "starboard: [-4000, -4000]}") +
      (soft_iron ? ", soft_iron: {start: [0.10, 0.04, -0.03, -0.08]}, mounting_deg: 3}\n" : "}\n") +
      "cast: {depth_m: [600, 1200], ensemble_s: 2.0, noise_m_s: 0.02, dropout: 0.02}\n"
      "sadcp: {noise_m_s: 0.01}\n"
      "package: {spin_probability_slow: 1, spin_probability_fast: 1}\n"
      "drift: {mean_m_s: 0.4, sd_m_s: 0.1}\n";
  CruiseConfig c;
  c.simulate = true;
  c.scenario = scenarioFromYaml(YAML::Load(text), "spin", ".");
  compasscal_test::withoutModelChoice(&c);
  return c;
}

}  // namespace

// With auto (the default) the run takes the evidence with the second
// harmonic in a segment whose compass has soft iron, its pooled estimate
// the simulator's within 3 sigma, and keeps the first harmonic's where the
// compass has hard iron only (its stations' evidence then as reduced).
TEST(SecondHarmonicPool, TheRunTakesItWhereTheCompassHasSoftIron) {
  const CruiseResult soft = runCruise(spinningCruise(true), RunOptions());
  ASSERT_EQ(soft.second_harmonic.size(), 1u);
  const SecondHarmonicPool& P = soft.second_harmonic[0];
  EXPECT_TRUE(P.present) << P.chi2;
  const TruthRow& t = soft.stations[0].truth;
  EXPECT_NEAR(P.a2_deg, t.a2_deg, 3 * P.a2_sd_deg + 0.2);
  EXPECT_NEAR(P.b2_deg, t.b2_deg, 3 * P.b2_sd_deg + 0.2);
  int regressed = 0;
  for (const StationResult& st : soft.stations) regressed += st.reduction.oscillation.second_regressed;
  EXPECT_GE(regressed, 15);

  const CruiseResult hard = runCruise(spinningCruise(false), RunOptions());
  ASSERT_EQ(hard.second_harmonic.size(), 1u);
  EXPECT_FALSE(hard.second_harmonic[0].present) << hard.second_harmonic[0].chi2;
  EXPECT_GE(hard.second_harmonic[0].stations, 15);
  for (const StationResult& st : hard.stations) EXPECT_FALSE(st.reduction.oscillation.second_regressed);
}
