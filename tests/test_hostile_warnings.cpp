// Warnings reach the user on every cruise (issue 12): each station's in
// stations.csv (column warnings) and summary.json, a count by kind in the
// run's text; a lag at the edge of the search skips the station.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <fstream>
#include <iterator>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/app/raw_station.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/app/station_warnings.h"
#include "compasscal/simulate/simulator.h"
#include "fixtures.h"

using namespace compasscal;

namespace {
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
#define EXPECT_HAS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)
}  // namespace

TEST(HostileWarnings, EachProducersMessageHasItsKind) {
  EXPECT_EQ(warningKind("x.000: 12 of 900 beam velocities below correlation 64 set bad"), "low_correlation");
  EXPECT_EQ(warningKind("x.000: 3 ensembles skipped (checksum)"), "checksum");
  EXPECT_EQ(warningKind("x.000: 40 ensembles shallower than 5 m excluded"), "shallow_ensembles");
  EXPECT_EQ(warningKind("x.cnv: weak LADCP-CTD vertical-velocity correlation 0.3"), "weak_lag_correlation");
  EXPECT_EQ(warningKind("x.000: 7 ensembles outside the CTD record (no depth)"), "outside_ctd_record");
  EXPECT_EQ(warningKind("x.000: 67 ensembles in gaps of the CTD record's depths longer than 5 s "
                        "(bad_flag or missing scans): no depth"),
            "ctd_depth_gaps");
  EXPECT_EQ(warningKind("station 8: the recommended hard_iron has no uncertainty (its field is "
                        "0.99998 of the horizontal field there)"),
            "recommended_without_sigma");
  EXPECT_EQ(warningKind("x.cnv: navigation from the header position only: the ship is taken as "
                        "on station (its drift is not in the absolute velocities)"),
            "ship_on_station");  // (was "other" until 2026-12-24)
  EXPECT_EQ(warningKind("x.000: ensemble #391 at byte offset 218790: truncated: the header "
                        "announces 561 bytes with checksum; only 317 remain"),
            "truncated_ensemble");  // (was "other" until 2026-12-25)
  EXPECT_EQ(warningKind("x.000: byte offset 674322: 65536 trailing bytes hold no complete PD0 "
                        "ensemble"),
            "trailing_bytes");  // (was "other" until 2026-12-25)
  EXPECT_EQ(warningKind("up virtual cast unusable: LADCP covers only 0% of the SADCP layer "
                        "30-300 m (the up window's shear profile spans 1120-1250 m); fitted on "
                        "the down cast only"),
            "unusable_window");
  EXPECT_EQ(warningKind("the SADCP profiles of the mean window cover on average 63% of the "
                        "30-300 m layer (together 30-200 m): LADCP and SADCP compared over the "
                        "SADCP's depths only"),
            "sadcp_partial_layer");  // (new 2026-12-25)
  EXPECT_EQ(warningKind("x.cnv: 120 of 2026 navigation fixes left out (120 at 0 N 0 E; first: "
                        "2015-01-13T06:09:02Z (scan 0: lat 0, lon 0) at exactly 0 N 0 E)"),
            "navigation_fixes_left_out");  // (new 2026-12-25)
  EXPECT_EQ(warningKind("x.cnv: header position 26.99450 N 79.61600 W is 13269 km from the "
                        "navigation's 79.61600 S 26.99450 E (a.mat) at the cast start"),
            "ctd_position_apart");  // (new 2026-12-25)
  // (each was "other" until 2026-12-25)
  for (const auto& [message, kind] : {std::pair<const char*, const char*>{
           "x.000: ensemble #701 at byte offset 392811: checksum mismatch (stored 0x8DEC, "
           "computed 0x8DEB over 559 bytes); ensemble skipped", "checksum"}, {
           "x.000: byte offset 9000: no valid ensemble follows the bad one; 561 bytes to the end "
           "of the file skipped", "resync"}, {
           "x.000: 12 ensembles whose Y2K clock and pre-Y2K real-time clock disagree by more "
           "than 1 s (first #3: ...); the Y2K clock is used", "clock_disagreement"}, {
           "x.000: LADCP-CTD lag -7200 s (t_ctd = t_ladcp + lag) beyond +-600 s while the CTD's "
           "times are NMEA UTC (...): the LADCP's clock is off UTC by 7200 s", "clock_off_utc"}})
    EXPECT_EQ(warningKind(message), kind) << message;
  EXPECT_EQ(warningKind("something new"), "other");
}

