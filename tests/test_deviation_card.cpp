// The deviation card (deviation_card.h): its exact error against the
// simulator's compass physics and its identifiable parameters; the card
// fits against the simulator's truth.  (The five-term card through the
// moments: test_virtual_cast.cpp.)
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

#include "compasscal/app/cruise_run.h"
#include "compasscal/app/station_columns.h"
#include "compasscal/io/truth_table.h"
#include "compasscal/simulate/scenario.h"
#include "fixtures.h"

#include "compasscal/core/conventions.h"
#include "compasscal/core/deviation_card.h"
#include "compasscal/core/heading_model.h"
#include "compasscal/simulate/simulator.h"
#include "compasscal/solvers/deviation_card_fit.h"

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


namespace {
/// A short cruise of two compasses with soft iron and mounting offsets
/// (fields constant within a compass), fixed H: fast, and the per-segment
/// card is the true model.
Scenario softIronScenario(unsigned seed) {
  const std::string text =
      "scenario: softiron-small\n"
      "seed: " + std::to_string(seed) + "\n"
      "start_time: 2003-03-01T00:00:00Z\n"
      "station_interval_h: 3\n"
      "track: [[50, -30], [54, -36]]\n"
      "magnetic: {horizontal_field_nT: 17000, declination_deg: -14}\n"
      "compasses:\n"
      "  - {name: A, stations: 30, spurious_field_nT: {forward: [5000, 5000], starboard: "
      "[-2500, -2500]}, soft_iron: {start: [0.07, 0.03, -0.01, -0.06]}, mounting_deg: 3}\n"
      "  - {name: B, stations: 24, spurious_field_nT: {forward: [-1500, -1500], starboard: "
      "[2500, 2500]}, soft_iron: {start: [-0.05, 0.06, 0.02, 0.04]}, mounting_deg: -2.5}\n"
      "cast: {depth_m: [600, 1200], ensemble_s: 2.0, noise_m_s: 0.03, dropout: 0.02}\n"
      "package: {fresh_wire_stations: 20}\n"
      "sadcp: {noise_m_s: 0.01}\n";
  return scenarioFromYaml(YAML::Load(text), "softiron-small", ".");
}
}  // namespace

// A sinusoid compass (ab_deg) mounted off the package's axis: its
// mounting_deg was read and ignored (the same casts as without it).  Now
// the compass reads actual - mounting through its sinusoid, and the truth
// says C = mounting + a cos + b sin: the same package heading, actual =
// theta_M + C(theta_M), comes out of the casts with and without it, and
// truth.csv keeps the constant.
TEST(DeviationCard, SinusoidCompassWithAMountingOffset) {
  auto scenario = [](double mounting) {
    const std::string text =
        "scenario: ab-mounted\nseed: 4242\nstart_time: 2003-03-01T00:00:00Z\n"
        "station_interval_h: 3\ntrack: [[50, -30], [51, -31]]\n"
        "magnetic: {horizontal_field_nT: 17000, declination_deg: -14}\n"
        "compasses:\n  - {name: A, stations: 3, ab_deg: {a: [6, 6], b: [-4, -4]}, mounting_deg: " +
        std::to_string(mounting) + "}\ncast: {depth_m: [300, 400], ensemble_s: 2.0}\n";
    return scenarioFromYaml(YAML::Load(text), "ab-mounted", ".");
  };
  const SimulatedCruise plain = simulateCruise(scenario(0)), mounted = simulateCruise(scenario(7));
  ASSERT_EQ(plain.stations.size(), mounted.stations.size());
  for (std::size_t k = 0; k < plain.stations.size(); ++k) {
    const LadcpCast& a = plain.stations[k].cast;
    const LadcpCast& b = mounted.stations[k].cast;
    ASSERT_EQ(a.heading.size(), b.heading.size());
    const HeadingModel ca = plain.truth[k].model(), cb = mounted.truth[k].model();
    EXPECT_EQ(cb.kind, HeadingModelKind::kFiveTerm);
    EXPECT_DOUBLE_EQ(mounted.truth[k].c0_deg, 7.0);
    double worst = 0, moved = 0;
    for (std::size_t j = 0; j < a.heading.size(); ++j) {
      const double actual_a = a.heading[j] + ca.correction(a.heading[j]);
      const double actual_b = b.heading[j] + cb.correction(b.heading[j]);
      worst = std::max(worst, std::fabs(wrap180(actual_a - actual_b)));
      moved = std::max(moved, std::fabs(wrap180(a.heading[j] - b.heading[j])));
    }
    EXPECT_LT(worst, 1e-6) << "station " << k;
    EXPECT_GT(moved, 5.0) << "station " << k;  // the mounting turned the readings
  }
  const std::string path = compasscal_test::tempFolder("ab_mounted") + "/truth.csv";
  writeTruthCsv(mounted.truth, path);
  const std::vector<TruthRow> back = readTruthCsv(path);
  ASSERT_EQ(back.size(), mounted.truth.size());
  for (std::size_t k = 0; k < back.size(); ++k) {
    EXPECT_FALSE(back[k].has_card);
    EXPECT_DOUBLE_EQ(back[k].c0_deg, 7.0);
    for (double t = 0; t < 360; t += 45)
      EXPECT_NEAR(back[k].model().correction(t), mounted.truth[k].model().correction(t), 1e-5);
  }
}

