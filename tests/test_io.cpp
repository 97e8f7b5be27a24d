#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>

#include "compasscal/io/codas_netcdf.h"
#include "compasscal/core/conventions.h"
#include "compasscal/io/ladcp_netcdf.h"
#include "compasscal/io/magnetic_field.h"
#include "compasscal/simulate/simulator.h"
#include "compasscal/io/truth_table.h"
#include "fixtures.h"

using namespace compasscal;

// The real UHDAS short-form file; spot values read with `ncdump -p 9,17`.
TEST(CodasNetcdf, ReadsRealShortForm) {
  REQUIRE_SHARED();
  const SadcpProfiles s = readCodasNetcdf(compasscal_test::sharedData() + "/sadcp/os150bb.nc");
  ASSERT_EQ(s.profiles(), 4037u);
  ASSERT_EQ(s.cells, 30u);
  const double origin = utcSeconds(2017, 1, 1);
  EXPECT_NEAR(s.time[0], origin + 218.26269675925926 * 86400, 1e-3);
  EXPECT_NEAR(s.time[4036], origin + 232.80020833333333 * 86400, 1e-3);
  EXPECT_NEAR(s.lon[2000], -162.94171111111112, 1e-9);
  EXPECT_NEAR(s.lat[2000], 71.338611111111106, 1e-9);
  EXPECT_NEAR(s.depth[0 * 30 + 0], 14.24, 1e-5);
  EXPECT_NEAR(s.depth[0 * 30 + 29], 130.24, 1e-4);
  EXPECT_NEAR(s.depth[2000 * 30 + 5], 34.2000008, 1e-6);
  EXPECT_NEAR(s.u[2000 * 30 + 5], -0.273534417, 1e-8);
  EXPECT_NEAR(s.v[2000 * 30 + 5], -0.0113072991, 1e-8);
  EXPECT_NEAR(s.u[4 * 30 + 1], -3.49348545, 1e-7);
  EXPECT_TRUE(std::isnan(s.u[0]));  // missing_value 1e38
  int finite = 0;
  for (double x : s.u) finite += std::isfinite(x);
  EXPECT_EQ(finite, 26498);  // = cells with pflag 0 (ncdump)
}

TEST(CodasNetcdf, RoundTripAndErrors) {
  SimulatedCruise sim = simulateCruise(compasscal_test::smallScenario(2, 1000, 0));
  const std::string dir = compasscal_test::tempFolder("io");
  writeCodasNetcdf(sim.sadcp, "test", dir + "/s.nc");
  const SadcpProfiles r = readCodasNetcdf(dir + "/s.nc");
  ASSERT_EQ(r.profiles(), sim.sadcp.profiles());
  for (std::size_t i = 0; i < r.u.size(); i += 97) {
    EXPECT_NEAR(r.u[i], sim.sadcp.u[i], 1e-6);  // stored as float
    EXPECT_NEAR(r.depth[i], sim.sadcp.depth[i], 1e-4);
  }
  for (std::size_t k = 0; k < r.profiles(); k += 13) {
    EXPECT_NEAR(r.time[k], sim.sadcp.time[k], 1e-4);
    EXPECT_NEAR(r.lat[k], sim.sadcp.lat[k], 1e-12);
  }
  std::ofstream(dir + "/junk.nc") << "junk";
  try {
    readCodasNetcdf(dir + "/junk.nc");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("junk.nc"), std::string::npos);
  }
}