// A closed-form constant beyond +-90 deg is said (the exports carry it as
// a heading offset), one within the bound or undetermined is not.
TEST(HostileWarnings, AConstantBeyondNinetyDegreesIsSaid) {
  ConstantFit c;
  c.c_deg = 150.145;
  c.sd_deg = 16.5;
  const std::string w = implausibleConstantWarning(c);
  EXPECT_EQ(warningKind(w), "implausible_constant");
  EXPECT_NE(w.find("150.1 deg (sigma 16.5) beyond +-90 deg"), std::string::npos) << w;
  EXPECT_EQ(w.find(','), std::string::npos) << "(commas become ';' in stations.csv)";
  c.c_deg = -90.5;
  EXPECT_FALSE(implausibleConstantWarning(c).empty());
  c.c_deg = 89.9;
  EXPECT_TRUE(implausibleConstantWarning(c).empty());
  c.c_deg = 150;
  c.determined = false;  // no virtual cast with weight: c is 0 by convention, nothing to say
  EXPECT_TRUE(implausibleConstantWarning(c).empty());
}

// The real WS1501 cast (one station: the size at which warnings used to be
// printed at all) and the same written for a large cruise: the warnings are
// in the outputs either way.
TEST(HostileWarnings, StationWarningsInStationsCsvSummaryAndCounts) {
  REQUIRE_SHARED();
  const CruiseConfig config = readCruiseConfig(compasscal_test::sourceDir() + "/configs/ws1501.yaml");
  RunOptions opt;
  CruiseResult R = runCruise(config, opt);
  ASSERT_EQ(R.stations.size(), 1u);
  ASSERT_FALSE(R.stations[0].warnings.empty());
  // the same station many times: a cruise of 30, where the per-station
  // report is not printed
  const StationResult st = R.stations[0];
  for (int k = 1; k < 30; ++k) {
    R.stations.push_back(st);
    R.stations.back().number = st.number + k;
  }
  const std::string dir = compasscal_test::tempFolder("hwarn");
  writeRunOutputs(R, dir + "/out");
  const std::string csv = slurp(dir + "/out/stations.csv");
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_HAS(header, ",skipped,warnings");
  EXPECT_HAS(csv, st.warnings.front().substr(0, 40));
  const std::string js = slurp(dir + "/out/summary.json");
  EXPECT_HAS(js, "\"station_warnings\"");
  EXPECT_HAS(js, "\"warning_counts\"");
  const auto counts = warningCounts(R);
  int total = 0;
  for (const auto& [kind, n] : counts) total += n;
  EXPECT_EQ(total, 30 * static_cast<int>(st.warnings.size()));
  const std::string text = formatWarningCounts(R);
  EXPECT_HAS(text, std::to_string(total) + " station warnings: ");
  EXPECT_HAS(text, "column warnings");
}

// An SADCP whose good cells end at 196 m (8 m cells from 20 m) for the
// first half of the cruise: both sides are compared over 30-200 m there
// (docs/design.md §3), 170 of the 270 m layer, 63%, and each of those
// stations says so for every fitted window; the other half says nothing.
TEST(HostileWarnings, SadcpCoveringPartOfTheLayerIsWarned) {
  const Scenario s = compasscal_test::smallScenario(8, 3000, -2000, 31);
  SimulatedCruise sim = simulateCruise(s);
  const double cut = 0.5 * (sim.truth[3].time + sim.truth[4].time);
  SadcpProfiles& p = sim.sadcp;
  for (std::size_t k = 0; k < p.profiles() && p.time[k] < cut; ++k)
    for (std::size_t c = 0; c < p.cells; ++c)
      if (p.depth[k * p.cells + c] > 200) p.u[k * p.cells + c] = p.v[k * p.cells + c] = NAN;
  const std::string dir = compasscal_test::tempFolder("hwarn_short_sadcp");
  writeSimulatedCruise(sim, s, dir);
  CruiseConfig c = readCruiseConfig(dir + "/cruise.yaml");
  compasscal_test::withoutModelChoice(&c);
  ASSERT_DOUBLE_EQ(c.reduction.layer_top_m, 30);
  ASSERT_DOUBLE_EQ(c.reduction.layer_bottom_m, 300);
  RunOptions opt;
  const CruiseResult R = runCruise(c, opt);
  ASSERT_EQ(R.stations.size(), 8u);
  for (const StationResult& st : R.stations) {
    ASSERT_FALSE(st.skipped) << st.number << ": " << st.skip_reason;
    int partial = 0;
    for (const std::string& w : st.warnings) {
      if (warningKind(w) != "sadcp_partial_layer") continue;
      ++partial;
      EXPECT_HAS(w, "cover on average 63% of the 30-300 m layer (together 30-200 m)");
    }
    const int expected = st.truth.time < cut ? static_cast<int>(c.fit_casts.size()) : 0;
    EXPECT_EQ(partial, expected) << "station " << st.number;
  }
}

