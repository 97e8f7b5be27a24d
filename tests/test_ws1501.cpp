// The real cast end to end: WS1501 station 004 (Florida Straits), PD0 down
// and up heads, Sea-Bird CTD, CODAS MATLAB SADCP.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "compasscal/reduce/cast_reduction.h"
#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/io/magnetic_field.h"
#include "compasscal/core/navigation.h"
#include "compasscal/core/pressure_depth.h"
#include "compasscal/app/raw_station.h"
#include "compasscal/io/sadcp_mat.h"
#include "fixtures.h"

using namespace compasscal;

namespace {
std::string ladcp(const std::string& f) { return compasscal_test::sharedData() + "/ladcp/" + f; }

RawStationSpec spec() {
  return {4, ladcp("WS1501_004_01m.000"), ladcp("WS1501_004_01s.000"), ladcp("WS1501_time_004.cnv")};
}

ReductionSettings settings() {
  ReductionSettings s;  // as configs/ws1501.yaml
  s.down_window_s = 600;
  s.up_window_s = 600;
  s.depth_cell_m = 8;
  return s;
}

/// |LADCP - SADCP| of the mean cast, m/s, for a (possibly altered) cast.
double meanCastMisfit(const LadcpCast& cast, double declination) {
  static const SadcpProfiles sadcp =
      readSadcpMat(ladcp("WS1501_codas3_sadcp.mat"), SadcpMatOptions{2015, "adp"});
  static const Navigation nav = navigationFromSadcp(sadcp);
  const StationReduction r = reduceStation(cast, declination, nav, sadcp, settings());
  EXPECT_TRUE(r.ok) << r.reason;
  const VirtualCast& vc = r.cast[static_cast<int>(CastWindow::kMean)];
  return std::abs(vc.evaluateConstant(0) - vc.sadcp);
}
}  // namespace

TEST(Ws1501, LoadsBothHeadsAndAlignsTheCtd) {
  REQUIRE_SHARED();
  const RawStation r = loadRawStation(spec(), RawStationOptions());
  EXPECT_EQ(r.cast.ensembles(), 1812u);
  ASSERT_EQ(r.heads.size(), 2u);
  EXPECT_EQ(r.heads[1].ensembles, 1798);
  // the clock lag from the vertical-velocity correlation: about a second
  // (+0.4 s with Sea-Bird's start_time as the CTD time base)
  EXPECT_LT(std::fabs(r.lag_s), 2.0);
  EXPECT_GT(r.lag_correlation, 0.9);
  // package depth from the CTD: about 635 m at the bottom of the cast
  double zmax = 0;
  for (double z : r.cast.depth)
    if (std::isfinite(z)) zmax = std::max(zmax, z);
  EXPECT_NEAR(zmax, 635, 10);
  // LDEO_IX's compass comparison (PROVENANCE: -96 deg mounting azimuth,
  // a heading-dependent part of about +-2.5 deg)
  ASSERT_TRUE(r.has_comparison);
  EXPECT_NEAR(r.comparison.mean_deg, -96, 2);
  EXPECT_LT(r.comparison.harmonic_amp_deg, 6);
  EXPECT_GT(r.heads[0].total_turns, 5);  // swung back and forth, ~11 turns
  EXPECT_LT(std::fabs(r.heads[0].net_turns), 1);
}

// The mean-cast LADCP velocity agrees with the SADCP within 10 cm/s in a
// current of about 1.2-1.3 m/s; deliberately wrong inputs make it worse.
TEST(Ws1501, MeanCastAgreesWithSadcpAndWrongInputsHurt) {
  REQUIRE_SHARED();
  const RawStation r = loadRawStation(spec(), RawStationOptions());
  MagneticField igrf("igrf13", compasscal_test::sharedData() + "/magnetic");
  const double D = igrf.at(r.cast.time.front(), 26.995, -79.616).declination_deg;
  EXPECT_NEAR(D, -6.98, 0.05);
  const double good = meanCastMisfit(r.cast, D);
  EXPECT_LT(good, 0.10);

  // heading turned by 90 deg: the instrument's earth velocities turn with it
  LadcpCast turned = r.cast;
  for (std::size_t j = 0; j < turned.ensembles(); ++j) {
    turned.heading[j] = wrap360(turned.heading[j] + 90);
    for (std::size_t b = 0; b < turned.bins(); ++b) {
      const std::size_t i = j * turned.bins() + b;
      // a heading larger by 90 deg turns earth vectors clockwise by 90 deg
      const Complex w = applyHeadingCorrection(Complex(turned.u[i], turned.v[i]), 90);
      turned.u[i] = w.real();
      turned.v[i] = w.imag();
    }
  }
  EXPECT_GT(meanCastMisfit(turned, D), good + 0.10);
  // the declination's sign flipped
  EXPECT_GT(meanCastMisfit(r.cast, -D), good + 0.03);
  // the CTD clock shifted by 5 minutes (lag forced, not estimated)
  RawStationOptions shifted;
  shifted.lag_auto = false;
  shifted.lag_s = r.lag_s + 300;
  const RawStation rs = loadRawStation(spec(), shifted);
  EXPECT_GT(meanCastMisfit(rs.cast, D), good + 0.02);
}

