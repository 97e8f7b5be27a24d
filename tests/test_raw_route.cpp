// The raw route on a whole simulated cruise with known truth: simulate ->
// PD0 + CNV files -> decode -> CTD alignment -> reduce -> fit, against the
// same cruise through our own netCDF route.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <sstream>

#include "compasscal/app/apply_correction.h"
#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/app/raw_station.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/app/station_warnings.h"
#include "compasscal/core/conventions.h"
#include "compasscal/simulate/simulator.h"
#include "compasscal/io/ctd_cnv.h"
#include "compasscal/io/pd0_layout.h"
#include "compasscal/io/pd0_reader.h"
#include "fixtures.h"
#include "pd0_test_util.h"

using namespace compasscal;

namespace {
CruiseResult runConfig(const std::string& path, const std::string& head = "") {
  CruiseConfig c = readCruiseConfig(path);
  compasscal_test::withoutModelChoice(&c);  // the routes' agreement, not the cards
  if (!head.empty()) {
    EXPECT_TRUE(parseEnum(head, &c.raw.head)) << head;
  }
  RunOptions o;
  return runCruise(c, o);
}
const Table1Row& row(const CruiseResult& R, const std::string& seg, FitModel m) {
  for (const auto& r : R.table1)
    if (r.segment == seg && r.model == m && r.cast == CastWindow::kMean) return r;
  throw std::runtime_error("no row");
}
}  // namespace

TEST(RawRoute, SimulatedCruiseThroughPd0MatchesNetcdfRoute) {
  REQUIRE_SHARED();
  const Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
  const SimulatedCruise sim = simulateCruise(s);
  const std::string dir = compasscal_test::tempFolder("rawroute");
  writeSimulatedCruise(sim, s, dir + "/nc");
  writeSimulatedCruiseRaw(sim, s, dir + "/raw");
  const CruiseResult N = runConfig(dir + "/nc/cruise.yaml");
  const CruiseResult P = runConfig(dir + "/raw/cruise.yaml", "down");
  ASSERT_EQ(N.stations.size(), P.stations.size());
  EXPECT_EQ(P.skipped(), 0);
  double worst_v = 0, worst_ab = 0;
  for (std::size_t k = 0; k < N.stations.size(); ++k) {
    const auto& a = N.stations[k];
    const auto& b = P.stations[k];
    ASSERT_EQ(a.number, b.number);
    ASSERT_FALSE(b.skipped) << b.skip_reason;
    // the CTD clock runs 1.5 s behind; the alignment finds it to about half
    // an ensemble (1.37 s): a winch at constant speed gives the vertical
    // velocity little structure to correlate beyond its turning points
    EXPECT_NEAR(b.lag_s, s.ctd_clock_offset_s, 0.7) << b.number;
    worst_v = std::max(worst_v, std::abs(a.misfit[int(FitModel::kOrig)][2] -
                                         b.misfit[int(FitModel::kOrig)][2]));
    worst_ab = std::max(worst_ab, std::hypot(a.joint.a_deg - b.joint.a_deg,
                                             a.joint.b_deg - b.joint.b_deg));
  }
  // PD0 quantisation (1 mm/s beams), the CTD's 1 Hz depth and the estimated lag
  EXPECT_LT(worst_v, 0.005) << "m/s";
  EXPECT_LT(worst_ab, 1.0) << "deg";
  for (const char* seg : {"WH-pair-A", "WH-pair-B"}) {
    EXPECT_NEAR(row(P, seg, FitModel::kTruth).mean_mag, row(N, seg, FitModel::kTruth).mean_mag, 0.3);
    EXPECT_NEAR(row(P, seg, FitModel::kJoint).mean_mag, row(N, seg, FitModel::kJoint).mean_mag, 0.3);
  }
  // the truth is recovered as well through either route
  for (std::size_t i = 0; i < N.ab_errors.size(); ++i)
    EXPECT_NEAR(P.ab_errors[i].rms_deg, N.ab_errors[i].rms_deg, 0.5) << N.ab_errors[i].segment;

  // both heads (the up head referred to the down compass): the truth of the
  // down compass still explains the data, and the joint fit recovers it
  const CruiseResult B = runConfig(dir + "/raw/cruise.yaml");
  EXPECT_EQ(B.skipped(), 0);
  for (const char* seg : {"WH-pair-A", "WH-pair-B"}) {
    EXPECT_LT(row(B, seg, FitModel::kTruth).mean_mag, 1.5);
    EXPECT_LT(row(B, seg, FitModel::kJoint).mean_mag, 1.5 * row(B, seg, FitModel::kTruth).mean_mag);
  }
  for (std::size_t k = 0; k < B.stations.size(); ++k) {
    ASSERT_TRUE(B.stations[k].has_comparison);
    EXPECT_NEAR(B.stations[k].comparison.mean_deg, s.up_heading_offset_deg, 5.0);
  }
}