TEST(LadcpNetcdf, RoundTrip) {
  SimulatedCruise sim = simulateCruise(compasscal_test::smallScenario(1, 1000, 0));
  const std::string dir = compasscal_test::tempFolder("ladcp");
  const LadcpCast& c = sim.stations[0].cast;
  writeLadcpNetcdf({5, c}, dir + "/a.nc");
  const LadcpStationFile f = readLadcpNetcdf(dir + "/a.nc");
  EXPECT_EQ(f.station, 5);
  ASSERT_EQ(f.cast.ensembles(), c.ensembles());
  ASSERT_EQ(f.cast.bins(), c.bins());
  EXPECT_TRUE(f.cast.looks_down);
  for (std::size_t i = 0; i < c.u.size(); i += 31) {
    if (std::isnan(c.u[i])) {
      EXPECT_TRUE(std::isnan(f.cast.u[i]));
    } else {
      EXPECT_NEAR(f.cast.u[i], c.u[i], 1e-6);
      EXPECT_NEAR(f.cast.v[i], c.v[i], 1e-6);
    }
  }
  EXPECT_DOUBLE_EQ(f.cast.heading[10], c.heading[10]);
  EXPECT_DOUBLE_EQ(f.cast.time[10], c.time[10]);
  EXPECT_THROW(readLadcpNetcdf(dir + "/missing.nc"), std::runtime_error);
}

TEST(TruthTable, RoundTrip) {
  SimulatedCruise sim = simulateCruise(compasscal_test::smallScenario(3, 2000, -500));
  const std::string dir = compasscal_test::tempFolder("truth");
  writeTruthCsv(sim.truth, dir + "/t.csv");
  const auto rows = readTruthCsv(dir + "/t.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_NEAR(rows[1].a_deg, sim.truth[1].a_deg, 1e-6);
  EXPECT_NEAR(rows[1].bf_nT, 2000, 1e-6);
  EXPECT_TRUE(rows[1].from_field);
  std::ofstream(dir + "/bad.csv") << "station,time\n1,x\n";
  EXPECT_THROW(readTruthCsv(dir + "/bad.csv"), std::runtime_error);
}

// IGRF13 through GeographicLib: a value checked against NOAA's calculator
// order of magnitude (North Atlantic 1997: declination about -14 deg at
// 50N 30W, horizontal field about 21000 nT).
TEST(MagneticField, Igrf13NorthAtlantic) {
  REQUIRE_SHARED();
  MagneticField f("igrf13", compasscal_test::sharedData() + "/magnetic");
  const auto e = f.at(utcSeconds(1997, 11, 1), 50.0, -30.0);
  EXPECT_NEAR(e.declination_deg, -14.5, 2.0);
  EXPECT_NEAR(e.horizontal_nT, 21500, 2000);
  EXPECT_GT(e.inclination_deg, 60);
  EXPECT_THROW(MagneticField("nosuchmodel", compasscal_test::sharedData() + "/magnetic"),
               std::runtime_error);
  EXPECT_THROW(f.at(utcSeconds(2100, 1, 1), 0, 0), std::out_of_range);
}

// A coefficient file whose block says more than the file holds is refused
// naming the file, the block and its degree and order, before GeographicLib
// allocates what the block says (degree = order = 40000 in the 28 kB IGRF13
// file: 12.5 GB and 45 s before, then "Failure reading data"); a file cut
// short is refused naming the block that does not fit.
TEST(MagneticField, CoefficientBlocksBeyondTheFileAreRefused) {
  REQUIRE_SHARED();
  const std::string dir = compasscal_test::tempFolder("magnetic_cof");
  std::ifstream wmm(compasscal_test::sharedData() + "/magnetic/igrf13.wmm");
  std::ofstream(dir + "/igrf13.wmm") << wmm.rdbuf();
  std::ifstream in(compasscal_test::sharedData() + "/magnetic/igrf13.wmm.cof", std::ios::binary);
  const std::string cof((std::istreambuf_iterator<char>(in)), {});
  auto refused = [&](const std::string& bytes, const std::string& fragment) {
    std::ofstream(dir + "/igrf13.wmm.cof", std::ios::binary) << bytes;
    try {
      MagneticField f("igrf13", dir);
      ADD_FAILURE() << "no exception for " << fragment;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(dir + "/igrf13.wmm.cof: coefficient block " + fragment),
                std::string::npos)
          << e.what();
    }
  };
  std::string huge = cof;
  const char degree40000[8] = {'\x40', '\x9c', 0, 0, '\x40', '\x9c', 0, 0};  // N = M = 40000
  huge.replace(8, 8, degree40000, 8);
  refused(huge, "0 at byte 8 gives degree 40000 and order 40000");
  refused(cof.substr(0, 28000), "25 (degree 8, order 8) needs 648 bytes from byte 27416, the file has 584");
  std::string backwards = cof;  // degree 0, order -1: a negative sine count
  const char order_minus1[8] = {0, 0, 0, 0, '\xff', '\xff', '\xff', '\xff'};
  backwards.replace(8, 8, order_minus1, 8);
  refused(backwards, "0 at byte 8 gives degree 0 and order -1");
  std::ofstream(dir + "/igrf13.wmm.cof", std::ios::binary) << cof;
  EXPECT_NO_THROW(MagneticField("igrf13", dir));
}