// The truth file carries the card: a round trip gives the same correction.
TEST(DeviationCard, TruthCsvRoundTrip) {
  const SimulatedCruise sim = simulateCruise(softIronScenario(8101));
  const std::string path = compasscal_test::tempFolder("card_truth") + "/truth.csv";
  writeTruthCsv(sim.truth, path);
  const std::vector<TruthRow> back = readTruthCsv(path);
  ASSERT_EQ(back.size(), sim.truth.size());
  for (std::size_t k = 0; k < back.size(); k += 7) {
    ASSERT_TRUE(back[k].has_card);
    EXPECT_EQ(back[k].model().kind, HeadingModelKind::kDeviationCard);
    for (double t = 0; t < 360; t += 45)
      EXPECT_NEAR(back[k].model().correction(t), sim.truth[k].model().correction(t), 1e-5);
  }
}

// On a soft-iron cruise (seeds of its own) the data choose a card, the
// recommended first harmonic beats the grid's by at least 2 in every
// segment, and the per-segment physical card holds its identifiable truth
// within its 99.9% regions.
TEST(DeviationCard, SoftIronCruiseChoosesTheCard) {
  for (unsigned seed : {8102u, 8103u}) {
    CruiseConfig c;
    c.simulate = true;
    c.scenario = softIronScenario(seed);
    c.segments = {{"A", 1, 30}, {"B", 31, 54}};
    RunOptions o;
    const CruiseResult R = runCruise(c, o);
    ASSERT_TRUE(R.choice.done) << R.choice.note;
    ASSERT_TRUE(R.choice.card_done);
    for (int g = 0; g < 2; ++g) {
      const std::string& rec = R.choice.recommended[g];
      EXPECT_TRUE(rec == "deviation_card" || rec == "five_term") << seed << " " << rec;
      double grid = NAN, best = NAN;
      for (const auto& e : R.ab_errors) {
        if (e.segment != c.segments[g].name) continue;
        if (e.estimator == "grid") grid = e.rms_deg;
        if (e.estimator == "recommended") best = e.rms_deg;
      }
      EXPECT_LT(best, 0.5 * grid) << seed << " segment " << g;
      const CompassSpec& comp = c.scenario.compasses[g];
      const DeviationCard t = deviationCardFromPhysics(comp.soft_iron_start.data(), comp.bf_start_nT,
                                                       comp.br_start_nT, comp.mounting_deg);
      const CardEstimate& e = R.choice.card.segment[g].estimate;
      ASSERT_TRUE(e.cov_ok);
      auto chi2 = [&](int i, int j, double di, double dj) {
        const Eigen::Matrix2d C =
            (Eigen::Matrix2d() << e.cov[i * 5 + i], e.cov[i * 5 + j], e.cov[j * 5 + i],
             e.cov[j * 5 + j]).finished();
        const Eigen::Vector2d d(di, dj);
        return d.dot(C.ldlt().solve(d));
      };
      EXPECT_LT(chi2(1, 2, e.p[1] - t.bf_nT, e.p[2] - t.br_nT), 13.8) << seed << " b, segment " << g;
      EXPECT_LT(chi2(3, 4, e.p[3] - t.soft_diag, e.p[4] - t.soft_off), 13.8)
          << seed << " soft iron, segment " << g;
      EXPECT_LT(std::fabs(e.p[0] - t.constant_deg), 3.3 * e.sd(0)) << seed << " c, segment " << g;
      std::cout << "[card] seed " << seed << " segment " << g << ": " << rec << ", first harmonic "
                << best << " deg against the grid's " << grid << "; c " << e.p[0] << " +- "
                << e.sd(0) << " (true " << t.constant_deg << ")\n";
    }
  }
}