namespace {
/// Rewrite the data lines of a CNV file: edit(cells, scan) changes the
/// whitespace-separated cells of scan `scan` (0-based) in place.
void editCnvScans(const std::string& cnv,
                  const std::function<void(std::vector<std::string>&, std::size_t)>& edit) {
  std::ifstream in(cnv, std::ios::binary);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  in.close();
  std::size_t end = 0;
  while (end < lines.size() && lines[end].rfind("*END*", 0) != 0) ++end;
  for (std::size_t k = end + 1; k < lines.size(); ++k) {
    std::istringstream f(lines[k]);
    std::vector<std::string> cells;
    for (std::string c; f >> c;) cells.push_back(c);
    if (cells.size() < 3) continue;
    const std::vector<std::string> was = cells;
    edit(cells, k - end - 1);
    if (cells == was) continue;
    std::string joined;
    for (const auto& c : cells) joined += "  " + c;
    lines[k] = joined;
  }
  std::ofstream out(cnv, std::ios::binary);
  for (const auto& l : lines) out << l << "\n";
}

/// Rewrite the pressure and depth cells (columns 1 and 2) of scans
/// [first, last] of a simulated CNV file: each to `value`, or, where value is
/// NaN, to the file's own value at scan `first` (a stuck sensor).
/// text: the cells' text instead ("" for value): Sea-Bird's bad_flag
/// "-9.990e-29", which std::to_string would print as -0.000000.
void setCnvPressure(const std::string& cnv, std::size_t first, std::size_t last, double value,
                    const std::string& text = "") {
  std::string p, d;
  editCnvScans(cnv, [&](std::vector<std::string>& cells, std::size_t scan) {
    if (scan < first || scan > last) return;
    if (p.empty()) {
      p = !text.empty() ? text : std::isnan(value) ? cells[1] : std::to_string(value);
      d = !text.empty() ? text : std::isnan(value) ? cells[2] : std::to_string(value);
    }
    cells[1] = p;
    cells[2] = d;
  });
}

/// A small raw cruise (2 + 1 stations) of the dual-head scenario in its
/// own folder (the simulated cruise changed by `change` before its files are
/// written), and its run before any file is changed.
struct SmallRawCruise {
  std::string dir;
  CruiseResult clean;
  explicit SmallRawCruise(const std::string& tag,
                          const std::function<void(SimulatedCruise&)>& change = {})
      : dir(compasscal_test::tempFolder(tag)) {
    Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
    s.compasses[0].stations = 2;
    s.compasses[1].stations = 1;
    SimulatedCruise sim = simulateCruise(s);
    if (change) change(sim);
    writeSimulatedCruiseRaw(sim, s, dir);
    clean = runConfig(dir + "/cruise.yaml", "down");
  }
  CruiseResult rerun() const { return runConfig(dir + "/cruise.yaml", "down"); }
};

/// Rewrite the PD0 file at `path`: edit(bytes, decoded) changes the bytes
/// (the ensembles' byte offsets are the decoded file's).
void editPd0(const std::string& path,
             const std::function<void(std::vector<std::uint8_t>&, const Pd0File&)>& edit) {
  std::vector<std::uint8_t> bytes = pd0test::readBytes(path);
  const Pd0File f = decodePd0(bytes.data(), bytes.size(), path);
  edit(bytes, f);
  pd0test::writeBytes(path, bytes);
}

/// Of a three-station run with both heads: the second station fitted on its
/// down head alone (no up head, no compass comparison), the first on both.
::testing::AssertionResult secondStationOnDownHeadAlone(const CruiseResult& B) {
  if (B.stations.size() != 3) return ::testing::AssertionFailure() << B.stations.size() << " stations";
  const StationResult& st = B.stations[1];
  if (st.skipped) return ::testing::AssertionFailure() << "skipped: " << st.skip_reason;
  if (st.heads.size() != 1 || st.has_comparison)
    return ::testing::AssertionFailure() << st.heads.size() << " heads at station 2";
  if (B.stations[0].heads.size() != 2 || !B.stations[0].has_comparison)
    return ::testing::AssertionFailure() << "station 1 lost its up head";
  return ::testing::AssertionSuccess();
}

int warningsWith(const std::vector<std::string>& warnings, const std::string& text) {
  int n = 0;
  for (const std::string& w : warnings) n += w.find(text) != std::string::npos;
  return n;
}

int warningsWith(const StationResult& st, const std::string& text) {
  return warningsWith(st.warnings, text);
}
}  // namespace

// Two pressure spikes (9999 dbar) in one station's CTD time series: the
// scans are set bad with a warning, and the station's LADCP-CTD lag and
// depth are those of the clean file.  Before, the lag search found -44 s
// instead of -1.6 s (correlation 0.03) and the cast "reached" 3915 m.
TEST(RawRoute, CtdPressureSpikesAreRemovedBeforeTheLag) {
  REQUIRE_SHARED();
  const SmallRawCruise c("spikes");
  const CruiseResult& clean = c.clean;
  const std::string cnv = c.dir + "/raw/STA_002_time.cnv";
  setCnvPressure(cnv, 499, 499, 9999.0);
  setCnvPressure(cnv, 899, 899, 9999.0);
  const CruiseResult spiked = c.rerun();
  ASSERT_EQ(spiked.stations.size(), clean.stations.size());
  const StationResult& a = clean.stations[1];
  const StationResult& b = spiked.stations[1];
  ASSERT_FALSE(b.skipped) << b.skip_reason;
  EXPECT_NEAR(b.lag_s, a.lag_s, 0.05);  // (two scans fewer in the correlation)
  EXPECT_NEAR(b.reduction.max_depth_m, a.reduction.max_depth_m, 0.5);
  EXPECT_EQ(warningsWith(b, "STA_002_time.cnv: 2 of "), 1);
  EXPECT_EQ(warningsWith(b, "scans with a pressure spike"), 1);
}

// Sea-Bird's bad_flag in 200 scans of the CTD's pressure and depth mid-cast
// (a sensor dropout): the ensembles in the gap get no depth and are said as
// in a gap of the record, with their number, not as "outside the CTD
// record" (as until 2026-12-25); the station is used.
TEST(RawRoute, BadFlagScansAreAGapInTheCtdRecordNotOutsideIt) {
  REQUIRE_SHARED();
  const SmallRawCruise c("bad_flag");
  const std::string cnv = c.dir + "/raw/STA_002_time.cnv";
  const CtdCast before = readCtdCnv(cnv);
  const std::size_t first = 800, last = 999;
  ASSERT_GT(before.time.size(), last + 1);
  setCnvPressure(cnv, first, last, 0, "-9.990e-29");
  const CruiseResult R = c.rerun();
  const StationResult& st = R.stations[1];
  ASSERT_FALSE(st.skipped) << st.skip_reason;
  // the ensembles strictly between the last good scan before the gap and the
  // first after it (the gap is 200 s, far above max_depth_gap_s)
  const double t0 = before.time[first - 1], t1 = before.time[last + 1];
  const Pd0File pd0 = readPd0File(c.dir + "/raw/STA_002_01m.000");
  std::size_t in_gap = 0;
  for (const auto& e : pd0.ensembles) in_gap += e.time + st.lag_s > t0 && e.time + st.lag_s < t1;
  ASSERT_GT(in_gap, 10u);
  EXPECT_EQ(warningsWith(st, ": " + std::to_string(in_gap) +
                                 " ensembles in gaps of the CTD record's depths longer than"),
            1)
      << (st.warnings.empty() ? "" : st.warnings.back());
  EXPECT_EQ(warningsWith(st, "outside the CTD record"), 0);
}

