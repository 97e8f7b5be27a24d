#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <netcdf>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/app/station_columns.h"
#include "compasscal/app/station_warnings.h"
#include "compasscal/report/cruise_report.h"
#include "compasscal/report/output_tables.h"
#include "compasscal/simulate/simulator.h"
#include "compasscal/solvers/hard_iron_fit.h"
#include "fixtures.h"

using namespace compasscal;

namespace {
const Table1Row& row(const CruiseResult& R, const std::string& seg, FitModel m,
                     CastWindow w = CastWindow::kMean) {
  for (const auto& r : R.table1)
    if (r.segment == seg && r.model == m && r.cast == w) return r;
  throw std::runtime_error("no Table 1 row " + seg);
}
std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
int runCli(const std::string& args) {
  const std::string cmd = std::string(COMPASSCAL_BINARY) + " " + args + " >/dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
/// Each segment's hard-iron walk drift (nT/day) against the simulated
/// field's steady change (a linear ramp through the segment), within 3 sigma.
void expectDriftsAtSimulatedRates(const CruiseResult& R, const char* tag) {
  for (const HardIronWalkDrift& d : R.hard_iron_walk.drift) {
    const StationResult *first = nullptr, *last = nullptr;
    for (const auto& st : R.stations) {
      if (st.segment_index != d.segment) continue;
      if (!first) first = &st;
      last = &st;
    }
    ASSERT_TRUE(first && last && last != first);
    const double days = (last->truth.time - first->truth.time) / 86400.0;
    const double rate_f = (last->truth.bf_nT - first->truth.bf_nT) / days;
    const double rate_r = (last->truth.br_nT - first->truth.br_nT) / days;
    EXPECT_NEAR(d.bf_nT_per_day, rate_f, 3 * d.bf_sd_nT_per_day) << d.segment;
    EXPECT_NEAR(d.br_nT_per_day, rate_r, 3 * d.br_sd_nT_per_day) << d.segment;
    std::cout << tag << " drift " << d.bf_nT_per_day << " +- " << d.bf_sd_nT_per_day << ", "
              << d.br_nT_per_day << " +- " << d.br_sd_nT_per_day << " nT/day (simulated "
              << rate_f << ", " << rate_r << ")\n";
  }
}
}  // namespace

// The sign convention by physics: a spurious field in package coordinates
// makes the compass wrong; the exact correction from that field, applied as
// w_true = w_measured exp(-iC), restores agreement with the SADCP, and the
// opposite sense makes it worse than no correction at all.
TEST(EndToEnd, SignConventionByPhysics) {
  CruiseConfig c;
  c.simulate = true;
  // strong on-station steaming: the packages kite, so the error biases the mean
  c.scenario = compasscal_test::smallScenario(
      10, 7000, 3000, 21, 0.03,
      "drift: {mean_m_s: 0.5, sd_m_s: 0.1}\npackage: {spin_probability_fast: 0, fast_drift_m_s: 0.2}\n");
  RunOptions o;
  const CruiseResult R = runCruise(c, o);
  double right = 0, wrong = 0, orig = 0;
  int n = 0;
  for (const auto& st : R.stations) {
    ASSERT_FALSE(st.skipped) << st.skip_reason;
    const VirtualCast& vc = st.reduction.cast[2];
    const HeadingModel m = st.truth.model();
    const HeadingModel opposite = HeadingModel::hardIron(-m.bf_nT, -m.br_nT, m.H_nT);
    right += std::norm(vc.evaluate(m) - vc.sadcp);
    wrong += std::norm(vc.evaluate(opposite) - vc.sadcp);
    orig += std::norm(vc.evaluateConstant(0) - vc.sadcp);
    ++n;
  }
  right = std::sqrt(right / n);
  wrong = std::sqrt(wrong / n);
  orig = std::sqrt(orig / n);
  EXPECT_LT(right, 0.03);
  EXPECT_GT(orig, 3 * right);
  EXPECT_GT(wrong, orig);
}

// The paper's three-compass cruise: the grid (with its running mean) brings
// Table 1's mean magnitude to within 1.5x of the truth row in every segment,
// and well below the original where that is large.  The grid's per-station
// (a, b) are poorly determined on many stations (docs/design.md §3): the test states
// how poorly rather than hiding it.
TEST(EndToEnd, Kn9710GridTable1) {
  REQUIRE_SHARED();  // the scenario uses IGRF13 from ../shared/data/magnetic
  CruiseConfig c;
  c.simulate = true;
  c.scenario = readScenario(compasscal_test::sourceDir() + "/configs/sim_kn9710.yaml");
  c.segments = {{"TCM2-orig", 1, 74}, {"TCM2-repl", 75, 124}, {"KVH-second", 125, 160}};
  RunOptions o;
  const CruiseResult R = runCruise(c, o);
  ASSERT_EQ(R.stations.size(), 160u);
  EXPECT_EQ(R.skipped(), 0);
  for (const auto& seg : c.segments) {
    const auto& grid = row(R, seg.name, FitModel::kGrid);
    const auto& truth = row(R, seg.name, FitModel::kTruth);
    const auto& orig = row(R, seg.name, FitModel::kOrig);
    EXPECT_EQ(grid.n, seg.last_station - seg.first_station + 1);
    EXPECT_LT(grid.mean_mag, 1.5 * truth.mean_mag) << seg.name;
    EXPECT_GT(grid.mean_mag, truth.mean_mag / 1.5) << seg.name;
    if (orig.mean_mag > 5.0) {
      EXPECT_LT(grid.mean_mag, 0.35 * orig.mean_mag) << seg.name;
    }
  }
  // the large-error segments really are large, as in the paper (10-13 cm/s)
  EXPECT_GT(row(R, "TCM2-orig", FitModel::kOrig).mean_mag, 8.0);
  // honest about identifiability: a station's own grid minimum is often far
  // from the truth, the running mean helps
  int far_own = 0, far_rm = 0;
  for (const auto& st : R.stations) {
    far_own += std::hypot(st.grid_station_a_deg - st.truth.a_deg,
                          st.grid_station_b_deg - st.truth.b_deg) > 10;
    far_rm += std::hypot(st.grid_a_deg - st.truth.a_deg, st.grid_b_deg - st.truth.b_deg) > 10;
  }
  EXPECT_GT(far_own, 20) << "per-station grids are poorly determined on many stations";
  EXPECT_LT(far_rm, far_own);
  ASSERT_EQ(R.ab_errors.size(), 12u);  // grid, joint, hard_iron and recommended per segment
  for (const auto& e : R.ab_errors) EXPECT_GT(e.rms_deg, 0.05);
  // the joint fit beats the grid against the truth in every segment, and its
  // Table 1 is at the truth's level
  for (std::size_t i = 0; i < R.ab_errors.size(); i += 4) {
    EXPECT_EQ(R.ab_errors[i].estimator, "grid");
    EXPECT_EQ(R.ab_errors[i + 1].estimator, "joint");
    EXPECT_EQ(R.ab_errors[i + 2].estimator, "hard_iron");
    EXPECT_EQ(R.ab_errors[i + 3].estimator, "recommended");
    EXPECT_LT(R.ab_errors[i + 1].rms_deg, R.ab_errors[i].rms_deg) << R.ab_errors[i].segment;
  }
  for (const auto& seg : c.segments)
    EXPECT_LT(row(R, seg.name, FitModel::kJoint).mean_mag,
              1.15 * row(R, seg.name, FitModel::kTruth).mean_mag) << seg.name;
  EXPECT_TRUE(R.joint.converged) << R.joint.termination;
  // the physical fit with a random walk in nT: its first harmonic is closer
  // to the truth than the joint sinusoid in every segment (the truth is a
  // spurious field, and asin is the exact model), and its Table 1 is at the
  // truth's level (the joint here without the heading-oscillation evidence,
  // the default)
  ASSERT_TRUE(R.hard_iron_done) << R.hard_iron_note;
  // the walk's coverage, counted here; with the drift term it is calibrated
  {
    int n = 0, in = 0;
    for (const auto& st : R.stations) {
      if (!st.hard_iron_walk || !std::isfinite(st.hard_iron_bf_sd_nT)) continue;
      const Eigen::Matrix2d C = (Eigen::Matrix2d() << std::pow(st.hard_iron_bf_sd_nT, 2),
                                 st.hard_iron_rho * st.hard_iron_bf_sd_nT * st.hard_iron_br_sd_nT,
                                 st.hard_iron_rho * st.hard_iron_bf_sd_nT * st.hard_iron_br_sd_nT,
                                 std::pow(st.hard_iron_br_sd_nT, 2)).finished();
      const Eigen::Vector2d d(st.truth.bf_nT - st.hard_iron_bf_nT, st.truth.br_nT - st.hard_iron_br_nT);
      ++n;
      in += d.dot(C.ldlt().solve(d)) <= 5.991464547;
    }
    ASSERT_EQ(n, 160);
    EXPECT_NEAR(R.hard_iron_coverage95, static_cast<double>(in) / n, 1e-12);
    // one cruise (its misses come in blocks of neighbours): the 0.90-0.98
    // band is asserted pooled over cruises (EndToEnd.CoverageOnSmallCruises)
    EXPECT_GE(R.hard_iron_coverage95, 0.90);
    std::cout << "[hard iron walk] true field inside the 95% ellipse: " << in << " of " << n << "\n";
  }
  // the drift of each segment's walk against the simulated field's steady
  // change (the scenario ramps it linearly through the segment), within 3 sigma
  ASSERT_EQ(R.hard_iron_walk.drift.size(), 3u);
  expectDriftsAtSimulatedRates(R, "[hard iron walk]");
  for (int g = 0; g < 3; ++g) {
    double e_hi = 0, e_j = 0;
    int n = 0;
    for (const auto& st : R.stations) {
      if (st.segment_index != g || !st.hard_iron_walk) continue;
      double a, b;
      firstHarmonic(HeadingModel::hardIron(st.hard_iron_bf_nT, st.hard_iron_br_nT, st.H_nT), &a, &b);
      e_hi += std::pow(a - st.truth.a_deg, 2) + std::pow(b - st.truth.b_deg, 2);
      e_j += std::pow(st.joint.a_deg - st.truth.a_deg, 2) + std::pow(st.joint.b_deg - st.truth.b_deg, 2);
      ++n;
    }
    ASSERT_EQ(n, c.segments[g].last_station - c.segments[g].first_station + 1);
    // where the error is large the exact model beats the sinusoid; KVH's is
    // about 3 deg (|b|/H about 0.05), where asin(x) - x = x^3/6 is 0.001 deg: the same model
    // (6.82 against 6.73 deg^2 summed over 36 stations with the oscillation
    // factors by the evidence, 2026-12-24): within 10% there
    if (g < 2)
      EXPECT_LT(e_hi, e_j) << c.segments[g].name;
    else
      EXPECT_LT(e_hi, 1.1 * e_j) << c.segments[g].name;
    EXPECT_NEAR(R.ab_errors[4 * g + 2].rms_deg, std::sqrt(e_hi / n), 1e-9);  // the reported row
    EXPECT_LT(row(R, c.segments[g].name, FitModel::kHardIron).mean_mag,
              1.15 * row(R, c.segments[g].name, FitModel::kTruth).mean_mag);
  }
  // the corrected profile averaged over the SADCP layer is the corrected
  // mean virtual cast (profile by direct reprocessing; cast by the operators)
  // (and the same for the hard-iron-corrected profile and virtual cast)
  auto layerMean = [](const std::vector<Complex>& p, double dz) {
    Complex m(0, 0);
    int n = 0;
    for (std::size_t k = 0; k < p.size(); ++k) {
      const double z = k * dz;
      if (z < 30 || z > 300 || !std::isfinite(p[k].real())) continue;
      m += p[k];
      ++n;
    }
    return m / double(n);
  };
  int checked = 0;
  for (const auto& st : R.stations) {
    if (!st.in_joint || st.profile_joint.empty()) continue;
    for (FitModel model : {FitModel::kJoint, FitModel::kHardIron}) {
      const auto& p = model == FitModel::kJoint ? st.profile_joint : st.profile_hard_iron;
      ASSERT_EQ(p.size(), st.profile_joint.size()) << st.number;
      const Complex vc = st.misfit[int(model)][2] + st.reduction.cast[2].sadcp;
      EXPECT_LT(std::abs(layerMean(p, st.profile_dz) - vc), 0.003) << st.number;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 160);
  // corrected.nc carries them: the hard-iron profile read back equals the run's
  {
    const std::string path = compasscal_test::tempFolder("corrected") + "/corrected.nc";
    writeCorrectedNetcdf(R, path);
    netCDF::NcFile nc(path, netCDF::NcFile::read);
    const netCDF::NcVar u = nc.getVar("u_hard_iron");
    ASSERT_FALSE(u.isNull());
    const std::size_t K = u.getDim(1).getSize();
    std::vector<double> vals(u.getDim(0).getSize() * K);
    u.getVar(vals.data());
    const StationResult& s0 = R.stations[0];
    ASSERT_TRUE(s0.in_joint);
    int compared = 0;
    for (std::size_t k = 0; k < s0.profile_hard_iron.size() && k < K; ++k) {
      if (!std::isfinite(s0.profile_hard_iron[k].real())) continue;
      EXPECT_EQ(vals[k], s0.profile_hard_iron[k].real()) << k;
      ++compared;
    }
    EXPECT_GT(compared, 10);
    EXPECT_FALSE(nc.getVar("ladcp_v_hard_iron").isNull());
  }
}

// The command line: simulate into files, run on them, outputs are complete;
// a bad config is refused with exit code 2 before any work.
TEST(EndToEnd, CommandLineSimulateAndRun) {
  const std::string dir = compasscal_test::tempFolder("cli");
  {
    std::ofstream s(dir + "/scn.yaml");
    s << "scenario: cli\nseed: 3\nstart_time: 2001-05-01T00:00:00Z\n"
         "track: [[50, -30], [51, -31]]\n"
         "magnetic: {horizontal_field_nT: 18000, declination_deg: -10}\n"
         "compasses:\n  - {name: A, stations: 4, spurious_field_nT: {forward: [3000, 3000], starboard: [0, 0]}}\n"
         "  - {name: B, stations: 3, ab_deg: {a: [5, 5], b: [-5, -5]}}\n"
         "cast: {depth_m: [500, 700], ensemble_s: 3}\n";
  }
  ASSERT_EQ(runCli("simulate " + dir + "/scn.yaml --out " + dir + "/sim"), 0);
  for (const char* f : {"/sim/cruise.yaml", "/sim/sadcp.nc", "/sim/truth.csv",
                        "/sim/ladcp/sta_001.nc", "/sim/ladcp/sta_007.nc"})
    EXPECT_TRUE(std::ifstream(dir + f).good()) << f;
  ASSERT_EQ(runCli("run " + dir + "/sim/cruise.yaml --out " + dir + "/out --quiet"), 0);
  const std::string stations = slurp(dir + "/out/stations.csv");
  EXPECT_NE(stations.find("station,time,lat,lon,segment"), std::string::npos);
  EXPECT_NE(stations.find("const_deg,const_sd_deg,const_scan_deg,grid_a_deg,grid_b_deg"), std::string::npos);
  EXPECT_NE(stations.find("package_turns,flow_past_package_ms"), std::string::npos);
  int lines = 0;
  for (char ch : stations) lines += ch == '\n';
  EXPECT_EQ(lines, 8);  // header + 7 stations
  const std::string t1 = slurp(dir + "/out/table1.csv");
  EXPECT_NE(t1.find("A,mean,truth,4,"), std::string::npos) << t1;
  EXPECT_NE(t1.find("B,mean,heading_dependent_grid,3,"), std::string::npos);
  const std::string js = slurp(dir + "/out/summary.json");
  for (const char* k : {"\"timings_s\"", "\"read\"", "\"reduce\"", "\"constant\"", "\"grid\"",
                        "\"software\"", "\"counts\"", "\"seconds_covariance\"",
                        "block-tridiagonal inverse of J^T J"})
    EXPECT_NE(js.find(k), std::string::npos) << k;
  EXPECT_TRUE(std::ifstream(dir + "/out/corrected.nc").good());
  {
    // corrected.nc: the joint-corrected profiles and casts; no hard-iron
    // variables, since these simulated files carry no magnetic model (no H)
    netCDF::NcFile nc(dir + "/out/corrected.nc", netCDF::NcFile::read);
    for (const char* v : {"u", "v", "u_orig", "v_orig", "ladcp_u", "sadcp_u", "a", "b", "a_sd"})
      EXPECT_FALSE(nc.getVar(v).isNull()) << v;
    EXPECT_TRUE(nc.getVar("u_hard_iron").isNull());
  }
  EXPECT_NE(slurp(dir + "/out/exports.csv").find("ldeo_hdg_offset_deg,ladcpproc_c,codas_angle_0_deg"),
            std::string::npos);
  EXPECT_NE(slurp(dir + "/out/deviation_table.csv").find("measured_heading_deg,joint_correction_deg"),
            std::string::npos);
  // a joint fit that cannot converge in one iteration: outputs, exit code 3
  {
    std::ofstream cfg(dir + "/sim/cruise1.yaml");
    cfg << slurp(dir + "/sim/cruise.yaml");
    cfg << "model: {joint: {max_iterations: 1, start: zero}}\n";
  }
  EXPECT_EQ(runCli("run " + dir + "/sim/cruise1.yaml --out " + dir + "/out1 --quiet"), 3);
  EXPECT_TRUE(std::ifstream(dir + "/out1/stations.csv").good());
  EXPECT_NE(slurp(dir + "/out1/summary.json").find("\"converged\": false"), std::string::npos);
  // no temporary files left behind
  EXPECT_EQ(std::system(("ls " + dir + "/out | grep -q tmp").c_str()) == 0, false);

  // bad config: exit 2, nothing written
  {
    std::ofstream b(dir + "/bad.yaml");
    b << "cruise: x\ninputs: {ladcp: {files: \"nope/*.nc\"}, sadcp: {file: nope.nc}}\n";
  }
  EXPECT_EQ(runCli("run " + dir + "/bad.yaml --out " + dir + "/badout"), 2);
  EXPECT_FALSE(std::ifstream(dir + "/badout/stations.csv").good());
  EXPECT_EQ(runCli("run"), 2);
  // a corrupt LADCP file is skipped and listed, not a crash
  { std::ofstream junk(dir + "/sim/ladcp/sta_999.nc"); junk << "not netcdf"; }
  ASSERT_EQ(runCli("run " + dir + "/sim/cruise.yaml --out " + dir + "/out2 --quiet"), 0);
  const std::string st2 = slurp(dir + "/out2/stations.csv");
  EXPECT_NE(st2.find("sta_999.nc"), std::string::npos) << "skipped file listed with its reason";
}

// exports.csv carries the recommended model (each station's best_*) and the
// deviation cards by name, beside the other models (issue 8 item 2; the
// README's exports description): a run on the 18-station kn9710, which has
// a magnetic model, so the physical card is fitted too.
TEST(EndToEnd, ExportsCarryTheRecommendedModelAndTheCards) {
  REQUIRE_SHARED();
  const std::string dir = compasscal_test::tempFolder("exports");
  ASSERT_EQ(runCli("simulate " + compasscal_test::sourceDir() +
                   "/configs/sim_kn9710_18.yaml --seed 77 --out " + dir + "/sim"),
            0);
  ASSERT_EQ(runCli("run " + dir + "/sim/cruise.yaml --out " + dir + "/out --quiet"), 0);
  // stations.csv: station -> best_a_deg of stations with a recommended model
  std::map<std::string, double> best_a;
  {
    std::ifstream in(dir + "/out/stations.csv");
    std::string line;
    std::getline(in, line);
    std::vector<std::string> head;
    std::stringstream hs(line);
    for (std::string f; std::getline(hs, f, ',');) head.push_back(f);
    const auto col = [&](const char* name) {
      return static_cast<std::size_t>(std::find(head.begin(), head.end(), name) - head.begin());
    };
    const std::size_t ks = col("station"), km = col("best_model"), ka = col("best_a_deg");
    ASSERT_LT(ka, head.size());
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::stringstream ls(line);
      for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
      if (f.size() > ka && !f[km].empty()) best_a[f[ks]] = std::stod(f[ka]);
    }
  }
  ASSERT_FALSE(best_a.empty());
  std::map<std::string, double> rec_a;
  int cards = 0;
  {
    std::ifstream in(dir + "/out/exports.csv");
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::stringstream ls(line);
      for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
      ASSERT_GE(f.size(), 6u) << line;
      if (f[2] == "recommended") rec_a[f[0]] = std::stod(f[4]);
      cards += f[2] == "deviation_card" || f[2] == "five_term";
    }
  }
  EXPECT_EQ(rec_a.size(), best_a.size());
  for (const auto& [station, a] : best_a) {
    ASSERT_TRUE(rec_a.count(station)) << "station " << station;
    EXPECT_NEAR(rec_a[station], a, 1e-3) << "station " << station;
  }
  EXPECT_GT(cards, 0);
}