// A segment too small for a card (one station, two stations: fewer than
// kMinStationsCard) gets no card: NaN with the reason, in the per-segment
// fit and in the walk, and the rest of the cruise's card still converges
// (before, the walk spent its 200 iterations on the five free parameters of
// the small segments and the card was not recommended anywhere).
TEST(DeviationCard, SegmentTooSmallForACardIsSaidNotFitted) {
  CruiseConfig c;
  c.simulate = true;
  c.scenario = softIronScenario(8104);
  c.segments = {{"A", 1, 30}, {"B", 31, 31}, {"C", 32, 33}};
  RunOptions o;
  const CruiseResult R = runCruise(c, o);
  ASSERT_TRUE(R.choice.card_done) << R.choice.note;
  const DeviationCardFit& f = R.choice.card;
  EXPECT_TRUE(f.converged) << f.termination;
  EXPECT_TRUE(f.walk.converged) << f.walk.termination;
  EXPECT_TRUE(f.segment[0].estimate.cov_ok) << f.segment[0].note;
  for (int g = 1; g < 3; ++g) {
    EXPECT_TRUE(std::isnan(f.segment[g].estimate.p[1])) << g;
    EXPECT_EQ(f.segment[g].note.rfind("not identifiable: ", 0), 0u) << f.segment[g].note;
    EXPECT_NE(f.segment[g].note.find("a deviation card needs >= 5 stations"), std::string::npos)
        << f.segment[g].note;
  }
  std::size_t m = 0;  // f.station is per station of the joint fit, in order
  for (const StationResult& st : R.stations) {
    if (!st.in_joint) continue;
    ASSERT_LT(m, f.station.size());
    if (st.segment_index > 0) EXPECT_TRUE(std::isnan(f.station[m].p[1])) << st.number;
    else EXPECT_TRUE(std::isfinite(f.station[m].p[1])) << st.number;
    ++m;
  }
  EXPECT_EQ(R.choice.note.find("did not converge"), std::string::npos) << R.choice.note;
  // the model choice says why the card is not compared there: its reason,
  // not only "not fitted" (console, summary.json, report)
  int said = 0;
  for (int g = 1; g < 3 && g < static_cast<int>(R.choice.comparison.size()); ++g)
    for (const ModelScore& s : R.choice.comparison[g].score)
      if (s.model == "deviation_card" && !s.ok && s.note.rfind("not fitted there", 0) == 0) {
        EXPECT_EQ(s.note, "not fitted there: " + f.segment[g].note) << g;
        ++said;
      }
  EXPECT_GT(said, 0);
  // and stations.csv's card_note says it at each such station, empty where
  // the card has the station
  const std::vector<StationColumn> columns = stationColumns(R);
  const auto note = std::find_if(columns.begin(), columns.end(),
                                 [](const StationColumn& c) { return c.name == "card_note"; });
  ASSERT_NE(note, columns.end());
  for (const StationResult& st : R.stations) {
    if (!st.in_joint) continue;
    const std::string text = note->text(st);
    if (st.segment_index > 0)
      EXPECT_EQ(text.rfind("not identifiable: ", 0), 0u) << st.number << ": " << text;
    else
      EXPECT_EQ(text, "") << st.number;
  }
}