// A CTD pressure that reads one value while the package moves (a stuck
// sensor): mid-cast, the stretch is set bad with a warning and the lag is
// found from the rest; stuck to the record's end, the lag search fails and
// the station is skipped with the stuck stretch named.  The simulator's
// noise-free stop at the bottom (the same depth before and after) is not
// called stuck.
TEST(RawRoute, StuckCtdPressureIsSaidAndSetBad) {
  REQUIRE_SHARED();
  const SmallRawCruise c("stuck_ctd");
  const CruiseResult& clean = c.clean;
  for (const StationResult& st : clean.stations) EXPECT_EQ(warningsWith(st, "pressure constant"), 0);
  setCnvPressure(c.dir + "/raw/STA_001_time.cnv", 150, 300, NAN);  // mid-descent, 150 s
  setCnvPressure(c.dir + "/raw/STA_001_time.cnv", 500, 600, NAN);  // and again, 100 s
  setCnvPressure(c.dir + "/raw/STA_002_time.cnv", 300, 100000, NAN);  // to the end
  const CruiseResult R = c.rerun();
  const StationResult& mid = R.stations[0];
  ASSERT_FALSE(mid.skipped) << mid.skip_reason;
  EXPECT_EQ(warningsWith(mid, "STA_001_time.cnv: pressure constant at "), 2);
  EXPECT_EQ(warningsWith(mid, "(scans 150-300, then "), 1);
  EXPECT_EQ(warningsWith(mid, "(scans 500-600, then "), 1);
  EXPECT_NEAR(mid.lag_s, clean.stations[0].lag_s, 0.3);
  ASSERT_TRUE(R.stations[1].skipped);
  EXPECT_NE(R.stations[1].skip_reason.find("pressure constant at"), std::string::npos)
      << R.stations[1].skip_reason;
  EXPECT_NE(R.stations[1].skip_reason.find("to the record's end"), std::string::npos)
      << R.stations[1].skip_reason;
  EXPECT_FALSE(R.stations[2].skipped) << R.stations[2].skip_reason;
}

// A compass that reads one value at every ensemble (stuck or disconnected)
// skips its station with that reason, naming the file; the other stations
// run.  Before, the station entered the fits with its velocities referred
// to north by a dead compass, and nothing was said.
TEST(RawRoute, StuckCompassSkipsItsStationByName) {
  REQUIRE_SHARED();
  const SmallRawCruise stuck("stuck", [](SimulatedCruise& sim) {
    LadcpCast& c = sim.stations[1].cast;
    c.heading.assign(c.heading.size(), 123.45);
  });
  const CruiseResult& R = stuck.clean;
  ASSERT_EQ(R.stations.size(), 3u);
  EXPECT_FALSE(R.stations[0].skipped) << R.stations[0].skip_reason;
  EXPECT_FALSE(R.stations[2].skipped) << R.stations[2].skip_reason;
  ASSERT_TRUE(R.stations[1].skipped);
  EXPECT_NE(R.stations[1].skip_reason.find("STA_002_01m.000: the compass heading is 123.45 deg at every one of its"),
            std::string::npos)
      << R.stations[1].skip_reason;
  // the up head's compass stuck, both heads in use: the station goes on
  // with the down head alone, said
  const SmallRawCruise up("stuck_up", [](SimulatedCruise& sim) {
    ASSERT_TRUE(sim.stations[1].has_up);
    LadcpCast& c = sim.stations[1].up;
    c.heading.assign(c.heading.size(), 200.0);
  });
  const CruiseResult B = runConfig(up.dir + "/cruise.yaml", "both");
  ASSERT_TRUE(secondStationOnDownHeadAlone(B));
  const StationResult& st = B.stations[1];
  EXPECT_EQ(warningsWith(st, "STA_002_01s.000: the compass heading is 200 deg at every one of its"), 1);
  EXPECT_EQ(warningsWith(st, "that head is left out"), 1);
}

// An up head whose record does not overlap the down head's (here station
// 2's up-head clock set 42 days on: another cruise's file, as WS1501's
// config given AB1502's up head) is left out as a stuck compass is, with a
// warning of kind heads_apart naming both files and their spans.  Before,
// the comparison's mean was NaN ("up - down heading nan deg") and the up
// head stayed in heads.csv and the fits.
TEST(RawRoute, UpHeadOfAnotherCastIsLeftOut) {
  REQUIRE_SHARED();
  double down0 = NAN, down1 = NAN, up0 = NAN, up1 = NAN;
  const SmallRawCruise apart("heads_apart", [&](SimulatedCruise& sim) {
    ASSERT_TRUE(sim.stations[1].has_up);
    for (double& t : sim.stations[1].up.time) t += 42 * 86400.0;
    down0 = sim.stations[1].cast.time.front();
    down1 = sim.stations[1].cast.time.back();
    up0 = sim.stations[1].up.time.front();
    up1 = sim.stations[1].up.time.back();
  });
  const CruiseResult B = runConfig(apart.dir + "/cruise.yaml", "both");
  ASSERT_TRUE(secondStationOnDownHeadAlone(B));
  const StationResult& st = B.stations[1];
  // (PD0 times are whole hundredths of a second: the spans to the second)
  const std::string said = "STA_002_01s.000 records " + isoTime(up0) + " to " + isoTime(up1) +
                           " and " + apart.dir + "/raw/STA_002_01m.000 " + isoTime(down0) +
                           " to " + isoTime(down1) + ": the heads' records overlap 0 s";
  EXPECT_EQ(warningsWith(st, said), 1) << said;
  EXPECT_EQ(warningsWith(st, "that head is left out"), 1);
  // no model of the up head there (its note said the down head's before)
  ASSERT_TRUE(B.dual_head);  // the heads fitted separately
  EXPECT_TRUE(B.stations[0].has_up_joint);
  EXPECT_FALSE(st.has_up_joint);
  EXPECT_EQ(st.up_joint.covariance_note, "no up head at this station (its warnings say why)");
  EXPECT_TRUE(std::isnan(st.up_joint.a_deg));
  for (const std::string& w : st.warnings) {
    if (w.find("overlap") != std::string::npos) {
      EXPECT_EQ(warningKind(w), "heads_apart");
    }
  }
}