namespace {

/// Copies model `from` of the shared data into `dir` as `as` (NAME.wmm and
/// NAME.wmm.cof), its coefficients all set to 0 when `zero` (blocks of N, M
/// then (M+1)(2N-M+2) - (N+1) doubles after an 8-byte ID, as checked above).
void copyModel(const std::string& from, const std::string& dir, const std::string& as,
               bool zero) {
  std::ifstream wmm(compasscal_test::sharedData() + "/magnetic/" + from + ".wmm");
  std::ofstream(dir + "/" + as + ".wmm") << wmm.rdbuf();
  std::ifstream in(compasscal_test::sharedData() + "/magnetic/" + from + ".wmm.cof",
                   std::ios::binary);
  std::string cof((std::istreambuf_iterator<char>(in)), {});
  for (std::size_t off = 8; zero && off + 8 <= cof.size();) {
    std::int32_t N, M;
    std::memcpy(&N, cof.data() + off, 4);
    std::memcpy(&M, cof.data() + off + 4, 4);
    off += 8;
    const std::size_t n = (M + 1) * (2 * N - M + 2) - (N + 1);
    std::fill(cof.begin() + off, cof.begin() + off + 8 * n, '\0');  // 0.0 is all zero bytes
    off += 8 * n;
  }
  std::ofstream(dir + "/" + as + ".wmm.cof", std::ios::binary) << cof;
}

}  // namespace

// A model whose coefficients are all 0 gave declination 0 and H = 0 at
// every station, silently; a total field outside 15000-75000 nT (the
// Earth's surface field is 22000-67000 nT) is refused naming the model,
// the place, the time and the field.  A WMM2020 file renamed igrf13 is
// named as what it says it is when the time is outside it.
TEST(MagneticField, ImplausibleFieldAndRenamedFileAreNamed) {
  REQUIRE_SHARED();
  const std::string dir = compasscal_test::tempFolder("magnetic_zero");
  copyModel("igrf13", dir, "igrf13", true);
  MagneticField zero("igrf13", dir);
  try {
    zero.at(utcSeconds(2015, 1, 12), 27.0, -79.6);
    ADD_FAILURE() << "a zero field was accepted";
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("magnetic model igrf13 gives a total field of 0 nT "
                                         "(horizontal 0 nT, declination 0.00 deg) at 27.00000 N "
                                         "79.60000 W on 2015-01-12T00:00:00Z"),
              std::string::npos)
        << e.what();
  }
  copyModel("igrf13", dir, "igrf13", false);  // the real one: about 47000 nT there
  EXPECT_NEAR(MagneticField("igrf13", dir).at(utcSeconds(2015, 1, 12), 27.0, -79.6).total_nT,
              47000, 5000);
  copyModel("wmm2020", dir, "igrf13", false);
  try {
    MagneticField("igrf13", dir).at(utcSeconds(2015, 1, 12), 27.0, -79.6);
    ADD_FAILURE() << "2015 accepted by WMM2020";
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("outside magnetic model igrf13 (" + dir +
                                         "/igrf13.wmm names itself wmm2020, World Magnetic "
                                         "Model 2020)"),
              std::string::npos)
        << e.what();
  }
}