namespace {
/// A six-station cruise simulated in memory whose package trails the ship
/// by lag_m (package_lag_m), run with the given barotropic reference.
CruiseResult runTrailingPackage(int lag_m, const std::string& barotropic) {
  const std::string dir = compasscal_test::tempFolder("hwarn_trailing");
  const std::string path = dir + "/cruise.yaml";
  {
    std::ofstream f(path);
    f << "cruise: trailing\ninputs:\n  simulate:\n    scenario: trailing\n    seed: 41\n"
      << "    start_time: 2001-05-01T00:00:00Z\n    station_interval_h: 3\n"
      << "    track: [[50, -30], [52, -32]]\n"
      << "    magnetic: {horizontal_field_nT: 18000, declination_deg: -12.5}\n"
      << "    compasses:\n      - {name: C1, stations: 6, spurious_field_nT: "
         "{forward: [4000, 4000], starboard: [-2000, -2000]}}\n"
      << "    cast: {depth_m: [600, 1000], ensemble_s: 2.0, package_lag_m: " << lag_m
      << ", pendulum_m: 0}\n"
      << "virtual_casts: {barotropic: " << barotropic << "}\n";
  }
  CruiseConfig c = readCruiseConfig(path);
  compasscal_test::withoutModelChoice(&c);
  RunOptions opt;
  return runCruise(c, opt);
}

bool saysTrailing(const CruiseResult& R) {
  for (const std::string& w : R.warnings)
    if (w.find("the package trails the ship") != std::string::npos) return true;
  return false;
}
}  // namespace

// A package 75-225 m behind the ship (package_lag_m 150) puts the windows'
// own barotropic reference off by its offset over the 20-minute window: the
// run says so, with the LADCP's estimate of the offset per station (within
// a fifth of the simulator's sin(pi t / T) L at every station); with the
// simulator's usual 20 m, or with the whole cast's reference, it does not.
TEST(HostileWarnings, APackageTrailingTheShipIsSaid) {
  const CruiseResult R = runTrailingPackage(150, "window");
  EXPECT_TRUE(saysTrailing(R));
  int checked = 0;
  for (const StationResult& st : R.stations) {
    ASSERT_TRUE(st.has_package_offset) << st.number;
    const Complex L(st.truth.package_offset_east_m, st.truth.package_offset_north_m);
    const double t = st.reduction.cast[0].t_end - st.truth.time;
    const double truth = std::abs(std::sin(kPi * t / st.truth.cast_s) * L);
    EXPECT_NEAR(std::abs(st.package_offset.down_end_m), truth, 0.2 * truth) << st.number;
    ++checked;
  }
  EXPECT_EQ(checked, 6);
  EXPECT_FALSE(saysTrailing(runTrailingPackage(20, "window")));
  EXPECT_FALSE(saysTrailing(runTrailingPackage(150, "cast")));
}

// Issue 12: CTD clock 90 s off with max_lag_s 60: the lag was pinned at the
// edge and the station used.  A simulated raw cruise with that clock offset:
// every station is skipped with the reason, and the run says nothing usable.
TEST(HostileWarnings, LagPinnedAtTheEdgeSkipsTheStationWithTheReason) {
  const std::string dir = compasscal_test::tempFolder("hlag");
  std::ofstream(dir + "/scn.yaml")
      << "scenario: lag\nseed: 5\nstart_time: 2001-05-01T00:00:00Z\n"
         "track: [[50, -30], [51, -31]]\n"
         "magnetic: {horizontal_field_nT: 18000, declination_deg: -10}\n"
         "compasses:\n  - {name: A, stations: 2, spurious_field_nT: {forward: [2000, 2000], "
         "starboard: [0, 0]}}\n"
         "cast: {depth_m: [500, 600], ensemble_s: 2, ctd_clock_offset_s: 90}\n";
  const std::string bin = COMPASSCAL_BINARY;
  ASSERT_EQ(std::system((bin + " simulate " + dir + "/scn.yaml --out " + dir +
                         "/sim --format pd0 >/dev/null 2>&1").c_str()), 0);
  const int status = std::system((bin + " run " + dir + "/sim/cruise.yaml --quiet --out " + dir +
                                  "/out > " + dir + "/log.txt 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(status), 4);
  const std::string log = slurp(dir + "/log.txt");
  EXPECT_HAS(log, "LADCP-CTD lag at the edge of the search (");
  EXPECT_HAS(log, "the clocks differ by more than inputs.ctd.max_lag_s");
  EXPECT_HAS(slurp(dir + "/out/stations.csv"), "LADCP-CTD lag at the edge of the search");
}