// The up head's clock 5 s and 60 s ahead of the down head's at every
// station: the lag is found from the heads' vertical velocities (to the
// hundredth of a second where the heads ping together, as the simulator's
// do), the up head's times are moved by it with a warning of kind
// head_clock_lag, and the mounting azimuth is the unshifted run's within
// its sigma.  Before, it came out 11 deg (5 s) and 130 deg (60 s) off,
// silently: the compass comparison paired ensembles 5 or 60 s apart.
TEST(RawRoute, UpHeadClockOffsetIsFoundAndRemoved) {
  REQUIRE_SHARED();
  const SmallRawCruise clean("head_clock_0");
  const CruiseResult A = runConfig(clean.dir + "/cruise.yaml", "both");
  ASSERT_TRUE(A.dual_head);
  for (const StationResult& st : A.stations)  // one clock: nothing said, nothing moved
    EXPECT_EQ(warningsWith(st, "heads' clocks"), 0) << st.number;
  for (double shift_s : {5.0, 60.0}) {
    const SmallRawCruise late("head_clock_" + numberText(shift_s), [&](SimulatedCruise& sim) {
      for (auto& st : sim.stations)
        for (double& t : st.up.time) t += shift_s;
    });
    const CruiseConfig c = readCruiseConfig(late.dir + "/cruise.yaml");
    RawStationOptions o = c.raw;
    o.head = LadcpHead::kBoth;
    const RawStation R = loadRawStation(c.raw_stations[1], o);
    ASSERT_TRUE(R.head_lag_applied) << shift_s;
    const double interval_s = R.cast.time[1] - R.cast.time[0];
    EXPECT_NEAR(R.head_lag_s, -shift_s, interval_s) << shift_s;
    EXPECT_NEAR(R.head_lag_s, -shift_s, 0.01) << shift_s;  // the pings' own times
    const CruiseResult B = runConfig(late.dir + "/cruise.yaml", "both");
    ASSERT_EQ(B.dual_head_fit.mounting.size(), A.dual_head_fit.mounting.size());
    for (std::size_t g = 0; g < A.dual_head_fit.mounting.size(); ++g) {
      const MountingFit& a = A.dual_head_fit.mounting[g];
      const MountingFit& b = B.dual_head_fit.mounting[g];
      ASSERT_TRUE(a.fitted && b.fitted) << g;
      EXPECT_NEAR(b.deg, a.deg, std::max(a.sd_deg, 0.005)) << shift_s << " s, segment " << g;
    }
    for (const StationResult& st : B.stations)
      for (const std::string& w : st.warnings)
        if (w.find("heads' clocks differ") != std::string::npos) {
          EXPECT_EQ(warningKind(w), "head_clock_lag");
          EXPECT_NE(w.find("this head's clock is " + numberText(shift_s) + " s ahead of"),
                    std::string::npos)
              << w;
        }
    EXPECT_EQ(warningCounts(B).at("head_clock_lag"), 3) << shift_s;
  }
}

// The run moved a late up head's times by the clock offset it found;
// `compasscal apply`, referring the up head to the down head's corrected
// heading (up_compass: down), pairs the heads on that clock too
// (stations.csv head_lag_s).  Before, it paired them by their recorded
// clocks within 2 s: 60 s apart, no up ensemble found its partner and the
// up files were left as recorded.
TEST(RawRoute, ApplyPairsTheHeadsOnTheRunsClock) {
  REQUIRE_SHARED();
  const double shift_s = 60.0;
  const SmallRawCruise late("head_clock_apply", [&](SimulatedCruise& sim) {
    for (auto& st : sim.stations)
      for (double& t : st.up.time) t += shift_s;
  });
  CruiseConfig c = readCruiseConfig(late.dir + "/cruise.yaml");
  compasscal_test::withoutModelChoice(&c);
  c.raw.head = LadcpHead::kBoth;
  c.raw.up_compass = UpCompass::kDown;
  const CruiseResult R = runCruise(c, RunOptions{});
  for (const StationResult& st : R.stations) EXPECT_NEAR(st.head_lag_s, -shift_s, 0.01) << st.number;
  writeRunOutputs(R, late.dir + "/out1");
  ApplyOptions opt;
  opt.from_folder = late.dir + "/out1";
  opt.out_folder = late.dir + "/applied";
  const ApplyReport rep = applyCorrection(c, opt);
  for (const std::string& w : rep.warnings)
    EXPECT_EQ(w.find("without a partner of the other head"), std::string::npos) << w;
  int up_files = 0;
  for (const AppliedFile& f : rep.files) {
    if (f.head != "up") continue;
    ++up_files;
    EXPECT_EQ(f.model, "referred to the down head");
    EXPECT_GT(f.patched, f.ensembles * 9 / 10) << f.input;
  }
  EXPECT_EQ(up_files, 3);
}