// The per-segment card's covariance holds the spread of its
// leave-one-station-out refits (an explicit jackknife, each refit a full
// solve): along each principal axis of that spread it is at least 0.8 of
// it (docs/design.md §11).  The plain station-clustered sandwich that the
// envelope used until 2026-12-22 fell short on the soft iron, where a few
// stations carry it: E* inside its 95% region at 0.861 of the soft-iron
// segments of seeds 637-672.
TEST(DeviationCard, PerSegmentCovarianceHoldsTheLeaveOneStationOutSpread) {
  using V5 = Eigen::Matrix<double, 5, 1>;
  using M5 = Eigen::Matrix<double, 5, 5>;
  CruiseConfig c;
  c.simulate = true;
  c.scenario = softIronScenario(8105);
  c.segments = {{"A", 1, 30}, {"B", 31, 54}};
  c.card.walk = false;
  RunOptions o;
  o.profiles = false;
  const CruiseResult R = runCruise(c, o);
  ASSERT_TRUE(R.choice.card_done) << R.choice.note;
  std::vector<JointStation> js;
  for (const StationResult& st : R.stations) {
    if (!st.in_joint) continue;
    js.push_back(stationJointStation(st, c));
    js.back().H_nT = st.H_nT;  // as the model choice's stations (app/model_choice.cpp)
  }
  std::vector<std::array<double, 5>> start;
  for (const CardSegmentFit& g : R.choice.card.segment) start.push_back(g.estimate.p);
  const DeviationCardFit full = fitDeviationCard(js, 2, CardKind::kPhysical, start, c.card, c.joint);
  for (int g = 0; g < 2; ++g) {
    std::vector<V5> p;
    for (std::size_t k = 0; k < js.size(); ++k) {
      if (js[k].segment != g) continue;
      std::vector<JointStation> sub = js;
      sub.erase(sub.begin() + static_cast<std::ptrdiff_t>(k));
      const DeviationCardFit f =
          fitDeviationCard(sub, 2, CardKind::kPhysical, start, c.card, c.joint);
      ASSERT_TRUE(f.converged) << f.termination;
      p.push_back(Eigen::Map<const V5>(f.segment[g].estimate.p.data()));
    }
    const double n = static_cast<double>(p.size());
    V5 mean = V5::Zero();
    for (const V5& v : p) mean += v / n;
    M5 V = M5::Zero();
    for (const V5& v : p) V += (v - mean) * (v - mean).transpose() * ((n - 1) / n);
    const CardEstimate& e = full.segment[g].estimate;
    ASSERT_TRUE(e.cov_ok);
    const M5 C = Eigen::Map<const Eigen::Matrix<double, 5, 5, Eigen::RowMajor>>(e.cov.data());
    Eigen::SelfAdjointEigenSolver<M5> es(V);
    for (int i = 0; i < 5; ++i) {
      const V5 u = es.eigenvectors().col(i);
      EXPECT_GE(u.dot(C * u), 0.8 * es.eigenvalues()(i))
          << "segment " << g << ", axis " << i << " (" << u.transpose() << ")";
    }
  }
}

TEST(DeviationCard, FirstHarmonicByQuadratureIsTheHeadingModelsHarmonic) {
  // the card's first harmonic as its walk's heading-oscillation evidence
  // sees it (72 points of the exact rotation) against the heading model's
  // own Fourier harmonic (720 samples of C, a second implementation); with
  // no soft iron against the closed form of the hard-iron harmonic's
  // leading term, (b_r, b_f)/H in degrees for a small field
  const double H = 20000;
  struct Case {
    double bf, br, sd, so;
  };
  for (const Case& k : {Case{3000, -5000, 0.04, -0.03}, Case{-9000, 7000, -0.06, 0.05},
                        Case{12000, 2000, 0.0, 0.0}}) {
    double a = 0, b = 0;
    ASSERT_TRUE(deviationCardFirstHarmonic(k.bf / H, k.br / H, k.sd, k.so, &a, &b));
    double ea = 0, eb = 0;
    firstHarmonic(HeadingModel::deviationCard(2.0, k.bf, k.br, k.sd, k.so, H), &ea, &eb);
    EXPECT_NEAR(a, ea, 1e-6 * (1 + std::fabs(ea))) << k.bf << " " << k.br;
    EXPECT_NEAR(b, eb, 1e-6 * (1 + std::fabs(eb))) << k.bf << " " << k.br;
  }
  double a = 0, b = 0;
  ASSERT_TRUE(deviationCardFirstHarmonic(100.0 / H, -200.0 / H, 0.0, 0.0, &a, &b));
  EXPECT_NEAR(a, -200.0 / H * kRadToDeg, 1e-4);
  EXPECT_NEAR(b, 100.0 / H * kRadToDeg, 1e-4);
  // a card that cannot give every reading: said, not a number
  EXPECT_FALSE(deviationCardFirstHarmonic(1.2, 0.0, 0.0, 0.0, &a, &b));
}