// Covariance calibration: over several simulated cruises (seeds the other
// tests do not use) the truth lies inside the joint fit's 95% ellipse for
// 90-98% of the stations.  The cruises are those where the sinusoid is the
// true model (kn9705's (a, b) walk).  With a spurious field the truth is the
// first harmonic of the exact hard-iron error, which differs from the best
// sinusoid on the headings a cast samples; where that error reaches 40-60 deg
// (kn9710's TCM2 compasses) the model error exceeds the statistical sigma and
// coverage drops below 90%; see benchmarks/RESULTS.md.  Ten cruises
// (seeds 11-20; three until 2026-12-24): a cruise's stations miss together,
// and with the oscillation evidence's level chosen by the evidence seeds
// 11-13 alone held 0.883 while ten hold 0.920 and twenty unseen ones
// (97001-97020) 0.927.  With the oscillation rows' scatter as a floor in
// the covariance (2026-12-25) the ten hold 0.947 (worst cruise 0.736 ->
// 0.892).
TEST(EndToEnd, JointCovarianceCoverage) {
  REQUIRE_SHARED();
  int n = 0;
  double inside = 0;
  for (unsigned seed = 11; seed <= 20; ++seed) {
    const char* name = "sim_kn9705";
    CruiseConfig c;
    c.simulate = true;
    c.scenario = readScenario(compasscal_test::sourceDir() + "/configs/" + name + ".yaml");
    compasscal_test::withoutModelChoice(&c);  // the joint fit's coverage only (saves the cards)
    c.scenario.seed = seed;
    RunOptions o;
    const CruiseResult R = runCruise(c, o);
    ASSERT_TRUE(std::isfinite(R.joint_coverage95));
    int m = 0;
    for (const auto& st : R.stations) m += st.in_joint && std::isfinite(st.joint.sa_deg);
    inside += R.joint_coverage95 * m;
    n += m;
  }
  const double coverage = inside / n;
  EXPECT_GE(coverage, 0.90) << n << " stations";
  EXPECT_LE(coverage, 0.98) << n << " stations";
}