// Ensembles tilted beyond 20 deg (here 100 of them at pitch 60 deg) lose
// their velocities with a warning, and the station still runs on the rest.
// Before, a package "lying on its side" entered the shear profile as it was.
TEST(RawRoute, TiltedEnsemblesAreSetBad) {
  REQUIRE_SHARED();
  const SmallRawCruise tilted("tilt", [](SimulatedCruise& sim) {
    LadcpCast& c = sim.stations[1].cast;
    for (std::size_t j = 200; j < 300 && j < c.ensembles(); ++j) c.pitch[j] = 60.0;
  });
  const CruiseResult& R = tilted.clean;
  ASSERT_EQ(R.stations.size(), 3u);
  const StationResult& st = R.stations[1];
  ASSERT_FALSE(st.skipped) << st.skip_reason;
  EXPECT_EQ(warningsWith(st, "STA_002_01m.000: 100 ensembles tilted more than 20 deg: velocities set bad"), 1);
  EXPECT_EQ(warningsWith(R.stations[0], "ensembles tilted more than"), 0);
}

// A PD0 file whose configuration changes halfway (here the EX byte of the
// second half of station 2's down-looker ensembles): those ensembles are
// skipped with one warning of kind pd0_config_change naming the field and
// the range.  Before, every skipped ensemble had a warning of its own, all
// with the same ensemble number, and the reason did not say why.  The
// station, left without its bottom and up cast, is fitted on its down cast
// with a warning that names the casts it lost (since 2026-12-25; it was
// skipped); fitted on the mean cast alone it is skipped, with a reason that
// names the change, not only the cast it could not make.
TEST(RawRoute, ConfigurationChangeIsNamedInTheSkipReason) {
  REQUIRE_SHARED();
  const SmallRawCruise c("config_change");
  const std::string pd0 = c.dir + "/raw/STA_002_01m.000";
  std::ifstream in(pd0, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
  in.close();
  const Pd0File f = decodePd0(bytes.data(), bytes.size(), pd0);
  const std::size_t n = f.ensembles.size(), half = n / 2;
  for (std::size_t k = half; k < n; ++k) pd0test::flipCoordinateTransform(&bytes, f.ensembles[k].byte_offset);
  std::ofstream(pd0, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const CruiseResult R = c.rerun();
  ASSERT_EQ(R.stations.size(), 3u);
  const StationResult& st = R.stations[1];
  const std::string said = std::to_string(n - half) + " ensembles (#" + std::to_string(half + 1) +
                           " to #" + std::to_string(n);
  EXPECT_EQ(warningsWith(st, "configuration changed"), 1);
  EXPECT_EQ(warningsWith(st, said), 1);
  EXPECT_EQ(warningKind(st.warnings.front()), "pd0_config_change");
  ASSERT_FALSE(st.skipped) << st.skip_reason;
  EXPECT_EQ(warningsWith(st, "; fitted on the down cast only"), 1);
  EXPECT_EQ(warningKind(st.warnings.back()), "unusable_window");
  EXPECT_TRUE(st.reduction.cast_ok[static_cast<int>(CastWindow::kDown)]);
  EXPECT_FALSE(R.stations[0].skipped) << R.stations[0].skip_reason;
  EXPECT_FALSE(R.stations[2].skipped) << R.stations[2].skip_reason;

  CruiseConfig mean_only = readCruiseConfig(c.dir + "/cruise.yaml");
  compasscal_test::withoutModelChoice(&mean_only);
  ASSERT_TRUE(parseEnum("down", &mean_only.raw.head));
  mean_only.fit_casts = {CastWindow::kMean};
  const CruiseResult M = runCruise(mean_only, RunOptions());
  ASSERT_EQ(M.stations.size(), 3u);
  const StationResult& sm = M.stations[1];
  ASSERT_TRUE(sm.skipped);
  EXPECT_EQ(sm.skip_reason.rfind("no virtual cast in virtual_casts.fit usable: mean virtual cast "
                                 "unusable: ",
                                 0),
            0u)
      << sm.skip_reason;
  EXPECT_NE(sm.skip_reason.find("its files had ensembles left out: " + pd0 + ": " + said),
            std::string::npos)
      << sm.skip_reason;
  EXPECT_NE(sm.skip_reason.find("(coordinate transformation (EX) "), std::string::npos)
      << sm.skip_reason;
  EXPECT_FALSE(M.stations[0].skipped) << M.stations[0].skip_reason;
}

// Station 2's down-looker recorded with an impossible beam angle (system
// configuration "other", fixed-leader byte 90 or 0 deg): the station is
// skipped with a reason that names the file, the ensemble and the value.
// Before, 90 deg gave velocities of 1e15 cm/s into the segment's Table 1
// without a word, and 0 deg lost the station to "cannot align the CTD and
// LADCP clocks".  The byte at 20 deg gives the clean run's station.
TEST(RawRoute, ImpossibleBeamAngleSkipsTheStationByName) {
  REQUIRE_SHARED();
  const SmallRawCruise c("beam_angle");
  const std::string pd0 = c.dir + "/raw/STA_002_01m.000";
  const std::vector<std::uint8_t> clean = pd0test::readBytes(pd0);
  for (const int deg : {90, 0, 20}) {
    pd0test::writeBytes(pd0, clean);
    editPd0(pd0, [deg](std::vector<std::uint8_t>& b, const Pd0File& f) {
      pd0test::setOtherBeamAngle(&b, f, static_cast<std::uint8_t>(deg));
    });
    const CruiseResult R = c.rerun();
    ASSERT_EQ(R.stations.size(), 3u);
    const StationResult& st = R.stations[1];
    EXPECT_FALSE(R.stations[0].skipped) << R.stations[0].skip_reason;
    if (deg == 20) {
      ASSERT_FALSE(st.skipped) << st.skip_reason;
      EXPECT_EQ(st.misfit, c.clean.stations[1].misfit);
      continue;
    }
    ASSERT_TRUE(st.skipped) << deg;
    EXPECT_EQ(st.skip_reason.rfind(pd0 + ": byte offset 0: beam angle " + std::to_string(deg) +
                                       " deg (system configuration 0x",
                                   0),
              0u)
        << st.skip_reason;
    EXPECT_NE(st.skip_reason.find("fixed leader of ensemble 1) outside 1..60 deg"),
              std::string::npos)
        << st.skip_reason;
  }
}

// Station 2's down-looker recorded without the correlation data type (a
// legal PD0: RDI's WD command can leave it out): its velocities are used as
// recorded, with a warning of kind no_correlation.  Before, the missing
// correlation was read as 0 and the screen (below 64 bad) set every velocity
// bad, losing the station.  The simulated beams' correlation is at least 70,
// so the screen rejects none and the cast is the same to the bit.
TEST(RawRoute, Pd0WithoutCorrelationIsNotScreenedButSaid) {
  REQUIRE_SHARED();
  const SmallRawCruise c("no_correlation");
  const std::string pd0 = c.dir + "/raw/STA_002_01m.000";
  const RawStationSpec spec{2, pd0, "", c.dir + "/raw/STA_002_time.cnv"};
  const RawStation with = loadRawStation(spec, RawStationOptions());
  EXPECT_EQ(warningsWith(with.warnings, "correlation"), 0);
  editPd0(pd0, [](std::vector<std::uint8_t>& b, const Pd0File& f) {
    b = pd0test::withoutDataType(b, f, pd0::kCorrelationId);
  });
  const Pd0File stripped = readPd0File(pd0);
  ASSERT_EQ(stripped.ensembles.size(), with.cast.ensembles());
  EXPECT_FALSE(stripped.ensembles.front().has_correlation);
  const RawStation without = loadRawStation(spec, RawStationOptions());
  ASSERT_EQ(without.cast.u.size(), with.cast.u.size());
  std::size_t finite = 0;
  for (std::size_t i = 0; i < with.cast.u.size(); ++i) {
    finite += std::isfinite(with.cast.u[i]);
    EXPECT_EQ(std::memcmp(&with.cast.u[i], &without.cast.u[i], sizeof(double)), 0) << i;
    EXPECT_EQ(std::memcmp(&with.cast.v[i], &without.cast.v[i], sizeof(double)), 0) << i;
    EXPECT_EQ(std::memcmp(&with.cast.w[i], &without.cast.w[i], sizeof(double)), 0) << i;
  }
  EXPECT_GT(finite, with.cast.u.size() / 2);
  const std::string said = pd0 + ": " + std::to_string(stripped.ensembles.size()) + " of " +
                           std::to_string(stripped.ensembles.size()) +
                           " ensembles without a correlation data type";
  ASSERT_EQ(warningsWith(without.warnings, said), 1);
  for (const std::string& w : without.warnings)
    if (w.find(said) != std::string::npos) {
      EXPECT_EQ(warningKind(w), "no_correlation");
    }
  const CruiseResult R = c.rerun();
  ASSERT_FALSE(R.stations[1].skipped) << R.stations[1].skip_reason;
  EXPECT_EQ(R.stations[1].misfit, c.clean.stations[1].misfit);
}

// Station 2's down-looker with the heading bias EB set to 90 deg from its
// 601st ensemble on (the heading field with it, as the instrument records
// it): those ensembles are skipped as a configuration change that names EB.
// Before, the change was not looked at and the first ensemble's EB (0) was
// taken for the whole file: a constant heading error of tens of degrees.
TEST(RawRoute, HeadingBiasChangingMidFileIsNamed) {
  REQUIRE_SHARED();
  const SmallRawCruise c("eb_change");
  const std::string pd0 = c.dir + "/raw/STA_002_01m.000";
  std::size_t n = 0;
  editPd0(pd0, [&n](std::vector<std::uint8_t>& b, const Pd0File& f) {
    n = f.ensembles.size();
    ASSERT_GT(n, 700u);
    for (std::size_t k = 600; k < n; ++k)
      pd0test::editFixedLeader(&b, f.ensembles[k].byte_offset, [](std::uint8_t* fl) {
        pd0::put16(fl + pd0::FixedLeader::kHeadingBias, 9000);
      });
  });
  const CruiseResult R = c.rerun();
  ASSERT_EQ(R.stations.size(), 3u);
  const StationResult& st = R.stations[1];
  const std::string said = pd0 + ": " + std::to_string(n - 600) + " ensembles (#601 to #" +
                           std::to_string(n) + ", byte offsets ";
  ASSERT_EQ(warningsWith(st, said), 1);
  for (const std::string& w : st.warnings)
    if (w.find(said) != std::string::npos) {
      EXPECT_NE(w.find("configuration changed from the first ensemble's (heading bias (EB) deg 0 -> 90)"),
                std::string::npos)
          << w;
      EXPECT_EQ(warningKind(w), "pd0_config_change");
    }
  EXPECT_EQ(warningsWith(st, "heading bias EB ="), 0);  // EB 0 kept for the file
}

// Ensembles 101-400 of station 2's down-looker with an invalid real-time
// clock (month 13, both clock fields), inside the CTD record: they are
// counted as without a valid clock, of kind invalid_clock like the
// per-ensemble clock warnings (which show the clock zero-padded as
// recorded), not as "outside the CTD record".  Before, they were summed up
// as outside the record, and the clock read e.g. "9:7:51.1" for 09:07:51.01.
TEST(RawRoute, InvalidClockEnsemblesAreCountedApart) {
  REQUIRE_SHARED();
  const SmallRawCruise c("invalid_clock");
  const int outside_before = warningsWith(c.clean.stations[1], "outside the CTD record");
  const std::string pd0 = c.dir + "/raw/STA_002_01m.000";
  std::string first_clock;
  editPd0(pd0, [&](std::vector<std::uint8_t>& b, const Pd0File& f) {
    using V = pd0::VariableLeader;
    ASSERT_GT(f.ensembles.size(), 500u);
    char text[32];
    const double t = f.ensembles[100].time;  // 2015-..: the clock as recorded, month 13
    const std::time_t whole = static_cast<std::time_t>(std::floor(t));
    std::tm tm{};
    gmtime_r(&whole, &tm);
    std::snprintf(text, sizeof text, "%04d-13-%02d %02d:%02d:%02d.%02d", tm.tm_year + 1900,
                  tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                  static_cast<int>(std::lround((t - std::floor(t)) * 100)));
    first_clock = text;
    for (std::size_t k = 100; k < 400; ++k)
      pd0test::editDataType(&b, f.ensembles[k].byte_offset, pd0::kVariableLeaderId,
                            [](std::uint8_t* v) {
                              v[V::kRtc + 1] = 13;
                              v[V::kRtcY2k + 2] = 13;
                            });
  });
  const CruiseResult R = c.rerun();
  const StationResult& st = R.stations[1];
  ASSERT_FALSE(st.skipped) << st.skip_reason;
  const std::string counted = pd0 + ": 300 ensembles without a valid clock";
  EXPECT_EQ(warningsWith(st, counted), 1);
  EXPECT_EQ(warningsWith(st, "outside the CTD record"), outside_before);
  const std::string first = pd0 + ": ensemble #101 at byte offset ";
  ASSERT_EQ(warningsWith(st, first), 1);
  for (const std::string& w : st.warnings) {
    if (w.find(counted) != std::string::npos) {
      EXPECT_EQ(warningKind(w), "invalid_clock");
    }
    if (w.find("is not a valid date") != std::string::npos) {
      EXPECT_EQ(warningKind(w), "invalid_clock");
    }
    if (w.find(first) != std::string::npos) {
      EXPECT_NE(w.find(": real-time clock " + first_clock + " is not a valid date"), std::string::npos)
          << w;
    }
  }
}

// Every ensemble of station 2 tilted beyond 20 deg: no velocity is left, so
// the LADCP-CTD lag cannot be found.  The station is skipped with a reason
// that says how many ensembles had a usable vertical velocity and that the
// records overlap (the LADCP's data, not the clocks), and it keeps the
// reader's warning.  Before, the reason asked whether the clocks overlapped
// at all and the tilt warning appeared nowhere.
TEST(RawRoute, StationWithEveryVelocityBadIsSkippedWithItsWarnings) {
  REQUIRE_SHARED();
  std::size_t n = 0;
  const SmallRawCruise tilted("all_tilted", [&n](SimulatedCruise& sim) {
    LadcpCast& c = sim.stations[1].cast;
    c.pitch.assign(c.pitch.size(), 60.0);
    n = c.ensembles();
  });
  const CruiseResult& R = tilted.clean;
  ASSERT_EQ(R.stations.size(), 3u);
  const StationResult& st = R.stations[1];
  ASSERT_TRUE(st.skipped);
  EXPECT_NE(st.skip_reason.find("only 0 of " + std::to_string(n) +
                                " LADCP ensembles have a usable vertical velocity (a lag needs "
                                "30): the cause is the LADCP's velocities, not the clocks"),
            std::string::npos)
      << st.skip_reason;
  EXPECT_EQ(st.skip_reason.find("do the clocks overlap"), std::string::npos) << st.skip_reason;
  ASSERT_EQ(warningsWith(st, "STA_002_01m.000: " + std::to_string(n) +
                                 " ensembles tilted more than 20 deg: velocities set bad"),
            1);
  EXPECT_EQ(warningKind(st.warnings.front()), "tilted_ensembles");
  EXPECT_NE(st.skip_reason.find("its files had ensembles left out: "), std::string::npos)
      << st.skip_reason;
  EXPECT_FALSE(R.stations[0].skipped) << R.stations[0].skip_reason;
}

namespace {
/// Multiply the pressure column (the second) of a CNV's data by factor.
void scaleCnvPressure(const std::string& cnv, double factor) {
  editCnvScans(cnv, [factor](std::vector<std::string>& cells, std::size_t) {
    cells[1] = std::to_string(std::stod(cells[1]) * factor);
  });
}

/// The ratio a "CTD depth rate is Rx the LADCP's" text says (NaN if none).
double saidRateRatio(const std::string& text) {
  const std::string key = "CTD depth rate is ";
  const std::size_t at = text.find(key);
  return at == std::string::npos ? NAN : std::stod(text.substr(at + key.size()));
}
}  // namespace

// A CTD pressure in the wrong unit (kPa under the dbar name: x10; a scale
// of 1.6 in between) correlates with the LADCP's vertical velocity as well
// as the right one; the RMS of the CTD's depth rate against the LADCP's w
// at the lag shows the scale: x10 skips the station naming the CNV and the
// ratio, x1.6 is a warning of kind depth_rate_scale.  The clean cruise says
// neither.  Before, the x10 cast was taken 7671 m deep for 780 m.
TEST(RawRoute, CtdPressureInTheWrongUnitIsSeenInTheDepthRate) {
  REQUIRE_SHARED();
  const SmallRawCruise c("kpa");
  for (const StationResult& st : c.clean.stations) {
    EXPECT_FALSE(st.skipped) << st.skip_reason;
    EXPECT_EQ(warningsWith(st, "CTD depth rate"), 0);
  }
  scaleCnvPressure(c.dir + "/raw/STA_002_time.cnv", 10.0);
  scaleCnvPressure(c.dir + "/raw/STA_003_time.cnv", 1.6);
  const CruiseResult R = c.rerun();
  ASSERT_EQ(R.stations.size(), 3u);
  EXPECT_FALSE(R.stations[0].skipped) << R.stations[0].skip_reason;
  const StationResult& kpa = R.stations[1];
  ASSERT_TRUE(kpa.skipped);
  EXPECT_NE(kpa.skip_reason.find("STA_002_time.cnv: CTD depth rate is "), std::string::npos)
      << kpa.skip_reason;
  EXPECT_NE(kpa.skip_reason.find("pressure not in dbar?"), std::string::npos) << kpa.skip_reason;
  EXPECT_NEAR(saidRateRatio(kpa.skip_reason), 10.0, 0.5) << kpa.skip_reason;
  const StationResult& mid = R.stations[2];
  ASSERT_FALSE(mid.skipped) << mid.skip_reason;
  ASSERT_EQ(warningsWith(mid, "STA_003_time.cnv: CTD depth rate is "), 1);
  for (const std::string& w : mid.warnings)
    if (w.find("CTD depth rate") != std::string::npos) {
      EXPECT_NEAR(saidRateRatio(w), 1.6, 0.05) << w;
      EXPECT_EQ(warningKind(w), "depth_rate_scale");
    }
}

namespace {
/// Move every ensemble's clocks (pre-Y2K and Y2K) of the PD0 file at path
/// by shift_s, as a clock set to another time records them.
void shiftPd0Clocks(const std::string& path, double shift_s) {
  editPd0(path, [&](std::vector<std::uint8_t>& b, const Pd0File& f) {
    for (const Pd0Ensemble& e : f.ensembles)
      pd0test::editDataType(&b, e.byte_offset, pd0::kVariableLeaderId, [&](std::uint8_t* v) {
        int y, mo, d, h, mi;
        double sec;
        utcCivil(e.time + shift_s, &y, &mo, &d, &h, &mi, &sec);
        const int whole = static_cast<int>(sec), hund = static_cast<int>(std::lround((sec - whole) * 100));
        const int f7[7] = {y % 100, mo, d, h, mi, whole, std::min(hund, 99)};
        for (int k = 0; k < 7; ++k) {
          v[pd0::VariableLeader::kRtc + k] = static_cast<std::uint8_t>(f7[k]);
          v[pd0::VariableLeader::kRtcY2k + 1 + k] = static_cast<std::uint8_t>(f7[k]);
        }
        v[pd0::VariableLeader::kRtcY2k] = static_cast<std::uint8_t>(y / 100);
      });
  });
}

CruiseResult runWithCtdTime(const std::string& path, CnvTimeReference ctd_time) {
  CruiseConfig c = readCruiseConfig(path);
  compasscal_test::withoutModelChoice(&c);
  c.raw.head = LadcpHead::kBoth;
  c.raw.ctd_time = ctd_time;
  c.raw.max_lag_s = 3600;
  return runCruise(c, RunOptions{});
}
}  // namespace

// Both heads' clocks 30 min ahead of UTC (set to another time zone), the
// CTD's right.  With the CTD's times NMEA UTC (time_reference nmea_utc) the
// lag found is the clock's, the station says its LADCP clock is off UTC,
// and its windows meet the SADCP and the navigation of their true (UTC)
// times: the cast start, the SADCP velocity and the ship's drift of every
// virtual cast are the unshifted run's.  Before, they were matched 30 min
// late without a word.  With the PC's clock (System UTC) which clock is off
// is unknown: said, nothing moved (the cast starts 30 min late).
TEST(RawRoute, LadcpClockOffUtcIsMatchedOnTheCtdsNmeaClock) {
  REQUIRE_SHARED();
  const double ahead_s = 1800;
  const SmallRawCruise clean("clock_utc_0");
  const SmallRawCruise local("clock_utc_local");
  int shifted = 0;
  for (const auto& f : std::filesystem::directory_iterator(local.dir + "/raw"))
    if (f.path().extension() == ".000") {
      shiftPd0Clocks(f.path().string(), ahead_s);
      ++shifted;
    }
  ASSERT_EQ(shifted, 6);  // three stations, two heads
  const CruiseResult A = runWithCtdTime(clean.dir + "/cruise.yaml", CnvTimeReference::kNmeaUtc);
  const CruiseResult B = runWithCtdTime(local.dir + "/cruise.yaml", CnvTimeReference::kNmeaUtc);
  ASSERT_EQ(A.stations.size(), B.stations.size());
  for (std::size_t i = 0; i < A.stations.size(); ++i) {
    const StationResult& a = A.stations[i];
    const StationResult& b = B.stations[i];
    ASSERT_FALSE(a.skipped || b.skipped) << a.skip_reason << b.skip_reason;
    EXPECT_EQ(warningsWith(a, "off UTC"), 0);
    EXPECT_NEAR(b.lag_s, a.lag_s - ahead_s, 0.5);
    ASSERT_EQ(warningsWith(b, "while the CTD's times are NMEA UTC (timeS from '* NMEA UTC (Time)'): "
                              "the LADCP's clock is off UTC by " + numberText(-b.lag_s) + " s (ahead"),
              1) << b.number;
    EXPECT_NEAR(b.reduction.t_start, a.reduction.t_start + a.lag_s, 0.5) << b.number;  // (the CTD clock)
    for (int w = 0; w < 3; ++w) {
      const VirtualCast& va = a.reduction.cast[w];
      const VirtualCast& vb = b.reduction.cast[w];
      EXPECT_NEAR(std::abs(vb.sadcp - va.sadcp), 0.0, 0.005) << b.number << " window " << w;
      EXPECT_NEAR(std::abs(vb.drift - va.drift), 0.0, 0.005) << b.number << " window " << w;
    }
  }
  for (const StationResult& st : B.stations)
    for (const std::string& w : st.warnings)
      if (w.find("off UTC") != std::string::npos) {
        EXPECT_EQ(warningKind(w), "clock_off_utc");
      }
  const CruiseResult C = runWithCtdTime(local.dir + "/cruise.yaml", CnvTimeReference::kSystemUtc);
  ASSERT_EQ(C.stations.size(), A.stations.size());
  for (std::size_t i = 0; i < C.stations.size(); ++i) {
    if (C.stations[i].skipped) continue;
    EXPECT_EQ(warningsWith(C.stations[i], "one of the two clocks is off UTC by about "), 1);
    EXPECT_NEAR(C.stations[i].reduction.t_start, A.stations[i].reduction.t_start + ahead_s, 1.0);
  }
}