// Both heads: shear from the down and the up head (the up head referred to
// the down compass).  Still within 10 cm/s of the SADCP.
TEST(Ws1501, BothHeads) {
  REQUIRE_SHARED();
  RawStationOptions o;
  o.head = LadcpHead::kBoth;
  o.up_compass = UpCompass::kDown;  // the referral to the down compass
  const RawStation r = loadRawStation(spec(), o);
  ASSERT_TRUE(r.has_second);
  static const SadcpProfiles sadcp =
      readSadcpMat(ladcp("WS1501_codas3_sadcp.mat"), SadcpMatOptions{2015, "adp"});
  const Navigation nav = navigationFromSadcp(sadcp);
  const StationReduction both = reduceStation(r.cast, -6.98, nav, sadcp, settings(), &r.second);
  const StationReduction down = reduceStation(r.cast, -6.98, nav, sadcp, settings());
  ASSERT_TRUE(both.ok) << both.reason;
  const VirtualCast& vb = both.cast[2];
  EXPECT_GT(vb.weight.size(), down.cast[2].weight.size() + 1000);
  const double misfit = std::abs(vb.evaluateConstant(0) - vb.sadcp);
  EXPECT_LT(misfit, 0.10);
  // the referral to the down compass: the up head's heading is now the down
  // head's at the same time (the argument of the down compass's error C; its
  // velocities were turned to that heading plus the mounting azimuth)
  std::size_t k = 0;
  for (std::size_t j = 0; j < r.second.ensembles(); j += 97) {
    if (!std::isfinite(r.second.heading[j])) continue;
    while (k + 1 < r.cast.ensembles() &&
           std::fabs(r.cast.time[k + 1] - r.second.time[j]) <= std::fabs(r.cast.time[k] - r.second.time[j]))
      ++k;
    EXPECT_NEAR(wrap180(r.second.heading[j] - r.cast.heading[k]), 0, 1e-9);
  }
}

// The shipped config runs end to end through the command line.
TEST(Ws1501, ConfigRunsEndToEnd) {
  REQUIRE_SHARED();
  CruiseConfig c = readCruiseConfig(compasscal_test::sourceDir() + "/configs/ws1501.yaml");
  RunOptions o;
  const CruiseResult R = runCruise(c, o);
  ASSERT_EQ(R.stations.size(), 1u);
  const StationResult& st = R.stations[0];
  ASSERT_FALSE(st.skipped) << st.skip_reason;
  EXPECT_EQ(st.number, 4);
  EXPECT_TRUE(st.in_joint);
  const Complex orig = st.misfit[int(FitModel::kOrig)][2];
  EXPECT_LT(std::abs(orig), 0.10);
  // the SADCP sees the Florida Current: strong and northward
  EXPECT_GT(st.reduction.cast[2].sadcp.imag(), 1.0);
  // one station: the joint sinusoid is not identifiable, and the run says so
  // (with the station count and heading coverage) instead of printing numbers
  EXPECT_TRUE(std::isnan(st.joint.a_deg) && std::isnan(st.joint.sb_deg));
  EXPECT_NE(st.joint_note.find("not identifiable: 1 station (too few), headings cover"), std::string::npos) << st.joint_note;
  bool warned = false;
  for (const auto& w : R.warnings) warned |= w.find("joint sinusoid not identifiable") != std::string::npos;
  EXPECT_TRUE(warned);
  const std::string dir = compasscal_test::tempFolder("ws1501");
  const std::string cmd = std::string(COMPASSCAL_BINARY) + " run " + compasscal_test::sourceDir() +
                          "/configs/ws1501.yaml --out " + dir + " --quiet > " + dir + "/log.txt 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream log(dir + "/log.txt");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("LADCP-CTD lag"), std::string::npos);
  EXPECT_NE(text.find("compass comparison"), std::string::npos);
  EXPECT_NE(text.find("mean "), std::string::npos);
  {
    std::ifstream cc(dir + "/compass_comparison.csv");
    std::string header, line;
    std::getline(cc, header);
    EXPECT_EQ(header, "station,down_heading_deg,pairs,up_minus_down_deg");
    int rows = 0, pairs = 0;
    while (std::getline(cc, line)) {
      ++rows;
      pairs += std::stoi(line.substr(line.find(',', line.find(',') + 1) + 1));
    }
    EXPECT_EQ(rows, 36);
    EXPECT_GT(pairs, 1500);  // ensembles of both heads paired in time
    std::ifstream hd(dir + "/heads.csv");
    std::getline(hd, header);
    EXPECT_EQ(header, "station,head,ensembles,net_turns,total_turns,heading_coverage");
  }
  // the pd0 command writes the decode for anyone to compare
  const std::string pd0 = std::string(COMPASSCAL_BINARY) + " pd0 " + ladcp("WS1501_004_01m.000") +
                          " --out " + dir + "/m.nc > /dev/null";
  EXPECT_EQ(std::system(pd0.c_str()), 0);
  EXPECT_TRUE(std::ifstream(dir + "/m.nc").good());
}

