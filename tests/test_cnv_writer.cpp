// Tests of the Sea-Bird .cnv writer: the inverse UNESCO 1983 pressure, and
// the round trip of a simulated cast's CTD time series through readCtdCnv.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <string>

#include <yaml-cpp/yaml.h>

#include "compasscal/io/cnv_writer.h"
#include "compasscal/core/conventions.h"
#include "compasscal/io/ctd_cnv.h"
#include "compasscal/core/pressure_depth.h"
#include "compasscal/simulate/scenario.h"
#include "compasscal/simulate/simulator.h"
#include "pd0_test_util.h"

using namespace compasscal;

TEST(CnvWriter, PressureFromDepthInvertsUnesco1983) {
  // UNESCO 44 check value: 10000 dbar at 30 deg -> 9712.653 m (to 1 mm)
  EXPECT_NEAR(pressureFromDepthUnesco1983(9712.653, 30.0), 10000.0, 1.1e-3);
  EXPECT_DOUBLE_EQ(pressureFromDepthUnesco1983(0.0, 10.0), 0.0);
  double worst = 0;
  for (double lat : {-75.0, 0.0, 27.0, 60.0, 90.0})
    for (double z = -5.0; z <= 6000.0; z += 37.3) {
      const double p = pressureFromDepthUnesco1983(z, lat);
      worst = std::max(worst, std::fabs(depthFromPressureUnesco1983(p, lat) - z));
    }
  EXPECT_LT(worst, 1e-8);
  EXPECT_TRUE(std::isnan(pressureFromDepthUnesco1983(NAN, 0.0)));
  EXPECT_THROW(pressureFromDepthUnesco1983(100.0, 91.0), std::invalid_argument);
  EXPECT_THROW(pressureFromDepthUnesco1983(20000.0, 0.0), std::invalid_argument);
}