// With the walk per station (model.joint.step: station) the walks' drifts
// still read per day: the per-station drift times the segment's stations
// per day.  On sim_kn9710, whose fields the simulator ramps linearly in
// station number, the hard-iron walk's drift of each segment lies within
// 3 sigma of the simulated field's change per day (as with the walk per
// sqrt(day), EndToEnd.Kn9710GridTable1); left per station, it was 5-6
// times too small under a per-day name.
TEST(EndToEnd, WalkPerStationDriftReadsPerDay) {
  REQUIRE_SHARED();
  CruiseConfig c;
  c.simulate = true;
  c.scenario = readScenario(compasscal_test::sourceDir() + "/configs/sim_kn9710.yaml");
  c.segments = {{"TCM2-orig", 1, 74}, {"TCM2-repl", 75, 124}, {"KVH-second", 125, 160}};
  compasscal_test::withoutModelChoice(&c);
  c.joint.step = c.hard_iron_walk.step = WalkStep::kStation;
  RunOptions o;
  o.profiles = false;
  const CruiseResult R = runCruise(c, o);
  ASSERT_EQ(R.hard_iron_walk.drift.size(), 3u);
  expectDriftsAtSimulatedRates(R, "[walk per station]");
}

// The physical fit recovers the spurious field (nT) that made the compass
// wrong, and with it explains the data as well as the truth does.
TEST(EndToEnd, HardIronFitRecoversTheField) {
  CruiseConfig c;
  c.simulate = true;
  c.scenario = compasscal_test::smallScenario(
      16, 6000, -4000, 33, 0.03,
      "drift: {mean_m_s: 0.45, sd_m_s: 0.15, group_stations: [3, 6]}\n"
      "package: {spin_probability_fast: 0.1, fast_drift_m_s: 0.25}\n");
  RunOptions o;
  const CruiseResult R = runCruise(c, o);
  ASSERT_TRUE(R.hard_iron_done) << R.hard_iron_note;
  ASSERT_TRUE(R.hard_iron.converged) << R.hard_iron.termination;
  const HardIronSegmentFit& g = R.hard_iron.segment[0];
  EXPECT_EQ(g.stations, 16);
  std::cout << "[hard iron] forward " << g.bf_nT << " +- " << g.sbf_nT << " nT, starboard "
            << g.br_nT << " +- " << g.sbr_nT << " nT (truth 6000, -4000)\n";
  ASSERT_TRUE(std::isfinite(g.sbf_nT)) << g.note;
  EXPECT_NEAR(g.bf_nT, 6000, std::max(4 * g.sbf_nT, 300.0));
  EXPECT_NEAR(g.br_nT, -4000, std::max(4 * g.sbr_nT, 300.0));
  EXPECT_LT(g.sbf_nT, 500);
  EXPECT_LT(row(R, "all", FitModel::kHardIron).mean_mag,
            1.2 * row(R, "all", FitModel::kTruth).mean_mag);
  EXPECT_LT(row(R, "all", FitModel::kHardIron).mean_mag,
            0.5 * row(R, "all", FitModel::kOrig).mean_mag);
}