// Navigation from a CTD's latitude/longitude columns (bad scans dropped).
TEST(RawStation, NavigationFromCtdColumns) {
  const std::string dir = compasscal_test::tempFolder("ctdnav");
  {
    std::ofstream f(dir + "/c.cnv");
    f << "* System UTC = Jan 13 2015 06:00:00\n# nquan = 4\n"
         "# name 0 = timeS: Time, Elapsed [seconds]\n# name 1 = prDM: Pressure, Digiquartz [db]\n"
         "# name 2 = latitude: Latitude [deg]\n# name 3 = longitude: Longitude [deg]\n"
         "# bad_flag = -9.990e-29\n*END*\n"
         "0.0 1.0 26.99 -79.61\n1.0 2.0 -9.990e-29 -79.61\n2.0 3.0 26.98 -79.60\n";
  }
  const Navigation nav = navigationFromCtd(readCtdCnv(dir + "/c.cnv"));
  ASSERT_EQ(nav.fixes.size(), 2u);
  EXPECT_DOUBLE_EQ(nav.fixes[1].lat, 26.98);
  EXPECT_NEAR(nav.fixes[1].time, utcSeconds(2015, 1, 13, 6, 0, 2), 1e-6);
  double lat, lon;
  ASSERT_TRUE(nav.positionAt(utcSeconds(2015, 1, 13, 6, 0, 1), 10, &lat, &lon));
  EXPECT_NEAR(lat, 26.985, 1e-9);
  // a CTD without such columns gives no navigation (the run says why)
  REQUIRE_SHARED();
  EXPECT_TRUE(navigationFromCtd(readCtdCnv(ladcp("WS1501_time_004.cnv"))).fixes.empty());
}

// The second real dual-head cast (AB1502 station 053: 150 kHz down, 300 kHz
// up, no SADCP): both heads load, the clock lag is found, and the package
// reaches the depth of the CTD's own binned profile (317 dbar).
TEST(RawStation, Ab1502DualHeadCast) {
  REQUIRE_SHARED();
  RawStationOptions o;
  o.head = LadcpHead::kBoth;
  const RawStation r = loadRawStation(
      {53, ladcp("AB1502_053_01m.000"), ladcp("AB1502_053_01s.000"), ladcp("AB1502_time_053.cnv")}, o);
  ASSERT_TRUE(r.has_second);
  EXPECT_EQ(r.cast.bins(), 16u);   // the 150 kHz down-looker
  EXPECT_EQ(r.second.bins(), 20u); // the 300 kHz up-looker
  EXPECT_FALSE(r.second.looks_down);
  EXPECT_LT(std::fabs(r.lag_s), 2.0);
  EXPECT_GT(r.lag_correlation, 0.9);
  double zmax = 0;
  for (double z : r.cast.depth)
    if (std::isfinite(z)) zmax = std::max(zmax, z);
  const CtdCast profile = readCtdCnv(ladcp("AB1502_profile_053.cnv"));
  double pmax = 0;
  for (double p : profile.pressure_dbar)
    if (std::isfinite(p)) pmax = std::max(pmax, p);
  EXPECT_NEAR(pmax, 317.0, 0.5);
  const double lat = std::isfinite(r.ctd_lat) ? r.ctd_lat : 45.0;
  EXPECT_NEAR(zmax, depthFromPressureUnesco1983(pmax, lat), 3.0);
  EXPECT_TRUE(std::isfinite(r.comparison.mean_deg));
}
