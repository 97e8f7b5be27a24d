// The calibration without a shipboard ADCP and the two compasses of a
// dual-head LADCP (docs/design.md §14): the config, the compass comparison's
// bins, the dual-head solver on designed evidence, and whole simulated and
// real cruises against their truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/app/model_choice.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/core/heading_model.h"
#include "compasscal/io/yaml_fields.h"
#include "compasscal/report/cruise_report.h"
#include "compasscal/report/output_tables.h"
#include "compasscal/reduce/compass_pairs.h"
#include "compasscal/simulate/simulator.h"
#include "compasscal/solvers/dual_head_fit.h"
#include "fixtures.h"

using namespace compasscal;

namespace {

std::string configError(const std::string& text, const std::string& folder) {
  try {
    cruiseConfigFromText(text, "test.yaml", folder);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

CruiseResult runQuiet(const CruiseConfig& c) {
  RunOptions o;
  return runCruise(c, o);
}

/// RMS over stations of the error of (a, b) per component.
struct Errors {
  double n = 0, aa = 0, bb = 0, in = 0, nc = 0;
  std::vector<double> d2;  ///< the truth's squared Mahalanobis distance
  void add(const JointStationFit& f, double a, double b) {
    ++n;
    aa += std::pow(f.a_deg - a, 2);
    bb += std::pow(f.b_deg - b, 2);
    if (std::isfinite(f.sa_deg)) {
      ++nc;
      in += inside95(a - f.a_deg, b - f.b_deg, f);
      const double da = a - f.a_deg, db = b - f.b_deg, c = f.rho * f.sa_deg * f.sb_deg;
      const double saa = f.sa_deg * f.sa_deg, sbb = f.sb_deg * f.sb_deg;
      d2.push_back((sbb * da * da - 2 * c * da * db + saa * db * db) / (saa * sbb - c * c));
    }
  }
  /// median d^2 (2 ln 2 = 1.386 where the ellipses are calibrated)
  double medianD2() const {
    std::vector<double> v = d2;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v.empty() ? NAN : v[v.size() / 2];
  }
  double rmsA() const { return std::sqrt(aa / n); }
  double rmsB() const { return std::sqrt(bb / n); }
  double rms() const { return std::sqrt((aa + bb) / n); }
  double coverage() const { return in / nc; }
};

}  // namespace

// Without inputs.sadcp the config is accepted with a navigation of its own;
// every refusal of a bad config stays.
TEST(WithoutSadcp, ConfigAcceptsNoSadcpAndKeepsRefusals) {
  const std::string dir = compasscal_test::tempFolder("nosadcp_cfg");
  std::ofstream(dir + "/d.000") << "x";
  std::ofstream(dir + "/u.000") << "x";
  std::ofstream(dir + "/c.cnv") << "x";
  std::ofstream(dir + "/sta_001.nc") << "x";
  const std::string raw =
      "inputs:\n  ladcp: {format: pd0, head: both, stations: [{station: 1, down: d.000, up: u.000, "
      "ctd: c.cnv}]}\n";
  const CruiseConfig c = cruiseConfigFromText(raw + "  navigation: ctd_header\n", "t.yaml", dir);
  EXPECT_FALSE(c.use_sadcp);
  EXPECT_EQ(c.navigation, NavigationSource::kCtdHeader);
  EXPECT_EQ(c.raw.up_compass, UpCompass::kOwn);
  // the default navigation comes from the SADCP: refused without one
  EXPECT_NE(configError(raw, dir).find("inputs.navigation"), std::string::npos);
  EXPECT_NE(configError(raw, dir).find("needs inputs.sadcp"), std::string::npos);
  // a SADCP given but missing is still refused
  EXPECT_NE(configError(raw + "  sadcp: {file: nothere.nc}\n", dir).find("file not found"),
            std::string::npos);
  // header navigation needs the raw route's CTD files
  EXPECT_NE(configError("inputs: {ladcp: {files: \"sta_*.nc\"}, navigation: ctd_header}\n", dir)
                .find("needs raw inputs"),
            std::string::npos);
  // up_compass only with both heads, and only own or down
  EXPECT_NE(configError("inputs:\n  ladcp: {format: pd0, head: down, up_compass: own, stations: "
                        "[{station: 1, down: d.000, ctd: c.cnv}]}\n  navigation: ctd\n",
                        dir)
                .find("only with head: both"),
            std::string::npos);
  EXPECT_NE(configError("inputs:\n  ladcp: {format: pd0, head: both, up_compass: mine, stations: "
                        "[{station: 1, down: d.000, up: u.000, ctd: c.cnv}]}\n  navigation: ctd\n",
                        dir)
                .find("expected own or down"),
            std::string::npos);
  // a simulated cruise drops its SADCP with sadcp: none, and refuses a file
  const std::string sim = "inputs: {simulate: {scenario: s, compasses: [{name: a, stations: 3, "
                          "ab_deg: {a: [1, 1], b: [2, 2]}}], magnetic: {horizontal_field_nT: "
                          "25000, declination_deg: 0}}, ";
  EXPECT_FALSE(cruiseConfigFromText(sim + "sadcp: none}\n", "t.yaml", dir).use_sadcp);
  EXPECT_NE(configError(sim + "sadcp: {file: x.nc}}\n", dir).find("not both"), std::string::npos);
}

// The bins of the compass comparison equal the designed relation
// theta_up - theta_down = mu + C_down(theta_down) - C_up(theta_up) exactly
// when the two heads ping at the same instants.
TEST(WithoutSadcp, CompassPairBinsHoldTheDesignedRelation) {
  const double mu = -96, ad = 4, bd = -3, au = -2, bu = 5;
  LadcpCast down, up;
  for (int j = 0; j < 3600; ++j) {
    const double actual = wrap360(0.25 * j);  // one turn per 1440 s
    // measured headings: the actual one minus each head's error at its own
    // measured heading (solved by fixed-point iteration)
    double md = actual, mu_m = wrap360(actual + mu);
    for (int it = 0; it < 50; ++it) {
      md = wrap360(actual - (ad * std::cos(md * kDegToRad) + bd * std::sin(md * kDegToRad)));
      mu_m = wrap360(actual + mu - (au * std::cos(mu_m * kDegToRad) + bu * std::sin(mu_m * kDegToRad)));
    }
    down.time.push_back(j);
    down.heading.push_back(md);
    up.time.push_back(j);
    up.heading.push_back(mu_m);
  }
  const std::vector<CompassPairBin> bins = compassPairBins(down, up);
  ASSERT_EQ(bins.size(), 36u);
  for (const auto& b : bins) {
    // the bin means of the model with the pairs' own headings
    const double model = mu + ad * b.cos_down + bd * b.sin_down - (au * b.cos_up + bu * b.sin_up);
    EXPECT_NEAR(b.diff_deg, model, 1e-9) << b.center_deg;
    EXPECT_GT(b.pairs, 50);
  }
}

namespace {

/// K synthetic dual-head stations of one segment: both heads' oscillation
/// evidence (sd osc_sd) on two stations of three, the compass comparison
/// (mounting mu) over all headings there and over 30 deg elsewhere.
std::vector<DualHeadStation> syntheticDualHead(int K, double mu, double osc_sd,
                                               std::vector<std::array<double, 4>>* truth_out) {
  std::mt19937 rng(2024);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<DualHeadStation> st(K);
  std::vector<std::array<double, 4>>& truth = *truth_out;
  truth.assign(K, {});
  for (int k = 0; k < K; ++k) {
    DualHeadStation& s = st[k];
    s.segment = 0;
    s.time_days = 0.2 * k;
    truth[k] = {5 + 0.1 * k, -3 + 0.05 * k, -4 - 0.1 * k, 6 - 0.02 * k};
    const bool spins = k % 3 != 1;
    for (int h = 0; h < 2 && spins; ++h) {
      s.oscillation[h].ok = true;
      s.oscillation[h].a_deg = truth[k][2 * h] + osc_sd * gauss(rng);
      s.oscillation[h].b_deg = truth[k][2 * h + 1] + osc_sd * gauss(rng);
      s.oscillation[h].info[0] = s.oscillation[h].info[2] = 1 / (osc_sd * osc_sd);
    }
    // comparison bins: spinning stations cover all headings, kiting ones 30°
    for (int b = 0; b < 36; ++b) {
      if (!spins && (b < 10 || b > 12)) continue;
      CompassPairBin bin;
      const double th = (10.0 * b + 5) * kDegToRad;
      bin.center_deg = 10.0 * b + 5;
      bin.pairs = 40;
      bin.cos_down = std::cos(th);
      bin.sin_down = std::sin(th);
      const double thu = th + mu * kDegToRad;
      bin.cos_up = std::cos(thu);
      bin.sin_up = std::sin(thu);
      bin.diff_deg = mu + truth[k][0] * bin.cos_down + truth[k][1] * bin.sin_down -
                     (truth[k][2] * bin.cos_up + truth[k][3] * bin.sin_up) + 0.3 * gauss(rng);
      bin.diff_sd_deg = 0.3 * std::sqrt(40.0);
      s.comparison.push_back(bin);
    }
  }
  return st;
}

}  // namespace

// The dual-head solver on designed evidence (no SADCP): both heads'
// oscillation evidence on spinning stations, the comparison everywhere; the
// kiting stations in between have only the comparison and the walk.  Both
// heads and the mounting come back within their sigmas, and the kiting
// stations' sigmas are the walk's, not the comparison's.
TEST(WithoutSadcp, DualHeadSolverRecoversBothHeads) {
  const int K = 24;
  const double mu = -96, osc_sd = 0.4;  // deg; osc_sd per component
  std::vector<std::array<double, 4>> truth;
  const std::vector<DualHeadStation> st = syntheticDualHead(K, mu, osc_sd, &truth);
  DualHeadSettings set;
  set.joint.q_deg = 1;
  set.joint.step = WalkStep::kStation;
  set.joint.start = JointStart::kZero;
  const DualHeadFitResult R = fitDualHead(st, 1, set);
  ASSERT_TRUE(R.converged) << R.termination;
  ASSERT_TRUE(R.mounting[0].fitted);
  EXPECT_NEAR(R.mounting[0].deg, mu, 4 * R.mounting[0].sd_deg);
  EXPECT_LT(R.mounting[0].sd_deg, 0.1);
  double worst_z = 0, spin_sd = 0, kite_sd = 0;
  for (int k = 0; k < K; ++k)
    for (int h = 0; h < 2; ++h) {
      const JointStationFit& f = R.head[h][k];
      ASSERT_TRUE(std::isfinite(f.sa_deg)) << f.covariance_note;
      worst_z = std::max({worst_z, std::fabs(f.a_deg - truth[k][2 * h]) / f.sa_deg,
                          std::fabs(f.b_deg - truth[k][2 * h + 1]) / f.sb_deg});
      (k % 3 != 1 ? spin_sd : kite_sd) = std::max(k % 3 != 1 ? spin_sd : kite_sd, f.sa_deg);
    }
  EXPECT_LT(worst_z, 4.0);
  EXPECT_LT(spin_sd, osc_sd);       // the evidence of both heads and the comparison combined
  EXPECT_GT(kite_sd, 0.5 * osc_sd);  // the walk bridges the kiting stations: wider
}

// The segment's walk from the single-model fit's evidence
// (DualHeadSettings::segment_walk): one candidate is the fixed step itself;
// two candidates give the most probable one's estimates with each
// covariance the mixture's, sum_c w_c (C_c + d_c d_c^T), checked against
// the two fits at each step alone; the factor on the oscillation sigmas
// scales their information.
TEST(WithoutSadcp, DualHeadWalkMarginalisedOverTheSegmentsSteps) {
  std::vector<std::array<double, 4>> truth;
  const std::vector<DualHeadStation> st = syntheticDualHead(24, -96, 0.4, &truth);
  DualHeadSettings fixed;
  fixed.joint.step = WalkStep::kStation;
  fixed.joint.start = JointStart::kZero;
  auto at = [&](double q) {
    DualHeadSettings s = fixed;
    s.joint.q_deg = q;
    return fitDualHead(st, 1, s);
  };
  const DualHeadFitResult q1 = at(1), q4 = at(4);
  DualHeadSettings one = fixed;
  one.joint.q_deg = 1;
  one.segment_walk = {{{1.0}, {1.0}, 1.0}};
  const DualHeadFitResult R1 = fitDualHead(st, 1, one);
  for (std::size_t k = 0; k < st.size(); ++k) {
    EXPECT_DOUBLE_EQ(R1.head[1][k].a_deg, q1.head[1][k].a_deg);
    EXPECT_DOUBLE_EQ(R1.head[1][k].sa_deg, q1.head[1][k].sa_deg);
  }
  DualHeadSettings two = fixed;
  two.joint.q_deg = 50;  // not used: the candidates are
  two.segment_walk = {{{1.0, 4.0}, {0.7, 0.3}, 1.0}};
  const DualHeadFitResult M = fitDualHead(st, 1, two);
  for (std::size_t k = 0; k < st.size(); ++k)
    for (int h = 0; h < 2; ++h) {
      const JointStationFit &m = M.head[h][k], &b = q1.head[h][k], &o = q4.head[h][k];
      EXPECT_NEAR(m.a_deg, b.a_deg, 1e-6);  // the most probable step's estimate
      const double d = o.a_deg - b.a_deg;
      const double expect = 0.7 * b.sa_deg * b.sa_deg + 0.3 * (o.sa_deg * o.sa_deg + d * d);
      // (the refit at q = 4 starts from q = 1's solution and holds its noise scales)
      EXPECT_NEAR(m.sa_deg * m.sa_deg, expect, 0.02 * expect) << k << " " << h;
      EXPECT_GE(m.sa_deg, b.sa_deg * (1 - 1e-9));
    }
  // a factor 0.5 on the oscillation sigmas: the spinning stations tighter
  DualHeadSettings tight = one;
  tight.segment_walk[0].oscillation_sigma_factor = 0.5;
  const DualHeadFitResult T = fitDualHead(st, 1, tight);
  EXPECT_LT(T.head[0][0].sa_deg, 0.8 * R1.head[0][0].sa_deg);
  // the settings are checked
  std::string why;
  DualHeadSettings bad = fixed;
  bad.segment_walk = {{{1.0, 2.0}, {1.0}, 1.0}};
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_EQ(why, "segment_walk[0]: q_deg and weight must be non-empty and of one size");
  bad.segment_walk = {{{1.0}, {0.0}, 1.0}};
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_EQ(why, "segment_walk[0]: weight must not be all 0");
  bad.segment_walk = {{{-1.0}, {1.0}, 1.0}};
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_EQ(why, "segment_walk[0]: q_deg must be > 0");
  bad.segment_walk = {{{1.0}, {1.0}, 0.0}};
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_EQ(why, "segment_walk[0]: oscillation_sigma_factor must be > 0");
  EXPECT_THROW(fitDualHead(st, 1, bad), std::invalid_argument);
}

// One head's joint fit without SADCP: stations carry only their oscillation
// evidence; a station without any evidence is bridged by the walk, with a
// sigma that says so.
TEST(WithoutSadcp, JointFitOnOscillationEvidenceAlone) {
  std::vector<JointStation> st(5);
  for (int k = 0; k < 5; ++k) {
    st[k].time_days = k;
    if (k == 2) continue;  // kiting: nothing
    st[k].has_oscillation = true;
    st[k].osc_a_deg = 10;
    st[k].osc_b_deg = -4;
    st[k].osc_info[0] = st[k].osc_info[2] = 4;  // sigma 0.5 deg
  }
  JointFitSettings s;
  s.heading_oscillation = true;
  s.start = JointStart::kZero;
  s.q_deg = 1;
  const JointFitResult R = fitJointSinusoid(st, s);
  ASSERT_TRUE(R.converged) << R.termination;
  EXPECT_EQ(R.noise_scale, 1.0);  // too few stations to scale the oscillation evidence by
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(R.station[k].a_deg, 10, 0.05) << k;
    EXPECT_NEAR(R.station[k].b_deg, -4, 0.05) << k;
  }
  EXPECT_LT(R.station[0].sa_deg, 0.5);
  EXPECT_GT(R.station[2].sa_deg, R.station[1].sa_deg);  // bridged by the walk
}

// Without SADCP, on enough stations the oscillation evidence's noise level
// is fitted from its scatter about the walk: evidence scattered by 0.5 deg
// whose information claims 1 deg gives a noise scale of about 0.5, and the
// ellipses follow the scatter.
TEST(WithoutSadcp, OscillationEvidenceNoiseLevelFromItsScatter) {
  const int n = 120;
  std::vector<JointStation> st(n);
  std::mt19937 rng(4242);
  std::normal_distribution<double> noise(0.0, 0.5), walk(0.0, std::sqrt(0.125));
  std::vector<double> ta(n), tb(n);
  for (int k = 0; k < n; ++k) {
    st[k].time_days = 0.125 * k;
    // a random walk of 1 deg per sqrt(day), as the prior assumes
    ta[k] = k ? ta[k - 1] + walk(rng) : 3;
    tb[k] = k ? tb[k - 1] + walk(rng) : -2;
    st[k].has_oscillation = true;
    st[k].osc_a_deg = ta[k] + noise(rng);
    st[k].osc_b_deg = tb[k] + noise(rng);
    st[k].osc_info[0] = st[k].osc_info[2] = 1;  // claims sigma 1 deg
  }
  JointFitSettings s;
  s.heading_oscillation = true;
  s.start = JointStart::kZero;
  const JointFitResult R = fitJointSinusoid(st, s);
  ASSERT_TRUE(R.converged) << R.termination;
  EXPECT_NEAR(R.noise_scale, 0.5, 0.1);
  int in = 0;
  double e2 = 0;
  for (int k = 0; k < n; ++k) {
    const JointStationFit& f = R.station[k];
    ASSERT_TRUE(std::isfinite(f.sa_deg)) << f.covariance_note;
    e2 += std::pow(f.a_deg - ta[k], 2) + std::pow(f.b_deg - tb[k], 2);
    in += inside95(ta[k] - f.a_deg, tb[k] - f.b_deg, f);
  }
  EXPECT_LT(std::sqrt(e2 / (2 * n)), 0.45);  // the walk averages neighbours (each alone: 0.5)
  EXPECT_GE(in, 0.85 * n);
  EXPECT_LE(in, 0.995 * n);
}

// A simulated single-head cruise without SADCP (a seed of its own): the
// joint (a, b) of the spinning stations from the LADCP alone.
TEST(WithoutSadcp, SimulatedCruiseFromTheLadcpAlone) {
  REQUIRE_SHARED();
  CruiseConfig c;
  c.simulate = true;
  c.scenario = readScenario(compasscal_test::sourceDir() + "/configs/sim_kn9705.yaml");
  c.scenario.seed = 97051;
  c.use_sadcp = false;
  const CruiseResult R = runQuiet(c);
  ASSERT_FALSE(R.evidence_notes.empty());
  EXPECT_NE(R.evidence_notes[0].find("no shipboard ADCP"), std::string::npos);
  EXPECT_TRUE(R.config.joint.heading_oscillation);  // switched on
  Errors spin, all;
  int prior_only = 0;
  for (const auto& st : R.stations) {
    ASSERT_FALSE(st.skipped) << st.skip_reason;
    EXPECT_FALSE(std::isfinite(st.misfit[int(FitModel::kOrig)][2].real()));  // no SADCP
    all.add(st.joint, st.truth.a_deg, st.truth.b_deg);
    if (st.truth.package == "spin") spin.add(st.joint, st.truth.a_deg, st.truth.b_deg);
    if (st.evidence == "prior") {
      ++prior_only;
      EXPECT_NE(st.joint_note.find("random-walk prior"), std::string::npos);
    }
  }
  std::printf("[ladcp only] kn9705 seed 97051: spinning n=%.0f rms a %.2f b %.2f cov95 %.3f; "
              "all rms a %.2f b %.2f cov95 %.3f; prior only %d\n",
              spin.n, spin.rmsA(), spin.rmsB(), spin.coverage(), all.rmsA(), all.rmsB(),
              all.coverage(), prior_only);
  EXPECT_LT(spin.rmsA(), 0.75);
  EXPECT_LT(spin.rmsB(), 0.75);
  EXPECT_GE(spin.coverage(), 0.85);
  EXPECT_GE(all.coverage(), 0.85);
  EXPECT_EQ(R.evidence_counts.at("sadcp"), 0);
  EXPECT_EQ(R.evidence_counts.at("prior"), prior_only);
  EXPECT_GT(R.evidence_counts.at("oscillation"), 40);
  for (const auto& row : R.table1) EXPECT_EQ(row.n, 0);  // no Table 1 without SADCP
  // and the run's text says so once, not in nine tables of dashes
  const std::string text = formatTable1(R);
  EXPECT_NE(text.find("no station has SADCP, so Table 1 is empty"), std::string::npos) << text;
  EXPECT_EQ(text.find("(n = 0)"), std::string::npos) << text;

  // The hard-iron walk on the same evidence, every station in it (the
  // spinning ones pinned by their oscillation, the rest by the walk between
  // them); before 2026-12-24 a single-head run without SADCP had none.
  ASSERT_TRUE(R.hard_iron_done) << R.hard_iron_note;
  double e2_field = 0, e2_joint = 0;
  int n = 0;
  for (const auto& st : R.stations) {
    EXPECT_TRUE(st.hard_iron_walk) << st.number;
    HeadingModel m;
    ASSERT_TRUE(stationHardIronModel(R, st, &m)) << st.number << " " << st.hard_iron_note;
    double a, b;
    firstHarmonic(m, &a, &b);
    e2_field += std::pow(a - st.truth.a_deg, 2) + std::pow(b - st.truth.b_deg, 2);
    e2_joint += std::pow(st.joint.a_deg - st.truth.a_deg, 2) +
                std::pow(st.joint.b_deg - st.truth.b_deg, 2);
    ++n;
  }
  const double rms_field = std::sqrt(e2_field / n), rms_joint = std::sqrt(e2_joint / n);
  std::printf("[ladcp only] kn9705 seed 97051: hard-iron walk (a, b) rms %.2f deg (joint %.2f)\n",
              rms_field, rms_joint);
  EXPECT_LT(rms_field, 1.2);  // its compasses are sinusoids: the field is the wrong model here
  // no SADCP: the cross-validation scores the held-out stations' oscillation
  // evidence (until 2026-12-24 it scored every model 0 on them and
  // recommended the constant, 30-50 deg off on sim_kn9710).  The compasses
  // here are sinusoids: the recommended model errs about as the joint does.
  ASSERT_TRUE(R.choice.done) << R.choice.note;
  EXPECT_EQ(R.choice.scored_on, HeldOutEvidence::kOscillation);
  double e2_best = 0;
  for (const auto& st : R.stations) {
    ASSERT_TRUE(st.best.ok) << st.number;
    EXPECT_NE(st.best.model, "constant") << st.number;
    e2_best += std::pow(st.best.a_deg - st.truth.a_deg, 2) + std::pow(st.best.b_deg - st.truth.b_deg, 2);
  }
  const double rms_best = std::sqrt(e2_best / n);
  std::printf("[ladcp only] kn9705 seed 97051: recommended (a, b) rms %.2f deg, inside %.3f\n",
              rms_best, R.recommended_coverage95);
  EXPECT_LT(rms_best, 1.2 * rms_joint);
  EXPECT_GE(R.recommended_coverage95, 0.85);
}

// The hard-iron walk without SADCP where the errors come from a spurious
// field (sim_kn9710, a seed of its own): on the heading-oscillation
// evidence of the spinning stations and the walk between them, its field
// holds the truth in its 95% ellipses, and where the error grows towards
// 50 deg as H weakens (TCM2-orig) the field's exact form beats the
// sinusoid's.
TEST(WithoutSadcp, HardIronWalkFromTheLadcpAlone) {
  REQUIRE_SHARED();
  CruiseConfig c;
  c.simulate = true;
  c.scenario = readScenario(compasscal_test::sourceDir() + "/configs/sim_kn9710.yaml");
  c.scenario.seed = 97101;
  c.segments = {{"TCM2-orig", 1, 74}, {"TCM2-repl", 75, 124}, {"KVH-second", 125, 160}};
  c.use_sadcp = false;
  const CruiseResult R = runQuiet(c);
  ASSERT_TRUE(R.hard_iron_done) << R.hard_iron_note;
  std::map<int, Errors> joint;
  std::map<int, double> e2_field;
  for (const auto& st : R.stations) {
    ASSERT_TRUE(st.hard_iron_walk) << st.number;
    HeadingModel m;
    ASSERT_TRUE(stationHardIronModel(R, st, &m)) << st.number << " " << st.hard_iron_note;
    double a, b;
    firstHarmonic(m, &a, &b);
    joint[st.segment_index].add(st.joint, st.truth.a_deg, st.truth.b_deg);
    e2_field[st.segment_index] += std::pow(a - st.truth.a_deg, 2) + std::pow(b - st.truth.b_deg, 2);
  }
  for (const auto& [g, e] : joint)
    std::printf("[ladcp only] kn9710 seed 97101, segment %d: n %.0f, (a, b) rms joint %.2f, "
                "hard-iron walk %.2f deg\n",
                g, e.n, e.rms(), std::sqrt(e2_field[g] / e.n));
  std::printf("[ladcp only] kn9710 seed 97101: true field inside the walk's 95%% ellipse %.3f "
              "of %d stations\n",
              R.hard_iron_coverage95, R.hard_iron_coverage_stations);
  EXPECT_EQ(R.hard_iron_coverage_stations, 160);
  EXPECT_GE(R.hard_iron_coverage95, 0.85);
  EXPECT_LT(std::sqrt(e2_field[0] / joint[0].n), joint[0].rms());
  for (const auto& [g, e] : joint) EXPECT_LT(std::sqrt(e2_field[g] / e.n), 2.0) << g;
  // the model choice on the held-out stations' oscillation evidence
  // recommends the hard iron where it fits (TCM2-orig at least), and the
  // recommended model errs no more than the joint sinusoid in any segment
  ASSERT_TRUE(R.choice.done) << R.choice.note;
  EXPECT_EQ(R.choice.scored_on, HeldOutEvidence::kOscillation);
  ASSERT_EQ(R.choice.recommended.size(), 3u);
  EXPECT_EQ(R.choice.recommended[0], "hard_iron");
  std::map<int, double> e2_best;
  for (const auto& st : R.stations)
    e2_best[st.segment_index] += std::pow(st.best.a_deg - st.truth.a_deg, 2) +
                                 std::pow(st.best.b_deg - st.truth.b_deg, 2);
  for (const auto& [g, e] : joint) {
    std::printf("[ladcp only] kn9710 seed 97101, segment %d: recommended %s, rms %.2f deg\n", g,
                R.choice.recommended[g].c_str(), std::sqrt(e2_best[g] / e.n));
    EXPECT_LE(std::sqrt(e2_best[g] / e.n), 1.05 * e.rms()) << g;
  }
  std::printf("[ladcp only] kn9710 seed 97101: truth inside the recommended 95%% ellipse %.3f\n",
              R.recommended_coverage95);
  EXPECT_GE(R.recommended_coverage95, 0.85);
  // the report says there is no Table 1, once, and what was cross-validated
  const std::string dir = compasscal_test::tempFolder("ladcp_only_report");
  writeRunOutputs(R, dir);
  writeReportHtml(readRunOutputFolder(dir), {}, dir + "/report.html");
  std::ifstream html(dir + "/report.html");
  std::stringstream page;
  page << html.rdbuf();
  EXPECT_NE(page.str().find("No station has SADCP, so there is no Table 1"), std::string::npos);
  EXPECT_EQ(page.str().find("<h3>mean cast</h3>"), std::string::npos);
  EXPECT_NE(page.str().find("misfit of the heading-oscillation evidence, no station having SADCP"),
            std::string::npos);
}

// The simulated dual-head raw cruise (PD0 + CNV files): each head against
// its own truth, with SADCP and without; the up head's own correction beats
// taking the down head's for it by far, and the down head beats the grid.
TEST(WithoutSadcp, DualHeadRawCruiseBothHeadsAgainstTruth) {
  REQUIRE_SHARED();
  const Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
  const std::string dir = compasscal_test::tempFolder("dualhead");
  writeSimulatedCruiseRaw(simulateCruise(s), s, dir);
  for (int with_sadcp = 1; with_sadcp >= 0; --with_sadcp) {
    const CruiseConfig read = readCruiseConfig(dir + "/cruise.yaml");
    ASSERT_TRUE(fitsHeadsSeparately(read));
    const CruiseConfig c = with_sadcp ? read : withoutSadcp(read);
    const CruiseResult R = runQuiet(c);
    ASSERT_TRUE(R.dual_head);
    EXPECT_TRUE(R.dual_head_fit.converged) << R.dual_head_fit.termination;
    Errors up, up_as_down, down, grid;
    for (const auto& st : R.stations) {
      ASSERT_TRUE(st.has_up_joint) << st.number << " " << st.skip_reason;
      ASSERT_TRUE(st.truth.has_up);
      up.add(st.up_joint, st.truth.up_a_deg, st.truth.up_b_deg);
      up_as_down.add(st.joint, st.truth.up_a_deg, st.truth.up_b_deg);
      down.add(st.joint, st.truth.a_deg, st.truth.b_deg);
      if (with_sadcp) {
        JointStationFit g;
        g.a_deg = st.grid_a_deg;
        g.b_deg = st.grid_b_deg;
        grid.add(g, st.truth.a_deg, st.truth.b_deg);
      }
    }
    std::printf("[dual head] %s SADCP: up %.2f, up as down %.2f, down %.2f, grid %.2f deg RMS; "
                "cov95 up %.3f down %.3f\n",
                with_sadcp ? "with" : "without", up.rms(), up_as_down.rms(), down.rms(),
                with_sadcp ? grid.rms() : NAN, up.coverage(), down.coverage());
    EXPECT_LE(up.rms(), 0.5 * up_as_down.rms());
    EXPECT_LT(up.rms(), 1.5);
    EXPECT_LT(down.rms(), 1.5);
    if (with_sadcp) {
      EXPECT_LT(down.rms(), grid.rms());
    }
    for (const auto& m : R.dual_head_fit.mounting) {
      ASSERT_TRUE(m.fitted);
      EXPECT_NEAR(m.deg, s.up_heading_offset_deg, std::max(4 * m.sd_deg, 0.05));
    }
    EXPECT_EQ(R.evidence_counts.at("compass_comparison"), static_cast<int>(R.stations.size()));
    EXPECT_EQ(R.evidence_counts.at("sadcp"), with_sadcp ? static_cast<int>(R.stations.size()) : 0);
    // the recommended model turns each head by its own fit where it has one
    // per head (the sinusoid here): its LADCP - SADCP misfits are the
    // truth's within noise (turning both heads by the down head's sinusoid
    // left 0.62 cm/s RMS in WH-pair-A, against 0.19)
    if (with_sadcp) {
      std::map<int, std::pair<double, int>> dev;  // segment -> sum of squares, count
      for (const auto& st : R.stations) {
        // a model with a fit per head carries the up head's own; the others do not
        const ModelCorrection sin = stationCorrection(R, st, "sinusoid");
        ASSERT_TRUE(sin.ok && sin.per_head) << st.number;
        EXPECT_NEAR(sin.up_heading.correction(0.0), st.up_joint.a_deg, 1e-9);  // C = a cos + b sin
        EXPECT_NEAR(sin.up_heading.correction(90.0), st.up_joint.b_deg, 1e-9);
        EXPECT_FALSE(stationCorrection(R, st, "constant").per_head);
        EXPECT_FALSE(stationCorrection(R, st, "five_term").per_head);
        if (!st.best.ok) continue;
        // the recommended correction: each head its own (the up head its own
        // sinusoid where the recommended model has no fit per head)
        EXPECT_TRUE(st.best.per_head) << st.number;
        EXPECT_NEAR(st.best.up_heading.correction(90.0), st.up_joint.b_deg, 1e-9) << st.number;
        for (int w = 0; w < 3; ++w) {
          const Complex d = st.misfit[int(FitModel::kRecommended)][w] -
                            st.misfit[int(FitModel::kTruth)][w];
          if (!std::isfinite(std::abs(d))) continue;
          dev[st.segment_index].first += std::norm(d);
          ++dev[st.segment_index].second;
        }
      }
      ASSERT_FALSE(dev.empty());
      for (const auto& [g, sum] : dev)
        EXPECT_LT(100 * std::sqrt(sum.first / sum.second), 0.35) << "segment " << g;  // cm/s
      // exports.csv: the up head's own recommended correction, per station
      const std::string out = compasscal_test::tempFolder("dualhead_out");
      writeRunOutputs(R, out);
      std::ifstream in(out + "/exports.csv");
      std::string line;
      int up_rows = 0;
      while (std::getline(in, line))
        if (line.find(",recommended_up_head,") != std::string::npos) ++up_rows;
      int per_head = 0;
      for (const auto& st : R.stations) per_head += st.best.ok && st.best.per_head;
      EXPECT_GT(per_head, 0);
      EXPECT_EQ(up_rows, per_head);
    }
    // Table 1: the truth of both heads explains the data, the joint as well
    for (const auto& row : R.table1) {
      if (!with_sadcp || row.cast != CastWindow::kMean || row.model != FitModel::kJoint) continue;
      for (const auto& t : R.table1) {
        if (t.cast == row.cast && t.segment == row.segment && t.model == FitModel::kTruth) {
          EXPECT_LT(row.mean_mag, 1.5 * t.mean_mag + 0.3) << row.segment;
        }
      }
    }
  }
}

// The physical model per head (docs/design.md §14): on the simulated
// dual-head raw cruise (a seed of its own), with SADCP and without, each
// head's hard-iron field per segment against the simulator's per-head
// truth: where the true field is constant (segment B: the down head's
// (300, 200) nT, the up head's zero) it lies inside 4 sigma; where it drifts
// along the segment (A) the fitted field's first harmonic errs little
// against each station's truth, and the up head's own field beats taking
// the down head's for it by far.
TEST(WithoutSadcp, DualHeadRawCruiseEachHeadsField) {
  REQUIRE_SHARED();
  Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
  s.seed = 74;
  const std::string dir = compasscal_test::tempFolder("dualfield");
  writeSimulatedCruiseRaw(simulateCruise(s), s, dir);
  for (int with_sadcp = 1; with_sadcp >= 0; --with_sadcp) {
    const CruiseConfig read = readCruiseConfig(dir + "/cruise.yaml");
    const CruiseConfig c = with_sadcp ? read : withoutSadcp(read);
    const CruiseResult R = runQuiet(c);
    ASSERT_TRUE(R.dual_hard_iron_done) << R.hard_iron_note;
    EXPECT_TRUE(R.dual_hard_iron.head[0].converged) << R.dual_hard_iron.head[0].termination;
    EXPECT_EQ(R.dual_hard_iron.sadcp_residuals > 0, with_sadcp == 1);
    double e_up = 0, e_up_as_down = 0, e_down = 0;
    int n = 0;
    for (const auto& st : R.stations) {
      ASSERT_TRUE(st.has_up_joint && st.truth.has_up);
      const StationHardIronField f[2] = {stationHardIronField(R, st), stationUpHardIronField(R, st)};
      const double truth[2][2] = {{st.truth.bf_nT, st.truth.br_nT},
                                  {st.truth.up_bf_nT, st.truth.up_br_nT}};
      for (int h = 0; h < 2; ++h) {
        ASSERT_TRUE(f[h].ok && std::isfinite(f[h].bf_sd_nT)) << st.number << " head " << h;
        if (st.segment == "WH-pair-B") {
          EXPECT_NEAR(f[h].bf_nT, truth[h][0], 4 * f[h].bf_sd_nT) << st.number << " head " << h;
          EXPECT_NEAR(f[h].br_nT, truth[h][1], 4 * f[h].br_sd_nT) << st.number << " head " << h;
        }
      }
      HeadingModel down_m, up_m;
      ASSERT_TRUE(stationHardIronModel(R, st, &down_m));
      ASSERT_TRUE(stationUpHardIronModel(R, st, &up_m));
      double a0, b0, a1, b1;
      firstHarmonic(down_m, &a0, &b0);
      firstHarmonic(up_m, &a1, &b1);
      e_down += std::pow(a0 - st.truth.a_deg, 2) + std::pow(b0 - st.truth.b_deg, 2);
      e_up += std::pow(a1 - st.truth.up_a_deg, 2) + std::pow(b1 - st.truth.up_b_deg, 2);
      e_up_as_down += std::pow(a0 - st.truth.up_a_deg, 2) + std::pow(b0 - st.truth.up_b_deg, 2);
      ++n;
    }
    ASSERT_GT(n, 0);
    e_up = std::sqrt(e_up / n);
    e_down = std::sqrt(e_down / n);
    e_up_as_down = std::sqrt(e_up_as_down / n);
    std::printf("[dual head field] %s SADCP: first harmonic RMS error up %.2f, up as down %.2f, "
                "down %.2f deg\n",
                with_sadcp ? "with" : "without", e_up, e_up_as_down, e_down);
    EXPECT_LE(e_up, 0.5 * e_up_as_down);
    EXPECT_LT(e_up, 1.5);
    EXPECT_LT(e_down, 1.5);
    // the up head's own hard-iron correction in Table 1's error rows
    bool listed = false;
    for (const auto& e : R.ab_errors) listed = listed || e.estimator == "up_hard_iron";
    EXPECT_TRUE(listed);
  }
}

// Coverage of both heads' 95% ellipses on seeds of their own (no SADCP and
// with it), pooled: neither too small nor grossly too large.
TEST(WithoutSadcp, DualHeadCoverageOnSeedsOfTheirOwn) {
  REQUIRE_SHARED();
  Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
  Errors up[2], down[2];
  for (unsigned seed : {71u, 72u, 73u}) {
    s.seed = seed;
    const std::string dir = compasscal_test::tempFolder("dualcov");
    writeSimulatedCruiseRaw(simulateCruise(s), s, dir);
    for (int w = 0; w < 2; ++w) {
      const CruiseConfig read = readCruiseConfig(dir + "/cruise.yaml");
      const CruiseConfig c = w == 1 ? withoutSadcp(read) : read;
      const CruiseResult R = runQuiet(c);
      // the dual-head walk at the single-model fit's most probable steps
      ASSERT_EQ(R.dual_head_fit.segment_q_deg.size(), 2u);
      for (const JointSegmentStep& g : R.joint.segment_step)
        EXPECT_EQ(R.dual_head_fit.segment_q_deg[g.segment], g.q) << "segment " << g.segment;
      for (const auto& st : R.stations) {
        if (!st.has_up_joint) continue;
        up[w].add(st.up_joint, st.truth.up_a_deg, st.truth.up_b_deg);
        down[w].add(st.joint, st.truth.a_deg, st.truth.b_deg);
      }
    }
  }
  for (int w = 0; w < 2; ++w) {
    std::printf("[dual head coverage] %s SADCP: up %.3f of %.0f (median d2 %.2f), down %.3f "
                "of %.0f (median d2 %.2f)\n",
                w == 0 ? "with" : "without", up[w].coverage(), up[w].nc, up[w].medianD2(),
                down[w].coverage(), down[w].nc, down[w].medianD2());
    EXPECT_GE(up[w].nc, 50);
    EXPECT_GE(up[w].coverage(), 0.85);
    EXPECT_GE(down[w].coverage(), 0.85);
  }
  // Not too wide either: the dual-head fit walks at the single-model fit's
  // steps by their evidence, marginalised (docs/design.md §14).  At a fixed
  // 3 deg/sqrt(day) the median d^2 was 0.46 (up) and 0.57 (down) with
  // SADCP, 0.13 and 0.15 without; calibrated: 1.39.
  EXPECT_GE(up[0].medianD2(), 0.5);
  EXPECT_GE(down[0].medianD2(), 0.75);
  EXPECT_LE(down[0].medianD2(), 2.5);
  EXPECT_GE(up[1].medianD2(), 0.3);
  EXPECT_GE(down[1].medianD2(), 0.3);
}

// Each compass chooses its oscillation evidence's harmonics alone
// (reduction.oscillation_harmonics auto, docs/design.md §3): the dual-head
// raw cruise with soft iron in the up head's compass of WH-pair-A only
// (scenario key up_soft_iron; its symmetric trace-free part (0.075, 0.01),
// a second harmonic of about 4.3 deg).  The up head there takes the second
// harmonic, with a pooled amplitude near it; the down heads and the up head
// of WH-pair-B, without soft iron, do not.
TEST(WithoutSadcp, UpHeadChoosesItsOwnOscillationHarmonics) {
  REQUIRE_SHARED();
  Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
  s.seed = 74;
  ASSERT_EQ(s.compasses.size(), 2u);
  s.compasses[0].up_soft_iron_start = s.compasses[0].up_soft_iron_end = {{0.08, 0.03, -0.01, -0.07}};
  const std::string dir = compasscal_test::tempFolder("dual_up_soft");
  writeSimulatedCruiseRaw(simulateCruise(s), s, dir);
  const CruiseConfig c = readCruiseConfig(dir + "/cruise.yaml");
  ASSERT_TRUE(fitsHeadsSeparately(c));
  ASSERT_EQ(c.reduction.oscillation_harmonics, OscillationHarmonics::kAuto);
  const CruiseResult R = runQuiet(c);
  ASSERT_EQ(R.second_harmonic.size(), 2u);
  ASSERT_EQ(R.up_second_harmonic.size(), 2u);
  EXPECT_FALSE(R.second_harmonic[0].present);
  EXPECT_FALSE(R.second_harmonic[1].present);
  EXPECT_FALSE(R.up_second_harmonic[1].present);
  const SecondHarmonicPool& P = R.up_second_harmonic[0];
  ASSERT_TRUE(P.present) << P.chi2;
  const double amp = std::hypot(P.a2_deg, P.b2_deg), truth = std::hypot(0.075, 0.01) * kRadToDeg;
  std::printf("[up head soft iron] pooled second harmonic %.2f deg (chi2 %.1f, %d stations), "
              "first order %.2f deg\n",
              amp, P.chi2, P.stations, truth);
  EXPECT_NEAR(amp, truth, 3 * std::max(P.a2_sd_deg, P.b2_sd_deg));
  // the stations of WH-pair-A took the up head's evidence with it, the
  // others kept the first harmonic's
  int took = 0;
  for (const StationResult& st : R.stations) {
    const bool with = st.reduction.second_oscillation.second_regressed;
    EXPECT_FALSE(st.reduction.oscillation.second_regressed) << st.number;
    if (st.segment_index == 1) {
      EXPECT_FALSE(with) << st.number;
    }
    took += st.segment_index == 0 && st.reduction.second_oscillation.ok && with;
  }
  EXPECT_GE(took, 3);
  // the up head's own sinusoid there holds its truth: the model error from
  // the up head's field (docs/design.md §12.1, "The up head's sinusoid")
  int n = 0, inside = 0;
  for (const StationResult& st : R.stations) {
    if (st.segment_index != 0 || !st.has_up_joint) continue;
    const JointStationFit& f = st.up_joint;
    const double c = f.rho * f.sa_deg * f.sb_deg;
    const double da = st.truth.up_a_deg - f.a_deg, db = st.truth.up_b_deg - f.b_deg;
    const double d2 = (f.sb_deg * f.sb_deg * da * da - 2 * c * da * db + f.sa_deg * f.sa_deg * db * db) /
                      (f.sa_deg * f.sa_deg * f.sb_deg * f.sb_deg - c * c);
    ++n;
    inside += d2 < 5.991;
  }
  std::printf("[up head soft iron] up head's truth inside its sinusoid's 95%% ellipse at %d of %d "
              "stations\n",
              inside, n);
  EXPECT_EQ(n, 12);
  EXPECT_GE(inside, 0.85 * n);
  // said in the run's notes and in summary.json, per head
  int said = 0;
  for (const std::string& n : R.evidence_notes)
    said += n.rfind("segment WH-pair-A: a second harmonic of the up head's heading error", 0) == 0;
  EXPECT_EQ(said, 1);
  const std::string out = compasscal_test::tempFolder("dual_up_soft_out");
  writeRunOutputs(R, out);
  const RunSummary S = readRunSummary(out + "/summary.json");
  // the down head's segments, then the up head's
  ASSERT_EQ(S.second_harmonic.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(S.second_harmonic[i].head, i < 2 ? "" : "up") << i;
    EXPECT_EQ(S.second_harmonic[i].segment, i % 2 == 0 ? "WH-pair-A" : "WH-pair-B") << i;
    EXPECT_EQ(S.second_harmonic[i].regressed, i == 2) << i;
  }
}

// The real casts: WS1501 gives the same answer for both heads with its SADCP
// and without (within the sigma of the run without), AB1502 (no SADCP at
// all) runs end to end through the command line and prints each head.
TEST(WithoutSadcp, RealDualHeadCasts) {
  REQUIRE_SHARED();
  CruiseConfig with = readCruiseConfig(compasscal_test::sourceDir() + "/configs/ws1501.yaml");
  const CruiseConfig without = withoutSadcp(with);
  const CruiseResult A = runQuiet(with), B = runQuiet(without);
  ASSERT_TRUE(A.dual_head && B.dual_head);
  ASSERT_EQ(A.stations.size(), 1u);
  const StationResult &a = A.stations[0], &b = B.stations[0];
  ASSERT_TRUE(a.has_up_joint && b.has_up_joint);
  EXPECT_EQ(a.evidence.find("sadcp"), 0u);
  EXPECT_EQ(b.evidence.find("sadcp"), std::string::npos);
  // one station whose package hardly turned (0.44 turns: no oscillation
  // evidence): with its SADCP or without, neither head's heading dependence
  // is identifiable (docs/design.md §4.5), and both runs say so for both
  // heads instead of printing the prior's numbers
  for (int h = 0; h < 2; ++h) {
    for (const StationResult* st : {&a, &b}) {
      const JointStationFit& f = h ? st->up_joint : st->joint;
      EXPECT_TRUE(std::isnan(f.a_deg) && std::isnan(f.sa_deg)) << h << " " << f.a_deg;
      EXPECT_EQ(f.covariance_note.rfind("not identifiable: 1 station", 0), 0u) << f.covariance_note;
    }
  }
  // what the compass comparison does identify, the mounting azimuth, agrees
  ASSERT_TRUE(std::isfinite(B.dual_head_fit.mounting[0].sd_deg));
  EXPECT_LT(std::fabs(A.dual_head_fit.mounting[0].deg - B.dual_head_fit.mounting[0].deg),
            B.dual_head_fit.mounting[0].sd_deg);
  // the mounting azimuth is LDEO_IX's -96° within a degree either way
  EXPECT_NEAR(A.dual_head_fit.mounting[0].deg, -96, 1.5);
  EXPECT_NEAR(B.dual_head_fit.mounting[0].deg, -96, 1.5);

  const std::string out = compasscal_test::tempFolder("ab1502");
  const std::string cmd = std::string(COMPASSCAL_BINARY) + " run " +
                          compasscal_test::sourceDir() + "/configs/ab1502.yaml --out " + out +
                          " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string text;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) text += buf;
  EXPECT_EQ(::pclose(p), 0) << text;
  EXPECT_NE(text.find("no shipboard ADCP"), std::string::npos) << text;
  // one cast, no SADCP, no spinning: only the heads' difference is known
  EXPECT_NE(text.find("down head: no (a, b): not identifiable"), std::string::npos) << text;
  EXPECT_NE(text.find("up head:   no (a, b): not identifiable"), std::string::npos) << text;
  EXPECT_NE(text.find("note (down): not identifiable: 1 station"), std::string::npos) << text;
  EXPECT_NE(text.find("mounting azimuth"), std::string::npos) << text;
  EXPECT_NE(text.find("compass comparison: up - down"), std::string::npos) << text;
  // what it lacks is said, not printed as nan (the closed-form constant and
  // the grid need the SADCP)
  EXPECT_NE(text.find("constant offset: none (no SADCP comparison)"), std::string::npos) << text;
  EXPECT_NE(text.find("sinusoid: grid: none; joint: not identifiable"), std::string::npos) << text;
  for (const char* nan : {" nan", "-nan", "(nan", "=nan"})
    EXPECT_EQ(text.find(nan), std::string::npos) << nan << "\n" << text;
  std::ifstream csv(out + "/stations.csv");
  std::string header;
  std::getline(csv, header);
  for (const char* col : {"up_joint_a_deg", "up_joint_b_deg", "up_joint_sa_deg", "up_joint_sb_deg",
                          "up_joint_rho", "evidence"})
    EXPECT_NE(header.find(col), std::string::npos) << col;
}

// A cruise whose SADCP covers only its first half: the SADCP is used where
// it is, the second half rests on the LADCP-only evidence (said so), and
// Table 1 counts only the stations with SADCP.
TEST(WithoutSadcp, PartialSadcpCoverage) {
  const Scenario s = compasscal_test::smallScenario(16, 3000, -2000, 99);
  SimulatedCruise sim = simulateCruise(s);
  const double cut = 0.5 * (sim.truth[7].time + sim.truth[8].time);
  SadcpProfiles& p = sim.sadcp;
  std::size_t keep = 0;
  while (keep < p.profiles() && p.time[keep] < cut) ++keep;
  p.time.resize(keep);
  p.lat.resize(keep);
  p.lon.resize(keep);
  p.depth.resize(keep * p.cells);
  p.u.resize(keep * p.cells);
  p.v.resize(keep * p.cells);
  const std::string dir = compasscal_test::tempFolder("partial");
  writeSimulatedCruise(sim, s, dir);
  // the ship's GPS, as the SADCP's positions no longer cover the cruise
  {
    std::ofstream gps(dir + "/gps.csv");
    gps << "time,lat,lon\n";
    gps.precision(12);
    for (const NavFix& f : sim.navigation.fixes) gps << f.time << ',' << f.lat << ',' << f.lon << '\n';
  }
  CruiseConfig c = readCruiseConfig(dir + "/cruise.yaml");
  c.navigation = NavigationSource::kCsv;
  c.navigation_file = dir + "/gps.csv";
  const CruiseResult R = runQuiet(c);
  ASSERT_EQ(R.stations.size(), 16u);
  int with = 0;
  for (const auto& st : R.stations) {
    ASSERT_FALSE(st.skipped) << st.number << ": " << st.skip_reason;
    const bool has = st.evidence.find("sadcp") != std::string::npos;
    EXPECT_EQ(has, st.truth.time < cut) << st.number;
    with += has;
    if (!has) {
      EXPECT_NE(st.reduction.cast_reason[2].find("no SADCP profile"), std::string::npos);
    }
  }
  EXPECT_EQ(with, 8);
  // the cross-validation scores only the stations with SADCP (a station
  // without scored every model 0 until 2026-12-24)
  ASSERT_TRUE(R.choice.done) << R.choice.note;
  int compared = 0;
  for (const auto& sc : R.choice.comparison)
    for (const auto& m : sc.score) {
      if (!m.ok) continue;
      ++compared;
      EXPECT_LE(m.stations, 8) << m.model;
    }
  EXPECT_GT(compared, 0);
  EXPECT_TRUE(R.config.joint.heading_oscillation);
  ASSERT_FALSE(R.evidence_notes.empty());
  EXPECT_NE(R.evidence_notes[0].find("8 of 16 stations have no SADCP"), std::string::npos)
      << R.evidence_notes[0];
  for (const auto& row : R.table1) {
    if (row.model == FitModel::kOrig && row.cast == CastWindow::kMean) {
      EXPECT_EQ(row.n, 8);
    }
  }
}

// The dual-head run where the recommended model has no fit per head
// (docs/design.md §14): segment WH-pair-B's down head given only a mounting
// offset (no field, so its error is a constant) and a perfect up head; the
// model choice then recommends the constant there, which turns the down
// head only.  The up head keeps its own sinusoid in the recommended
// correction, and the run says so once, as a warning naming the segment.
TEST(WithoutSadcp, DualHeadConstantRecommendedUpHeadKeepsItsOwnSinusoid) {
  REQUIRE_SHARED();
  Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
  s.seed = 77;
  ASSERT_EQ(s.compasses.size(), 2u);
  CompassSpec& b = s.compasses[1];
  b.bf_start_nT = b.bf_end_nT = b.br_start_nT = b.br_end_nT = 0;
  b.mounting_deg = 4.0;
  const std::string dir = compasscal_test::tempFolder("dualconst");
  writeSimulatedCruiseRaw(simulateCruise(s), s, dir);
  const CruiseResult R = runQuiet(readCruiseConfig(dir + "/cruise.yaml"));
  ASSERT_TRUE(R.dual_head);
  ASSERT_EQ(R.choice.recommended.size(), 2u);
  ASSERT_EQ(R.choice.recommended[1], "constant") << "segment WH-pair-B";
  int warned = 0;
  for (const std::string& w : R.warnings)
    warned += w.find("segment WH-pair-B: the recommended model constant has no fit per head") == 0;
  EXPECT_EQ(warned, 1);
  int in_b = 0;
  for (const auto& st : R.stations) {
    if (st.segment != "WH-pair-B" || !st.best.ok) continue;
    ++in_b;
    ASSERT_TRUE(st.has_up_joint) << st.number;
    EXPECT_TRUE(st.best.per_head) << st.number;
    EXPECT_NEAR(st.best.up_heading.correction(0.0), st.up_joint.a_deg, 1e-9) << st.number;
    EXPECT_NEAR(st.best.up_heading.correction(90.0), st.up_joint.b_deg, 1e-9) << st.number;
    // the down head by the constant: the simulated mounting offset, within its sigma
    EXPECT_NEAR(st.best.heading.correction(37.0), st.best.heading.correction(217.0), 1e-9);
    EXPECT_NEAR(st.best.heading.correction(0.0), s.compasses[1].mounting_deg, 1.0) << st.number;
  }
  EXPECT_EQ(in_b, s.compasses[1].stations);
}