// The joint fit with the heading-oscillation evidence (config
// model.joint.heading_oscillation): on the paper's three-compass cruise the
// spinning stations pin (a, b) down and the error against the truth falls
// in every segment.
TEST(EndToEnd, HeadingOscillationSharpensTheJointFit) {
  REQUIRE_SHARED();
  CruiseConfig c;
  c.simulate = true;
  c.scenario = readScenario(compasscal_test::sourceDir() + "/configs/sim_kn9710.yaml");
  compasscal_test::withoutModelChoice(&c);  // the joint sinusoid only
  c.scenario.seed = 21;
  c.segments = {{"TCM2-orig", 1, 74}, {"TCM2-repl", 75, 124}, {"KVH-second", 125, 160}};
  c.hard_iron_enabled = false;
  RunOptions o;
  o.profiles = false;
  c.joint.heading_oscillation = false;
  const CruiseResult without = runCruise(c, o);
  c.joint.heading_oscillation = true;
  const CruiseResult with = runCruise(c, o);
  for (std::size_t i = 0; i < with.ab_errors.size(); ++i) {
    if (with.ab_errors[i].estimator != "joint") continue;
    EXPECT_LT(with.ab_errors[i].rms_deg, without.ab_errors[i].rms_deg) << with.ab_errors[i].segment;
    std::cout << "[oscillation] " << with.ab_errors[i].segment << ": joint (a, b) RMS "
              << without.ab_errors[i].rms_deg << " -> " << with.ab_errors[i].rms_deg << " deg\n";
  }
  int used = 0;
  for (const auto& st : with.stations) used += st.reduction.oscillation.ok;
  EXPECT_GT(used, 20);
}

// The oscillation evidence's own level by the evidence
// (model.joint.oscillation_sigma_factors, docs/design.md §4.3): on kn9705
// the spinning stations' estimates scatter about the simulator's truth by
// less than their stated (Newey-West) sigmas; the factor the evidence picks
// for the joint sinusoid lies within one step of the ladder (x sqrt 2) of
// that scatter's own, sqrt(chi^2 / 2n) against the truth.
TEST(EndToEnd, OscillationSigmaFactorMatchesTheScatterAboutTheTruth) {
  REQUIRE_SHARED();
  CruiseConfig c;
  c.simulate = true;
  c.scenario = readScenario(compasscal_test::sourceDir() + "/configs/sim_kn9705.yaml");
  compasscal_test::withoutModelChoice(&c);
  c.scenario.seed = 31;
  c.hard_iron_enabled = false;
  c.joint.oscillation_sigma_factors = {0.354, 0.5, 0.707, 1, 1.41, 2};
  RunOptions o;
  o.profiles = false;
  const CruiseResult R = runCruise(c, o);
  double chi2 = 0;
  int n = 0;
  for (const auto& st : R.stations) {
    const HeadingOscillation& h = st.reduction.oscillation;
    if (!st.in_joint || !h.ok) continue;
    const double da = h.a_deg - st.truth.a_deg, db = h.b_deg - st.truth.b_deg;
    chi2 += h.info[0] * da * da + 2 * h.info[1] * da * db + h.info[2] * db * db;
    ++n;
  }
  ASSERT_GT(n, 30);
  const double scatter = std::sqrt(chi2 / (2 * n));
  ASSERT_EQ(R.joint.segment_step.size(), 1u);
  const double f = R.joint.segment_step[0].oscillation_sigma_factor;
  std::cout << "[oscillation sigmas] " << n << " stations: scatter about the truth x " << scatter
            << " of the stated sigmas, the evidence's factor " << f << "\n";
  EXPECT_LT(scatter, 0.9);  // the stated sigmas are conservative here ...
  EXPECT_GT(f / scatter, 1 / std::sqrt(2.0) - 1e-9);  // ... and the evidence sees it
  EXPECT_LT(f / scatter, std::sqrt(2.0) + 1e-9);
  // and the run's printed summary says the factor used
  char said[64];
  std::snprintf(said, sizeof said, "oscillation sigmas x %.2g", f);
  EXPECT_NE(formatTable1(R).find(said), std::string::npos) << said;
}

namespace {
/// An 18-station scenario of configs/ (8 + 6 + 4 stations) at a seed,
/// simulated in memory, its three compass segments as in the config.
CruiseConfig stations18(const std::string& config, unsigned seed) {
  CruiseConfig c;
  c.simulate = true;
  c.scenario = readScenario(compasscal_test::sourceDir() + "/configs/" + config);
  c.scenario.seed = seed;
  c.segments = {{"TCM2-orig", 1, 8}, {"TCM2-repl", 9, 14}, {"KVH-second", 15, 18}};
  return c;
}

/// The 18-station kn9710 (configs/sim_kn9710_18.yaml).
CruiseConfig kn9710Stations18(unsigned seed) { return stations18("sim_kn9710_18.yaml", seed); }

/// That cruise run without the corrected profiles.
CruiseResult runKn9710Stations18(unsigned seed) {
  RunOptions o;
  o.profiles = false;
  return runCruise(kn9710Stations18(seed), o);
}
}  // namespace

// Coverage on small cruises (issue 8; docs/design.md §4.3, §12.1): the
// 18-station kn9710 (8 + 6 + 4 stations, errors ramping 15 -> 60 deg within
// a day), twelve seeds of this test's own.  With the defaults (the walk's
// step by its evidence and marginalised, a drift per segment, the
// heading-oscillation evidence on, the model error seen from the models the
// cross-validation does not reject) the hard-iron walk's 95% ellipses hold
// the true field, and the joint sinusoid's and the recommended model's the
// truth's first harmonic, at 0.90-0.98 of the stations pooled (measured
// 0.938, 0.972 and 0.986 on 2026-12-23; the joint's was 0.84 without the model error,
// benchmarks/RESULTS.md "Coverage study").  Six seeds were too few: the
// misses come in blocks, and 6 x 18 stations gave 108 of 108 once.
TEST(EndToEnd, CoverageOnSmallCruises) {
  REQUIRE_SHARED();
  double joint_in = 0, joint_n = 0, hi_in = 0, hi_n = 0, rec_in = 0, rec_n = 0;
  for (unsigned seed : {61u, 62u, 63u, 64u, 65u, 66u, 67u, 68u, 69u, 70u, 71u, 72u}) {
    const CruiseConfig c = kn9710Stations18(seed);
    RunOptions o;
    o.profiles = false;
    const CruiseResult R = runCruise(c, o);
    EXPECT_TRUE(R.joint.converged) << R.joint.termination;
    ASSERT_EQ(R.joint_coverage_stations, 18) << "every station has its ellipse";
    // a segment whose walk reached the edge of the field's domain has no
    // walk ellipses, said (seed 61's TCM2-repl)
    int at_edge = 0;
    for (const JointSegmentStep& g : R.hard_iron_walk.segment_step)
      if (g.not_identifiable.find("edge of the model's domain") != std::string::npos)
        at_edge += g.stations;
    ASSERT_EQ(R.hard_iron_coverage_stations, 18 - at_edge);
    joint_in += R.joint_coverage95 * R.joint_coverage_stations;
    joint_n += R.joint_coverage_stations;
    hi_in += R.hard_iron_coverage95 * R.hard_iron_coverage_stations;
    hi_n += R.hard_iron_coverage_stations;
    rec_in += R.recommended_coverage95 * R.recommended_coverage_stations;
    rec_n += R.recommended_coverage_stations;
    for (const auto& w : R.warnings) {
      if (w.find("edge of the model's domain") != std::string::npos) continue;
      EXPECT_EQ(w.find("not identifiable"), std::string::npos) << w;
    }
  }
  std::cout << "[coverage, 18 stations x 12] joint " << joint_in / joint_n << ", hard-iron walk "
            << hi_in / hi_n << ", recommended " << rec_in / rec_n << " of " << rec_n << "\n";
  EXPECT_GE(hi_in / hi_n, 0.90);
  EXPECT_LE(hi_in / hi_n, 0.98);
  EXPECT_GE(joint_in / joint_n, 0.90);
  // Not the band's 0.98 either: the model error is one per segment, and
  // since its samples take the two fits' shared scatter into account
  // (Hausman's difference, 2026-12-24) the 18-station TCM2-orig's bulk is
  // over-wide (d^2 / median 0.19) while its tail is held: here 213 of 216
  // (0.986; 0.968 before), on unseen seeds 0.981 (99001-99030 and
  // 99101-99130).  This bound, too, guards against a gross excess.
  EXPECT_LE(joint_in / joint_n, 0.99);
  EXPECT_GE(rec_in / rec_n, 0.90);
  // Not the band's 0.98: on small cruises the recommended model's ellipses
  // are slightly conservative since a 4-8 station segment rejects a model
  // by Student t, not by 2 SE (a recommended constant had 0 +- 0 before):
  // here 212 of 216 (0.981; 0.977 before Hausman's difference), on the coverage study's unseen
  // seeds 0.986 (1041-1060), 0.983 (1001-1040) and 0.991 (40 stations),
  // benchmarks/RESULTS.md.  This bound guards against a gross excess.
  EXPECT_LE(rec_in / rec_n, 0.99);
}