TEST(CnvWriter, RoundTripThroughReader) {
  const std::string text =
      "scenario: cnv-writer\n"
      "seed: 5\n"
      "start_time: 2015-01-13T06:07:35.37Z\n"
      "track: [[26.9945, -79.616]]\n"
      "magnetic: {horizontal_field_nT: 25000, declination_deg: -6.98}\n"
      "compasses:\n"
      "  - {name: C1, stations: 1, spurious_field_nT: {forward: [0, 0], starboard: [0, 0]}}\n"
      "cast: {depth_m: [600, 700], ensemble_s: 1.37, winch_rate_m_s: 0.8}\n";
  const Scenario sc = scenarioFromYaml(YAML::Load(text), "cnv-writer", ".");
  const SimulatedCruise cruise = simulateCruise(sc);
  const LadcpCast& cast = cruise.stations[0].cast;
  const double lat = cruise.truth[0].lat, lon = cruise.truth[0].lon;
  const double offset = -3.25;  // CTD clock behind the LADCP's
  const CtdTimeSeries series = ctdSeriesFromCast(cast, lat, lon, 1.0, offset);
  ASSERT_GT(series.time.size(), 1000u);
  // the whole cast and kCtdMarginS at each end (a lag found within it
  // leaves every ensemble a depth)
  EXPECT_NEAR(series.time.front(), cast.time.front() + offset - kCtdMarginS, 1e-9);
  EXPECT_GE(series.time.back(), cast.time.back() + offset + kCtdMarginS - 1.0);
  EXPECT_LE(series.time.back(), cast.time.back() + offset + kCtdMarginS + 1e-9);
  EXPECT_DOUBLE_EQ(series.depth_m.front(), cast.depth.front());
  EXPECT_DOUBLE_EQ(series.depth_m.back(), cast.depth.back());
  // depth truth of the simulator's downcast: 5 m + winch rate x elapsed time
  const double t_down = (*std::max_element(cast.depth.begin(), cast.depth.end()) - 5.0) / 0.8;
  double worst_interp = 0;
  for (std::size_t i = 0; i < series.time.size(); ++i) {
    const double tr = series.time[i] - offset - cast.time.front();
    if (tr >= 0 && tr < t_down - 2.0)
      worst_interp = std::max(worst_interp, std::fabs(series.depth_m[i] - (5.0 + 0.8 * tr)));
  }
  EXPECT_LT(worst_interp, 1e-6);

  pd0test::TempDir dir;
  const std::string path = dir.file("STA_001_time.cnv");
  writeCtdCnv(series, path);
  const CtdCast ctd = readCtdCnv(path);
  ASSERT_EQ(ctd.scans(), series.time.size());
  EXPECT_EQ(ctd.start_time_source, "start_time");
  EXPECT_DOUBLE_EQ(ctd.start_time, std::floor(series.time.front()));
  EXPECT_DOUBLE_EQ(ctd.system_utc, ctd.start_time);
  EXPECT_DOUBLE_EQ(ctd.interval_s, 1.0);
  EXPECT_EQ(ctd.interval_unit, "seconds");
  EXPECT_NEAR(ctd.bad_flag, -9.99e-29, 1e-33);
  EXPECT_EQ(ctd.pressure_column, "prDM");
  ASSERT_GE(ctd.columnIndex("depSM"), 0);
  ASSERT_GE(ctd.columnIndex("t090C"), 0);
  // NMEA position written to 0.01 minute
  EXPECT_NEAR(ctd.lat, lat, 0.005 / 60 + 1e-12);
  EXPECT_NEAR(ctd.lon, lon, 0.005 / 60 + 1e-12);
  double dt = 0, dp = 0, dz = 0, dzcol = 0;
  for (std::size_t i = 0; i < ctd.scans(); ++i) {
    dt = std::max(dt, std::fabs(ctd.time[i] - series.time[i]));
    dp = std::max(dp, std::fabs(ctd.pressure_dbar[i] -
                                pressureFromDepthUnesco1983(series.depth_m[i], lat)));
    dz = std::max(dz, std::fabs(depthFromPressureUnesco1983(ctd.pressure_dbar[i], lat) -
                                series.depth_m[i]));
    dzcol = std::max(dzcol, std::fabs(ctd.depth_m[i] - series.depth_m[i]));
  }
  std::cout << "[cnv round trip] " << ctd.scans() << " scans: max |dt| " << dt
            << " s, max |dp| " << dp << " dbar, depth via UNESCO 1983 " << dz * 1e3
            << " mm, depSM column " << dzcol * 1e3 << " mm\n";
  EXPECT_LE(dt, 0.0005 + 1e-6);   // timeS to 0.001 s
  EXPECT_LE(dp, 0.0005 + 1e-9);   // prDM to 0.001 dbar
  EXPECT_LE(dz, 1e-3);            // depth back through pressure_depth: 1 mm
  EXPECT_LE(dzcol, 0.0005 + 1e-9);

  // CRLF line ends, the header ends in *END*
  std::ifstream in(path, std::ios::binary);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "* Sea-Bird SBE 9 Data File:\r");
}

TEST(CnvWriter, RejectsBadSeries) {
  CtdTimeSeries s;
  pd0test::TempDir dir;
  EXPECT_THROW(writeCtdCnv(s, dir.file("a.cnv")), std::invalid_argument);
  s.time = {1e9, 1e9 + 1};
  s.depth_m = {10, NAN};
  EXPECT_THROW(writeCtdCnv(s, dir.file("b.cnv")), std::invalid_argument);
  s.depth_m = {10, 11};
  s.time = {1e9, 1e9};
  EXPECT_THROW(writeCtdCnv(s, dir.file("c.cnv")), std::invalid_argument);
  s.time = {1e9, 1e9 + 1};
  EXPECT_NO_THROW(writeCtdCnv(s, dir.file("d.cnv")));
  LadcpCast one;
  one.time = {1e9};
  one.depth = {10};
  EXPECT_THROW(ctdSeriesFromCast(one, 0, 0), std::invalid_argument);
}