// A segment where only the constant could be cross-validated (the
// 18-station kn9710 without SADCP, seed 97501: TCM2-repl has one spinning
// station, so holding it out leaves the heading-dependent models nothing
// to fit there) is no choice: the physical model (the hard-iron walk) is
// recommended as a prior choice, with its own sigma, and its ellipses hold
// the truth.  Until 2026-12-24 the constant was, its first harmonic 0 +- 0
// where the truth is 18-27 deg; then the joint sinusoid (5.5 deg RMS here
// against the walk's 7.9: on 18 stations the prior choice costs, on 40 it
// gains, benchmarks/RESULTS.md).
TEST(EndToEnd, OnlyTheConstantCrossValidatedIsNoChoice) {
  REQUIRE_SHARED();
  CruiseConfig c = kn9710Stations18(97501);
  c.use_sadcp = false;
  RunOptions o;
  o.profiles = false;
  const CruiseResult R = runCruise(c, o);
  ASSERT_TRUE(R.choice.done) << R.choice.note;
  ASSERT_EQ(R.choice.recommended.size(), 3u);
  EXPECT_EQ(R.choice.recommended[1], "hard_iron");
  EXPECT_NE(R.choice.note.find("segment TCM2-repl could be cross-validated only with the "
                               "constant (no heading-dependent model scored a station there): "
                               "the physical model (hard_iron) is recommended there, as a prior "
                               "choice"),
            std::string::npos)
      << R.choice.note;
  const std::string text = formatModelComparison(R);
  EXPECT_NE(text.find("<- recommended (see the note)"), std::string::npos) << text;
  EXPECT_EQ(text.find("nan"), std::string::npos) << text;
  // the walk is fitted there; it could only not be scored (said so, not
  // "not fitted")
  ASSERT_EQ(R.choice.comparison.size(), 3u);
  for (const ModelScore& m : R.choice.comparison[1].score) {
    if (m.model != "hard_iron") continue;
    EXPECT_EQ(m.note, "no station of the segment scored (with one held out, the others did "
                      "not give the model an estimate there)");
  }
  int inside = 0, n = 0;
  for (const StationResult& st : R.stations) {
    if (st.segment_index != 1) continue;
    ++n;
    EXPECT_EQ(st.best.model, "hard_iron") << st.number;
    ASSERT_TRUE(std::isfinite(st.best.sa_deg) && st.best.sa_deg > 0) << st.number;
    JointStationFit f;
    f.sa_deg = st.best.sa_deg;
    f.sb_deg = st.best.sb_deg;
    f.rho = st.best.rho;
    inside += inside95(st.truth.a_deg - st.best.a_deg, st.truth.b_deg - st.best.b_deg, f);
  }
  EXPECT_EQ(n, 6);
  EXPECT_GE(inside, 5);
  // without the walk (one field per segment, fitted from the one spinning
  // station, whose sigma would be carried to every station) the prior
  // choice is the joint sinusoid, as before
  c.hard_iron_walk.walk_auto = false;
  c.hard_iron_walk.walk_nT_per_sqrt_day = 0;
  const CruiseResult W = runCruise(c, o);
  ASSERT_EQ(W.choice.recommended.size(), 3u);
  EXPECT_EQ(W.choice.recommended[1], "sinusoid") << W.choice.note;
}

// Without the model choice the joint sinusoid is recommended everywhere,
// and the run's text says so in one line (it printed each segment's name
// over an empty list of scores until 2026-12-24).
TEST(EndToEnd, ModelChoiceSwitchedOffSaysSoAndRecommendsTheSinusoid) {
  REQUIRE_SHARED();
  CruiseConfig c = kn9710Stations18(9402);
  c.compare.enabled = false;
  c.card.enabled = false;
  RunOptions o;
  o.profiles = false;
  const CruiseResult R = runCruise(c, o);
  EXPECT_EQ(formatModelComparison(R),
            "Model choice: not compared (model.compare.enabled: false); recommended: "
            "TCM2-orig sinusoid, TCM2-repl sinusoid, KVH-second sinusoid\n");
  int fitted = 0;
  for (const StationResult& st : R.stations) {
    if (st.skipped) continue;
    ++fitted;
    EXPECT_EQ(st.best.model, "sinusoid") << st.number;
    EXPECT_DOUBLE_EQ(st.best.a_deg, st.joint.a_deg) << st.number;
  }
  EXPECT_EQ(fitted, 18);
}

// A recommended model without an uncertainty at a station is not printed as
// one.  On the 18-station kn9710 (seed 1049, a study's; seed 3070, this
// test's own) the hard-iron walk's field at one station sits at the edge of
// the model's domain (|b| -> H), where the correction's derivatives do not
// exist: best_* had sigma NaN there, silently, and the station dropped out
// of the recommended coverage.  Now that station's recommended correction
// is the joint sinusoid, with its sigmas and a warning in the station's
// outputs and the run's (docs/design.md §12); every station has a
// recommended ellipse.
// A deviation card whose per-segment fit ends outside the card's domain
// (its field too strong for H at a station; the 18-station kn9710, seed
// 1045, TCM2-repl) is no card, said in its note, and leaves the other
// segments' covariances; the library prints nothing.  Before, the one
// sparse-QR covariance over all segments failed with CHOLMOD's text on
// stdout and took every segment's covariance with it; a dense SVD of the
// same Jacobian crashed on its NaN.
TEST(EndToEnd, CardOutsideItsDomainIsSaidAndTheLibraryPrintsNothing) {
  REQUIRE_SHARED();
  const CruiseConfig c = kn9710Stations18(1045);
  RunOptions o;
  o.profiles = false;
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const CruiseResult R = runCruise(c, o);
  const std::string out = testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
  ASSERT_TRUE(R.choice.done) << R.choice.note;
  const auto& seg = R.choice.card.segment;
  ASSERT_EQ(seg.size(), 3u);
  // TCM2-orig: a card with its covariance
  EXPECT_TRUE(seg[0].estimate.cov_ok) << seg[0].note;
  EXPECT_TRUE(std::isfinite(seg[0].estimate.sd(1))) << seg[0].note;
  // TCM2-repl: no card, and why
  EXPECT_NE(seg[1].note.find("outside the card's domain"), std::string::npos) << seg[1].note;
  for (double p : seg[1].estimate.p) EXPECT_FALSE(std::isfinite(p));
  EXPECT_FALSE(std::isfinite(seg[1].noise_scale));
  // KVH-second: 4 stations, not identifiable
  EXPECT_EQ(seg[2].note.rfind("not identifiable", 0), 0u) << seg[2].note;
  // the hard-iron walk, the rule's choice in every segment, did not
  // converge: it is set aside and the rule chooses among the others, and
  // the comparison's arrow points at what it chose (docs/design.md §12)
  const std::string text = formatModelComparison(R);
  ASSERT_EQ(R.choice.recommended.size(), 3u);
  for (std::size_t g = 0; g < 3; ++g) {
    EXPECT_EQ(R.choice.set_aside[g], "not converged") << g;
    EXPECT_NE(R.choice.note.find("hard_iron's fit did not converge (the walk's one solve over "
                                 "every segment), so it is set aside in segment " +
                                 c.segments[g].name +
                                 ": the rule chose among the others, " + R.choice.recommended[g] +
                                 " is recommended there"),
              std::string::npos)
        << R.choice.note;
  }
  EXPECT_NE(text.find("<- recommended (see the note)"), std::string::npos) << text;
  EXPECT_NE(text.find("<- the rule's choice, not converged"), std::string::npos) << text;
  // in KVH-second (4 stations) the sinusoid scored far worse than the
  // constant (208 +- 157 against 27 +- 10 above the walk): the rule takes
  // the constant, whose zero first harmonic errs 3.1 deg against the
  // sinusoid's 20 deg (the simulator's truth; the grid's 4.0 deg).  Before,
  // the sinusoid stood in for the walk whatever it scored.
  EXPECT_EQ(R.choice.recommended[0], "sinusoid");
  EXPECT_EQ(R.choice.recommended[2], "constant");
  double rec = NAN, joint = NAN, grid = NAN;
  for (const AbError& e : R.ab_errors) {
    if (e.segment != "KVH-second") continue;
    if (e.estimator == "recommended") rec = e.rms_deg;
    if (e.estimator == "joint") joint = e.rms_deg;
    if (e.estimator == "grid") grid = e.rms_deg;
  }
  EXPECT_LT(rec, 0.5 * joint);
  EXPECT_LT(rec, grid);
}

// The one field per segment is solved segment by segment (the segments
// share no parameter): on the 18-station kn9710, seed 93215, TCM2-orig's
// field runs to the edge of the model's domain and its solve does not
// converge; before, the one solve over every segment then left all three
// fields "not converged" and set the hard iron aside everywhere.  Now only
// TCM2-orig is, the others carry their sigmas, the warning names that one
// segment, and each segment's field is what fitting its stations alone
// gives (a second computation: the field does not depend on the other
// segments, its sigma only through the cruise's one noise level).
// (The oscillation evidence at its stated sigmas, the default until
// 2026-12-24: the case was found there, and with the factors by the evidence
// this seed's field converges at the edge instead.)
TEST(EndToEnd, HardIronFieldsAreSolvedSegmentBySegment) {
  REQUIRE_SHARED();
  CruiseConfig c = kn9710Stations18(93215);
  c.joint.oscillation_sigma_factors = c.hard_iron_walk.oscillation_sigma_factors = {1.0};
  RunOptions ro;
  ro.profiles = false;
  const CruiseResult R = runCruise(c, ro);
  ASSERT_TRUE(R.hard_iron_done);
  ASSERT_EQ(R.hard_iron.segment.size(), 3u);
  EXPECT_TRUE(R.hard_iron.segment[0].not_converged);
  EXPECT_EQ(R.hard_iron.segment[0].note.rfind("not converged", 0), 0u) << R.hard_iron.segment[0].note;
  EXPECT_FALSE(R.hard_iron.converged);
  int field_warnings = 0;
  for (const std::string& w : R.warnings)
    if (w.find("hard-iron field not converged") != std::string::npos) {
      ++field_warnings;
      EXPECT_EQ(w.rfind("segment TCM2-orig: ", 0), 0u) << w;
    }
  EXPECT_EQ(field_warnings, 1);
  for (int g = 1; g < 3; ++g) {
    const HardIronSegmentFit& f = R.hard_iron.segment[g];
    EXPECT_FALSE(f.not_converged) << f.note;
    EXPECT_TRUE(std::isfinite(f.sbf_nT) && std::isfinite(f.sbr_nT)) << f.note;
    EXPECT_NE(R.choice.set_aside[g], "not converged") << g;
    // the same segment's stations alone, as segment 0 of a one-segment fit
    std::vector<HardIronStation> alone;
    for (const StationResult& st : R.stations)
      if (st.in_joint && st.segment_index == g && st.H_nT > 0)
        alone.push_back({0, st.H_nT, stationFitCasts(st, c), st.headings});
    ASSERT_EQ(static_cast<int>(alone.size()), f.stations);
    const HardIronFitResult A = fitHardIron(alone, 1, {f.bf_nT * 0.9}, {f.br_nT * 0.9}, c.hard_iron);
    ASSERT_TRUE(A.converged) << A.termination;
    EXPECT_NEAR(A.segment[0].bf_nT, f.bf_nT, 0.5) << g;
    EXPECT_NEAR(A.segment[0].br_nT, f.br_nT, 0.5) << g;
    const double scale = R.hard_iron.noise_scale / A.noise_scale;
    EXPECT_NEAR(A.segment[0].sbf_nT * scale, f.sbf_nT, 1e-3 * f.sbf_nT) << g;
    EXPECT_NEAR(A.segment[0].sbr_nT * scale, f.sbr_nT, 1e-3 * f.sbr_nT) << g;
  }
  // the report reads back which field did not converge (the figure of
  // amplitude against H says so in its legend: cairo's SVG has the text as
  // glyph outlines, so that is seen, not asserted)
  const std::string dir = compasscal_test::tempFolder("segment_solves");
  writeRunOutputs(R, dir);
  const RunOutputFolder run = readRunOutputFolder(dir);
  ASSERT_EQ(run.summary.hard_iron_segments.size(), 3u);
  EXPECT_EQ(run.summary.hard_iron_segments[0].note.rfind("not converged", 0), 0u);
  EXPECT_EQ(run.summary.hard_iron_segments[1].note, "");
  EXPECT_EQ(run.summary.hard_iron_segments[2].note, "");
}

// A segment of one station (no heading-dependent model is identifiable
// there): the run text says so instead of printing nan, and the station's
// recommended model is the joint constant (its offset with its sigma; no
// first harmonic, whose sigma is unknown), not "sinusoid" with no numbers.
TEST(EndToEnd, OneStationSegmentIsSaidNotPrintedAsNan) {
  REQUIRE_SHARED();
  CruiseConfig c = kn9710Stations18(2001);
  c.segments = {{"TCM2-orig", 1, 8}, {"TCM2-repl", 9, 14}, {"KVH-a", 15, 17}, {"KVH-b", 18, 18}};
  RunOptions o;
  o.profiles = false;
  const CruiseResult R = runCruise(c, o);
  auto lower = [](std::string t) {
    for (char& ch : t) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    return t;
  };
  const std::string stations = formatStationReport(R), table = formatTable1(R);
  EXPECT_EQ(lower(stations).find("nan"), std::string::npos) << stations;
  EXPECT_EQ(lower(table).find("nan"), std::string::npos) << table;
  EXPECT_NE(stations.find("joint: not identifiable: 1 station"), std::string::npos);
  const StationResult& last = R.stations.back();
  ASSERT_EQ(last.number, 18);
  EXPECT_FALSE(std::isfinite(last.joint.a_deg));
  ASSERT_TRUE(last.best.ok);
  EXPECT_EQ(last.best.model, "constant");
  EXPECT_TRUE(std::isfinite(last.best.const_deg) && std::isfinite(last.best.const_sd_deg));
  EXPECT_EQ(last.best.const_deg, last.joint_constant.a_deg);
  EXPECT_EQ(last.best.a_deg, 0.0);
  EXPECT_FALSE(std::isfinite(last.best.sa_deg));
  EXPECT_NE(R.choice.note.find("no station of segment KVH-b could be cross-validated: the joint "
                               "sinusoid is not identifiable there, the joint constant is recommended"),
            std::string::npos)
      << R.choice.note;
  const auto cols = stationColumns(R);
  for (const StationColumn& col : cols) {
    if (col.name == "best_model") {
      EXPECT_EQ(col.text(last), "constant");
    }
  }
  // the other segments keep their recommended models
  for (const StationResult& st : R.stations) {
    if (st.number <= 17 && st.in_joint) {
      EXPECT_TRUE(st.best.ok) << st.number;
    }
  }
}

// A segment whose stations all spun and gave no heading-oscillation
// evidence (the 18-station kn9710, seed 1057, KVH-second): the SADCP
// comparison sees the first harmonic only through the casts' amplitude
// (first-order sigma about 22 deg against 1-5 deg elsewhere; the joint's
// ellipse there missed the truth at all four stations, d2 10-18).  Its
// heading-dependent models are not identifiable, said; the constant is
// recommended there, its first harmonic 0 with sigma unknown (NaN), not
// 0 +- 0; exports.csv has no joint row there; its other segments, with
// kiting stations, are fitted as before.
TEST(EndToEnd, SegmentSeenOnlyToSecondOrderIsNotIdentifiable) {
  REQUIRE_SHARED();
  const CruiseResult R = runKn9710Stations18(1057);
  const CruiseConfig& c = R.config;
  ASSERT_EQ(R.joint.segment_step.size(), 3u);
  for (const JointSegmentStep& g : R.joint.segment_step) {
    const bool kvh = c.segmentName(g.segment) == "KVH-second";
    EXPECT_EQ(g.first_order_sigma_deg > 10, kvh) << g.segment << " " << g.first_order_sigma_deg;
    if (kvh) {
      EXPECT_FALSE(g.oscillation);
      EXPECT_NE(g.not_identifiable.find("only to second order"), std::string::npos)
          << g.not_identifiable;
    } else {
      EXPECT_LT(g.first_order_sigma_deg, 5);
      EXPECT_EQ(g.not_identifiable, "");
    }
  }
  int kvh_stations = 0;
  for (const StationResult& st : R.stations) {
    if (!st.in_joint) continue;
    if (st.segment != "KVH-second") {
      EXPECT_TRUE(std::isfinite(st.joint.a_deg) && std::isfinite(st.best.sa_deg)) << st.number;
      continue;
    }
    ++kvh_stations;
    EXPECT_FALSE(std::isfinite(st.joint.a_deg)) << st.number;
    EXPECT_NE(st.joint_note.find("only to second order"), std::string::npos) << st.joint_note;
    EXPECT_FALSE(std::isfinite(st.hard_iron_bf_nT)) << st.number;
    ASSERT_TRUE(st.best.ok) << st.number;
    EXPECT_EQ(st.best.model, "constant");
    EXPECT_TRUE(std::isfinite(st.best.const_deg) && std::isfinite(st.best.const_sd_deg));
    // the constant's correction has no first harmonic; how far the
    // compass's is from zero, nothing there tells
    EXPECT_EQ(st.best.a_deg, 0.0);
    EXPECT_EQ(st.best.b_deg, 0.0);
    EXPECT_FALSE(std::isfinite(st.best.sa_deg) || std::isfinite(st.best.sb_deg)) << st.number;
  }
  EXPECT_EQ(kvh_stations, 4);
  EXPECT_EQ(R.recommended_coverage_stations, 14);
  int said = 0;
  for (const std::string& w : R.warnings)
    said += w.find("segment KVH-second: joint sinusoid not identifiable: no station kited") == 0;
  EXPECT_EQ(said, 1);
  // exports.csv: no joint row where it has no estimate; the recommended
  // constant's row is its offset alone
  const std::string dir = compasscal_test::tempFolder("second_order_exports");
  writeRunOutputs(R, dir);
  std::ifstream in(dir + "/exports.csv");
  int joint_rows = 0, recommended_rows = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#' || line.rfind("station,", 0) == 0) continue;
    // every field given but LDEO_IX's hdg_offset (field 6), which only a
    // constant model (a = b = 0) has
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    ASSERT_GE(f.size(), 8u) << line;
    const bool constant = f[4] == "0.000" && f[5] == "0.000";
    for (std::size_t i = 0; i < f.size(); ++i)
      EXPECT_EQ(f[i].empty(), i == 6 && !constant) << "field " << i << ": " << line;
    if (line.find(",KVH-second,heading_dependent_joint,") != std::string::npos) ++joint_rows;
    if (line.find(",KVH-second,recommended,") != std::string::npos) {
      ++recommended_rows;
      EXPECT_NE(line.find(",0.000,0.000,"), std::string::npos) << line;
    }
  }
  EXPECT_EQ(joint_rows, 0);
  EXPECT_EQ(recommended_rows, 4);
}

// Seed 3070's TCM2-repl: the hard-iron walk ends with station 14's field
// at the edge of its domain (|b| = 1.00000 H), where its local covariance
// collapses.  The defaults say the segment's walk is not identifiable (the
// next test); with that switched off (the library's setting) the walk's
// field stands there without sigma, and the station falls back to the
// joint sinusoid, said.
TEST(EndToEnd, RecommendedModelWithoutSigmaIsTheSinusoidAtThatStation) {
  REQUIRE_SHARED();
  CruiseConfig c = kn9710Stations18(3070);
  c.hard_iron_walk.edge_not_identifiable = false;
  RunOptions o;
  o.profiles = false;
  const CruiseResult R = runCruise(c, o);
  ASSERT_TRUE(R.choice.done) << R.choice.note;
  int instead = 0;
  for (const StationResult& st : R.stations) {
    if (!st.in_joint) continue;
    EXPECT_TRUE(std::isfinite(st.best.sa_deg) && std::isfinite(st.best.sb_deg)) << st.number;
    const std::string& rec = R.choice.recommended[st.segment_index];
    if (rec == "sinusoid" || st.best.model != "sinusoid") continue;
    ++instead;
    EXPECT_EQ(st.best.a_deg, st.joint.a_deg) << st.number;
    EXPECT_EQ(st.best.b_deg, st.joint.b_deg) << st.number;
    // the model's own correction there is finite, its sigma is not
    const ModelCorrection own = stationCorrection(R, st, rec);
    EXPECT_TRUE(own.ok && std::isfinite(own.a_deg)) << st.number;
    EXPECT_FALSE(std::isfinite(own.sa_deg)) << st.number;
    bool said = false;
    for (const std::string& w : st.warnings)
      said = said || warningKind(w) == "recommended_without_sigma";
    EXPECT_TRUE(said) << st.number;
  }
  EXPECT_GE(instead, 1);
  EXPECT_EQ(R.recommended_coverage_stations, 18);
  int run_said = 0;
  for (const std::string& w : R.warnings) run_said += w.find("has no uncertainty") != std::string::npos;
  EXPECT_EQ(run_said, instead);
}

// The per-segment field ends at the edge too (seed 3125's TCM2-repl,
// |sin C| = 1.00016 at a reading): no ellipse, said; the field stays (the
// walk starts from it, inside 0.9 H) and the walk, which did not reach the
// edge, keeps all its stations.
TEST(EndToEnd, SegmentFieldAtTheDomainEdgeHasNoEllipse) {
  REQUIRE_SHARED();
  const CruiseResult R = runKn9710Stations18(3125);
  ASSERT_EQ(R.hard_iron.segment.size(), 3u);
  const std::string edge = "not identifiable: the field reached the edge of the model's domain";
  for (int g = 0; g < 3; ++g) {
    const HardIronSegmentFit& f = R.hard_iron.segment[g];
    EXPECT_TRUE(std::isfinite(f.bf_nT) && std::isfinite(f.br_nT)) << g;
    EXPECT_EQ(f.note.rfind(edge, 0) == 0, g == 1) << g << ": " << f.note;
    EXPECT_EQ(std::isfinite(f.sbf_nT), g != 1) << g;
  }
  int said = 0;
  for (const std::string& w : R.warnings) said += w.rfind("segment TCM2-repl: hard-iron field " + edge, 0) == 0;
  EXPECT_EQ(said, 1);
  EXPECT_EQ(R.hard_iron_coverage_stations, 18);
}

// A 4-station segment's cross-validated differences rest on 4 values: the
// models within t_3(0.975) = 3.18 of their standard errors are not rejected
// (docs/design.md §12.1), not within 2.  Seed 3146's KVH-second: the
// sinusoid at 2.6 SE and the hard iron at 2.9 SE were rejected, and the
// recommended constant's first harmonic was 0 +- 0 at every station, the
// truth (-2.5, 2.2) deg outside its zero-size ellipse; now it is 0 +- 4.8,
// 3.8 deg (the others' model error) and the truth inside.
TEST(EndToEnd, SmallSegmentsRejectModelsByStudentT) {
  REQUIRE_SHARED();
  const CruiseResult R = runKn9710Stations18(3146);
  ASSERT_TRUE(R.choice.done) << R.choice.note;
  ASSERT_EQ(R.choice.recommended[2], "constant");
  int n = 0;
  for (const StationResult& st : R.stations) {
    if (st.segment_index != 2) continue;
    ++n;
    ASSERT_TRUE(st.best.ok) << st.number;
    EXPECT_GT(st.best.sa_deg, 1.0) << st.number;
    EXPECT_GT(st.best.sb_deg, 1.0) << st.number;
    const double sa = st.best.sa_deg, sb = st.best.sb_deg, c = st.best.rho * sa * sb;
    const double da = st.truth.a_deg - st.best.a_deg, db = st.truth.b_deg - st.best.b_deg;
    const double d2 = (sb * sb * da * da - 2 * c * da * db + sa * sa * db * db) / (sa * sa * sb * sb - c * c);
    EXPECT_LT(d2, 5.991) << st.number;
  }
  EXPECT_EQ(n, 4);
}

// Where the cross-validation scores the constant below the sinusoid, the
// constant's first harmonic (zero, exactly) is a model-error sample of the
// joint sinusoid (docs/design.md §12.1).  The 18-station soft-iron cruise
// (configs/sim_softiron_18.yaml), seeds of this test's own: its 4-station
// KVH-second kites, with a mounting offset of 4 deg, a second harmonic of
// 2.7 deg and a first of 3 deg; there the sinusoid takes the offset at the
// kite heading for a first harmonic (errors of 5-10 deg).  Without the
// constant's sample its ellipses held the truth at 10 of the 24 stations
// of the 6 such segments here (d^2 up to 60), with it at 21.
TEST(EndToEnd, SinusoidEllipseSeesTheConstantWhereTheDataPreferIt) {
  REQUIRE_SHARED();
  int stations = 0, inside = 0, segments = 0;
  for (unsigned seed = 5301; seed <= 5312; ++seed) {
    RunOptions o;
    o.profiles = false;
    const CruiseResult R = runCruise(stations18("sim_softiron_18.yaml", seed), o);
    ASSERT_TRUE(R.choice.done) << seed << ": " << R.choice.note;
    const SegmentComparison& sc = R.choice.comparison[2];
    double constant = NAN, sinusoid = NAN;
    for (const ModelScore& m : sc.score) {
      if (m.ok && m.model == "constant") constant = m.delta;
      if (m.ok && m.model == "sinusoid") sinusoid = m.delta;
    }
    if (!(constant < sinusoid)) continue;
    ++segments;
    for (const StationResult& st : R.stations) {
      if (st.segment_index != 2 || !std::isfinite(st.joint.sa_deg)) continue;
      const double sa = st.joint.sa_deg, sb = st.joint.sb_deg, cv = st.joint.rho * sa * sb;
      const double da = st.truth.a_deg - st.joint.a_deg, db = st.truth.b_deg - st.joint.b_deg;
      const double d2 = (sb * sb * da * da - 2 * cv * da * db + sa * sa * db * db) / (sa * sa * sb * sb - cv * cv);
      ++stations;
      inside += d2 < 5.991;
      // the widening is at least the constant's sample's share along the
      // joint's own first harmonic: its sigma there is not below
      // |(a, b)| / sqrt(number of samples), samples from the constant and
      // the hard iron
      const double amp = std::hypot(st.joint.a_deg, st.joint.b_deg);
      const double ua = st.joint.a_deg / amp, ub = st.joint.b_deg / amp;
      const double along = std::sqrt(ua * ua * sa * sa + 2 * ua * ub * cv + ub * ub * sb * sb);
      EXPECT_GT(along, 0.3 * amp) << seed << " station " << st.number;
    }
  }
  std::cout << "[constant preferred] " << segments << " KVH-second segments, " << inside << " of "
            << stations << " stations inside the joint 95% ellipse\n";
  ASSERT_GE(segments, 4);
  EXPECT_GE(inside, 0.85 * stations);
}

// The same cruise with the defaults: TCM2-repl's walk is not identifiable,
// said in the run's warnings, stations.csv's hard_iron_note and the model
// choice, which sets the hard iron (the rule's choice there) aside for the
// joint sinusoid.  Before this rule station 14's ellipse was a line (rho
// -1.000 on seed 1052 of the coverage study, the truth at d^2 4e5).
TEST(EndToEnd, HardIronWalkAtTheDomainEdgeIsNotIdentifiable) {
  REQUIRE_SHARED();
  const CruiseResult R = runKn9710Stations18(3070);
  ASSERT_TRUE(R.choice.done) << R.choice.note;
  const std::string edge = "the field reached the edge of the model's domain";
  ASSERT_EQ(R.hard_iron_walk.segment_step.size(), 3u);
  for (const JointSegmentStep& g : R.hard_iron_walk.segment_step)
    EXPECT_EQ(g.not_identifiable.find(edge) != std::string::npos, g.segment == 1)
        << g.segment << ": " << g.not_identifiable;
  double most = 0;
  for (const StationResult& st : R.stations) {
    const StationHardIronField f = stationHardIronField(R, st);
    if (st.segment_index == 1) {
      EXPECT_FALSE(std::isfinite(f.bf_nT)) << st.number;
      EXPECT_NE(f.note.find(edge), std::string::npos) << st.number;
      most = std::max(most, std::hypot(st.hard_iron_walk_end_bf_nT, st.hard_iron_walk_end_br_nT) / st.H_nT);
    } else {
      EXPECT_TRUE(std::isfinite(f.bf_sd_nT) && std::isfinite(f.br_sd_nT)) << st.number;
    }
    EXPECT_TRUE(std::isfinite(st.best.sa_deg) && std::isfinite(st.best.sb_deg)) << st.number;
  }
  EXPECT_GT(most, 0.995);  // where the solve ended: at the edge
  int said = 0;
  for (const std::string& w : R.warnings)
    said += w.rfind("segment TCM2-repl: hard-iron walk's field not identifiable: " + edge, 0) == 0;
  EXPECT_EQ(said, 1);
  EXPECT_EQ(R.hard_iron_coverage_stations, 12);
  EXPECT_EQ(R.choice.recommended[1], "sinusoid");
  EXPECT_EQ(R.choice.set_aside[1], "not identifiable");
  EXPECT_NE(R.choice.note.find("hard_iron is not identifiable in segment TCM2-repl"), std::string::npos)
      << R.choice.note;
  const std::string text = formatModelComparison(R);
  EXPECT_NE(text.find("<- the rule's choice, not identifiable (see the note)"), std::string::npos) << text;
  // the run's text says why the segment has no drift, never "nan"
  const std::string run = formatTable1(R);
  EXPECT_EQ(run.find("nan"), std::string::npos) << run;
  // summary.json carries why, for the report's model-choice figure
  const std::string dir = compasscal_test::tempFolder("edge_summary");
  writeRunOutputs(R, dir);
  const RunSummary S = readRunSummary(dir + "/summary.json");
  ASSERT_EQ(S.model_choice.size(), 3u);
  EXPECT_EQ(S.model_choice[1].set_aside, "not identifiable");
  EXPECT_EQ(S.model_choice[1].set_aside_model, "hard_iron");
  EXPECT_EQ(S.model_choice[0].set_aside, "");
  EXPECT_EQ(S.model_choice[0].set_aside_model, "");
  // and the report's model-choice table marks the set-aside row
  writeReportHtml(readRunOutputFolder(dir), {}, dir + "/report.html");
  std::ifstream html(dir + "/report.html");
  std::stringstream page;
  page << html.rdbuf();
  EXPECT_NE(page.str().find("the rule's choice, not identifiable: set aside, the rule chose among the others"),
            std::string::npos);
}

// The casts' correlation (virtual_casts.correlation: estimate; docs/design.md
// §3): estimated along the flow from the first joint fit's residuals, it is
// the correlation of the casts' misfits at the simulator's true heading
// error across the flow (the component a heading error moves), computed here
// from the truth; the fits then see the decorrelated casts, and the summary
// says so.
TEST(EndToEnd, CastCorrelationEstimateIsTheTruthsAcrossTheFlow) {
  REQUIRE_SHARED();
  CruiseConfig c = kn9710Stations18(97601);
  c.scenario = readScenario(compasscal_test::sourceDir() + "/configs/sim_kn9710.yaml");
  c.scenario.seed = 97601;
  c.segments = {{"TCM2-orig", 1, 74}, {"TCM2-repl", 75, 124}, {"KVH-second", 125, 160}};
  c.cast_correlation = CastCorrelationMode::kEstimate;
  RunOptions o;
  o.profiles = false;
  const CruiseResult R = runCruise(c, o);
  ASSERT_TRUE(R.cast_correlation.estimated) << R.cast_correlation.note;
  // the truth's misfits across each station's flow, about their means
  double s[3][3] = {}, m[3] = {};
  int n = 0;
  std::vector<std::array<double, 3>> rows;
  for (const auto& st : R.stations) {
    if (!st.in_joint || !st.has_truth) continue;
    ASSERT_EQ(st.decorrelated_casts.size(), 3u);
    const HeadingModel truth = HeadingModel::hardIron(st.truth.bf_nT, st.truth.br_nT, st.truth.H_nT);
    Complex flow(0, 0);
    for (int v = 0; v < 3; ++v) flow += st.reduction.cast[v].totalWeight();
    const Complex across = Complex(0, -1) * flow / std::abs(flow);
    std::array<double, 3> x;
    for (int v = 0; v < 3; ++v) {
      const VirtualCast& vc = st.reduction.cast[v];
      x[v] = std::real((vc.evaluate(truth) - vc.sadcp) / vc.sadcp_sigma * std::conj(across));
      m[v] += x[v];
    }
    rows.push_back(x);
    ++n;
  }
  ASSERT_EQ(n, 160);
  for (const auto& x : rows)
    for (int v = 0; v < 3; ++v)
      for (int w = 0; w < 3; ++w) s[v][w] += (x[v] - m[v] / n) * (x[w] - m[w] / n);
  auto rho = [&](int v, int w) { return s[v][w] / std::sqrt(s[v][v] * s[w][w]); };
  const CastCorrelation& cc = R.cast_correlation;
  const CastWindow d = CastWindow::kDown, u = CastWindow::kUp, mean = CastWindow::kMean;
  std::cout << "[cast correlation] estimated " << cc.correlation(d, u) << " " << cc.correlation(d, mean)
            << " " << cc.correlation(u, mean) << ", the truth's across the flow " << rho(0, 1) << " "
            << rho(0, 2) << " " << rho(1, 2) << "\n";
  EXPECT_NEAR(cc.correlation(d, u), rho(0, 1), 0.15);
  EXPECT_NEAR(cc.correlation(d, mean), rho(0, 2), 0.15);
  EXPECT_NEAR(cc.correlation(u, mean), rho(1, 2), 0.15);
  EXPECT_GT(cc.correlation(d, mean), 0.3);  // the mean cast shares the others' data
  EXPECT_NE(formatTable1(R).find("Virtual casts decorrelated"), std::string::npos);
}
