// Hostile and mistaken netCDF inputs (issue 12): every variable's shape,
// units and magnitude checked; nothing misread, nothing crashes.
#include <gtest/gtest.h>
#include <netcdf.h>

#include <cmath>
#include <functional>
#include <fstream>
#include <iterator>
#include <map>

#include "compasscal/io/codas_netcdf.h"
#include "compasscal/core/conventions.h"
#include "compasscal/io/ladcp_netcdf.h"
#include "compasscal/simulate/simulator.h"
#include "fixtures.h"

using namespace compasscal;

namespace {

/// One variable of a test file: name, dimension names, values (row-major in
/// that order), units attribute ("" none).
struct TestVar {
  std::string name;
  std::vector<std::string> dims;
  std::vector<double> values;
  std::string units;
};

/// A netCDF-4 file with these dimensions, variables and integer global
/// attributes, written with the C API independently of our writers.
void writeTestFile(const std::string& path, const std::map<std::string, std::size_t>& dims,
                   const std::vector<TestVar>& vars, const std::map<std::string, int>& globals) {
  int nc;
  ASSERT_EQ(nc_create(path.c_str(), NC_CLOBBER | NC_NETCDF4, &nc), NC_NOERR);
  std::map<std::string, int> dim_id;
  for (const auto& [name, len] : dims) {
    ASSERT_EQ(nc_def_dim(nc, name.c_str(), len, &dim_id[name]), NC_NOERR);
  }
  std::vector<int> var_id;
  for (const TestVar& v : vars) {
    std::vector<int> ids;
    for (const auto& d : v.dims) ids.push_back(dim_id.at(d));
    int id;
    ASSERT_EQ(nc_def_var(nc, v.name.c_str(), NC_DOUBLE, static_cast<int>(ids.size()), ids.data(), &id),
              NC_NOERR);
    if (!v.units.empty()) nc_put_att_text(nc, id, "units", v.units.size(), v.units.c_str());
    var_id.push_back(id);
  }
  for (const auto& [name, value] : globals) nc_put_att_int(nc, NC_GLOBAL, name.c_str(), NC_INT, 1, &value);
  ASSERT_EQ(nc_enddef(nc), NC_NOERR);
  for (std::size_t i = 0; i < vars.size(); ++i)
    if (!vars[i].values.empty()) {
      ASSERT_EQ(nc_put_var_double(nc, var_id[i], vars[i].values.data()), NC_NOERR);
    }
  ASSERT_EQ(nc_close(nc), NC_NOERR);
}

std::vector<double> transpose(const std::vector<double>& x, std::size_t rows, std::size_t cols) {
  std::vector<double> t(x.size());
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) t[c * rows + r] = x[r * cols + c];
  return t;
}

std::vector<double> scaled(std::vector<double> x, double f) {
  for (double& e : x) e *= f;
  return x;
}

/// A simulated cast as the variables of our LADCP layout.
struct LadcpLayout {
  LadcpCast cast;
  std::map<std::string, std::size_t> dims;
  std::vector<TestVar> vars;
  std::map<std::string, int> globals{{"station", 7}, {"looks_down", 1}};
  TestVar& var(const std::string& name) {
    for (auto& v : vars)
      if (v.name == name) return v;
    throw std::logic_error(name);
  }
};

LadcpLayout ladcpLayout() {
  static const SimulatedCruise sim = simulateCruise(compasscal_test::smallScenario(1, 1000, 0));
  LadcpLayout L;
  L.cast = sim.stations[0].cast;
  const LadcpCast& c = L.cast;
  L.dims = {{"time", c.ensembles()}, {"bin", c.bins()}};
  L.vars = {{"time", {"time"}, c.time, "seconds since 1970-01-01 00:00:00 UTC"},
            {"depth", {"time"}, c.depth, "m"},
            {"heading", {"time"}, c.heading, "degree"},
            {"pitch", {"time"}, c.pitch, "degree"},
            {"roll", {"time"}, c.roll, "degree"},
            {"bin_distance", {"bin"}, c.bin_distance, "m"},
            {"u", {"time", "bin"}, c.u, "m s-1"},
            {"v", {"time", "bin"}, c.v, "m s-1"},
            {"w", {"time", "bin"}, c.w, "m s-1"}};
  return L;
}

using compasscal_test::errorOf;

#define EXPECT_HAS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

void expectSameVelocities(const LadcpCast& a, const LadcpCast& b) {
  ASSERT_EQ(a.u.size(), b.u.size());
  for (std::size_t i = 0; i < a.u.size(); ++i) {
    if (std::isnan(b.u[i])) {
      EXPECT_TRUE(std::isnan(a.u[i]));
      continue;
    }
    ASSERT_NEAR(a.u[i], b.u[i], 1e-9) << i;
    ASSERT_NEAR(a.v[i], b.v[i], 1e-9) << i;
    ASSERT_NEAR(a.w[i], b.w[i], 1e-9) << i;
  }
}

}  // namespace

// Issue 12: depth or heading stored (time, bin) corrupted the heap.
TEST(HostileLadcpNetcdf, TwoDimensionalDepthOrHeadingIsRefused) {
  const std::string dir = compasscal_test::tempFolder("hnc");
  for (const char* name : {"depth", "heading"}) {
    LadcpLayout L = ladcpLayout();
    TestVar& v = L.var(name);
    v.dims = {"time", "bin"};
    v.values.assign(L.cast.ensembles() * L.cast.bins(), 100.0);
    const std::string path = dir + "/" + name + ".nc";
    writeTestFile(path, L.dims, L.vars, L.globals);
    const std::string e = errorOf([&] { readLadcpNetcdf(path); });
    EXPECT_HAS(e, path);
    EXPECT_HAS(e, std::string("variable '") + name + "' has dimensions (time, bin), expected (time)");
  }
}

TEST(HostileLadcpNetcdf, VelocityStoredBinByTimeIsTransposed) {
  const std::string dir = compasscal_test::tempFolder("hnc");
  LadcpLayout L = ladcpLayout();
  for (const char* name : {"u", "v", "w"}) {
    TestVar& v = L.var(name);
    v.dims = {"bin", "time"};
    v.values = transpose(v.values, L.cast.ensembles(), L.cast.bins());
  }
  writeTestFile(dir + "/t.nc", L.dims, L.vars, L.globals);
  const LadcpStationFile f = readLadcpNetcdf(dir + "/t.nc");
  EXPECT_EQ(f.station, 7);
  expectSameVelocities(f.cast, L.cast);
}

TEST(HostileLadcpNetcdf, FewerBinDistancesThanTheBinDimensionIsRefused) {
  const std::string dir = compasscal_test::tempFolder("hnc");
  LadcpLayout L = ladcpLayout();
  L.dims["bin_short"] = L.cast.bins() - 2;
  TestVar& b = L.var("bin_distance");
  b.dims = {"bin_short"};
  b.values.resize(L.cast.bins() - 2);
  writeTestFile(dir + "/b.nc", L.dims, L.vars, L.globals);
  EXPECT_HAS(errorOf([&] { readLadcpNetcdf(dir + "/b.nc"); }),
             "variable 'bin_distance' has dimensions (bin_short), expected (bin)");
}

TEST(HostileLadcpNetcdf, VelocityUnitsAreHonouredAndWrongOnesRefused) {
  const std::string dir = compasscal_test::tempFolder("hnc");
  for (auto [units, factor] : {std::pair<const char*, double>{"cm/s", 100.0}, {"mm s-1", 1000.0},
                               {"centimeter second-1", 100.0}}) {
    LadcpLayout L = ladcpLayout();
    for (const char* name : {"u", "v", "w"}) {
      L.var(name).values = scaled(L.var(name).values, factor);
      L.var(name).units = units;
    }
    writeTestFile(dir + "/c.nc", L.dims, L.vars, L.globals);
    expectSameVelocities(readLadcpNetcdf(dir + "/c.nc").cast, L.cast);
  }
  // cm/s data labelled m/s: a median relative speed of metres per second
  LadcpLayout L = ladcpLayout();
  for (const char* name : {"u", "v", "w"}) L.var(name).values = scaled(L.var(name).values, 100);
  writeTestFile(dir + "/d.nc", L.dims, L.vars, L.globals);
  const std::string e = errorOf([&] { readLadcpNetcdf(dir + "/d.nc"); });
  EXPECT_HAS(e, dir + "/d.nc: variables u, v: ");
  EXPECT_HAS(e, "cm/s labelled as m/s?");
  // units nobody can convert
  LadcpLayout K = ladcpLayout();
  K.var("u").units = "knots";
  writeTestFile(dir + "/k.nc", K.dims, K.vars, K.globals);
  EXPECT_HAS(errorOf([&] { readLadcpNetcdf(dir + "/k.nc"); }),
             "variable 'u': velocity units 'knots' are not m/s, cm/s or mm/s");
  // units of binary bytes are quoted as printable ASCII (the fuzzer's
  // "seconds since 1970-0\xa0\x03" reached the message raw)
  LadcpLayout B = ladcpLayout();
  B.var("time").units = "seconds since 1970-0\xa0\x03";
  writeTestFile(dir + "/b.nc", B.dims, B.vars, B.globals);
  EXPECT_HAS(errorOf([&] { readLadcpNetcdf(dir + "/b.nc"); }),
             "variable 'time': units 'seconds since 1970-0\\xa0\\x03': not an ISO 8601 UTC time");
}

TEST(HostileLadcpNetcdf, NonIncreasingTimeAndImpossibleDepthAreRefused) {
  const std::string dir = compasscal_test::tempFolder("hnc");
  LadcpLayout L = ladcpLayout();
  std::swap(L.var("time").values[10], L.var("time").values[11]);
  writeTestFile(dir + "/t.nc", L.dims, L.vars, L.globals);
  EXPECT_HAS(errorOf([&] { readLadcpNetcdf(dir + "/t.nc"); }),
             "variable 'time': ensemble 11 (");
  LadcpLayout D = ladcpLayout();
  D.var("depth").values = scaled(D.var("depth").values, 1000);  // pressure in Pa-like units
  writeTestFile(dir + "/d.nc", D.dims, D.vars, D.globals);
  EXPECT_HAS(errorOf([&] { readLadcpNetcdf(dir + "/d.nc"); }), "beyond any ocean");
}

// Issue 12: a LADCP glob matching the SADCP file crashed (SIGSEGV): the
// reader now names what is missing.
TEST(HostileLadcpNetcdf, TheSadcpFileIsNotALadcpCast) {
  REQUIRE_SHARED();
  const std::string path = compasscal_test::sharedData() + "/sadcp/os150bb.nc";
  EXPECT_HAS(errorOf([&] { readLadcpNetcdf(path); }), path + ": no dimension 'bin'");
}

namespace {

/// A simulated SADCP as CODAS short-form variables.
struct CodasLayout {
  SadcpProfiles sadcp;
  std::map<std::string, std::size_t> dims;
  std::vector<TestVar> vars;
  TestVar& var(const std::string& name) {
    for (auto& v : vars)
      if (v.name == name) return v;
    throw std::logic_error(name);
  }
};

CodasLayout codasLayout() {
  static const SimulatedCruise sim = simulateCruise(compasscal_test::smallScenario(2, 1000, 0));
  CodasLayout L;
  L.sadcp = sim.sadcp;
  const SadcpProfiles& s = L.sadcp;
  const double origin = utcSeconds(2001, 1, 1);
  std::vector<double> days;
  for (double t : s.time) days.push_back((t - origin) / kSecondsPerDay);
  auto filled = [](std::vector<double> x) {
    for (double& e : x)
      if (!std::isfinite(e)) e = 1e38;
    return x;
  };
  L.dims = {{"time", s.profiles()}, {"depth_cell", s.cells}};
  L.vars = {{"time", {"time"}, days, "days since 2001-01-01 00:00:00"},
            {"lon", {"time"}, s.lon, "degrees_east"},
            {"lat", {"time"}, s.lat, "degrees_north"},
            {"depth", {"time", "depth_cell"}, s.depth, "meter"},
            {"u", {"time", "depth_cell"}, filled(s.u), "meter second-1"},
            {"v", {"time", "depth_cell"}, filled(s.v), "meter second-1"}};
  return L;
}

void expectSameSadcp(const SadcpProfiles& a, const SadcpProfiles& b) {
  ASSERT_EQ(a.u.size(), b.u.size());
  ASSERT_EQ(a.cells, b.cells);
  for (std::size_t i = 0; i < a.u.size(); ++i) {
    if (!std::isfinite(b.u[i])) {
      EXPECT_TRUE(std::isnan(a.u[i]));
      continue;
    }
    ASSERT_NEAR(a.u[i], b.u[i], 1e-9) << i;
    ASSERT_NEAR(a.v[i], b.v[i], 1e-9) << i;
    ASSERT_NEAR(a.depth[i], b.depth[i], 1e-9) << i;
  }
}

}  // namespace

// Issue 12: SADCP in cm/s (even with units = "cm/s") gave offsets of 165 deg.
TEST(HostileCodasNetcdf, CentimetresPerSecondAreHonouredOrRefused) {
  const std::string dir = compasscal_test::tempFolder("hcodas");
  CodasLayout L = codasLayout();
  for (const char* name : {"u", "v"}) {
    std::vector<double>& x = L.var(name).values;
    for (double& e : x)
      if (e != 1e38) e *= 100;
    L.var(name).units = "cm/s";
  }
  writeTestFile(dir + "/cm.nc", L.dims, L.vars, {});
  expectSameSadcp(readCodasNetcdf(dir + "/cm.nc"), L.sadcp);
  L.var("u").units = L.var("v").units = "meter second-1";
  writeTestFile(dir + "/mislabelled.nc", L.dims, L.vars, {});
  const std::string e = errorOf([&] { readCodasNetcdf(dir + "/mislabelled.nc"); });
  EXPECT_HAS(e, dir + "/mislabelled.nc: variables u, v: ");
  EXPECT_HAS(e, "cm/s labelled as m/s?");
}

TEST(HostileCodasNetcdf, TransposedDimensionsAreReadAndOtherShapesRefused) {
  const std::string dir = compasscal_test::tempFolder("hcodas");
  CodasLayout L = codasLayout();
  for (const char* name : {"depth", "u", "v"}) {
    L.var(name).dims = {"depth_cell", "time"};
    L.var(name).values = transpose(L.var(name).values, L.sadcp.profiles(), L.sadcp.cells);
  }
  writeTestFile(dir + "/t.nc", L.dims, L.vars, {});
  expectSameSadcp(readCodasNetcdf(dir + "/t.nc"), L.sadcp);
  CodasLayout M = codasLayout();
  M.var("lat").dims = {"depth_cell"};
  M.var("lat").values.assign(M.sadcp.cells, 10.0);
  writeTestFile(dir + "/m.nc", M.dims, M.vars, {});
  EXPECT_HAS(errorOf([&] { readCodasNetcdf(dir + "/m.nc"); }),
             "variable 'lat' has dimensions (depth_cell), expected (time)");
}

TEST(HostileCodasNetcdf, NonMonotonicTimeIsRefusedNamingTheProfile) {
  const std::string dir = compasscal_test::tempFolder("hcodas");
  CodasLayout L = codasLayout();
  std::swap(L.var("time").values[20], L.var("time").values[21]);
  writeTestFile(dir + "/t.nc", L.dims, L.vars, {});
  const std::string e = errorOf([&] { readCodasNetcdf(dir + "/t.nc"); });
  EXPECT_HAS(e, dir + "/t.nc: variable 'time': profile 21 (");
  EXPECT_HAS(e, "profiles must be in time order");
}

TEST(HostileCodasNetcdf, ReadsFromMemoryAsFromTheFile) {
  REQUIRE_SHARED();
  const std::string path = compasscal_test::sharedData() + "/sadcp/os150bb.nc";
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const SadcpProfiles a = readCodasNetcdf(path);
  const SadcpProfiles b = readCodasNetcdfMemory("os150bb.nc", bytes.data(), bytes.size());
  ASSERT_EQ(a.u.size(), b.u.size());
  for (std::size_t i = 0; i < a.u.size(); i += 7)
    if (std::isfinite(a.u[i])) {
      ASSERT_EQ(a.u[i], b.u[i]);
    }
  EXPECT_HAS(errorOf([&] { readCodasNetcdfMemory("junk", bytes.data(), 100); }), "junk: ");
}

// Issue 12 (found by fuzz_codas_netcdf): a time beyond the calendar reached
// isoTime's undefined behaviour.  Each reader now refuses a time that is not
// a plausible measurement time (1900 to 2200), naming the file and record.
TEST(HostileCodasNetcdf, TimesBeyondTheCalendarOrImplausibleAreRefusedNamingTheProfile) {
  const std::string dir = compasscal_test::tempFolder("hcodas");
  for (double days : {1e300, -1e300, 1e15, 80000.0 /* 2220 */, -40000.0 /* 1891 */}) {
    CodasLayout L = codasLayout();
    L.var("time").values[5] = days;
    for (std::size_t k = 6; k < L.var("time").values.size(); ++k)
      L.var("time").values[k] = days + static_cast<double>(k);  // still in time order
    writeTestFile(dir + "/t.nc", L.dims, L.vars, {});
    const std::string e = errorOf([&] { readCodasNetcdf(dir + "/t.nc"); });
    EXPECT_HAS(e, dir + "/t.nc: variable 'time': profile 5 is at ");
    EXPECT_HAS(e, "not a measurement time (1900 to 2200: wrong units or origin?)");
    if (std::fabs(days) > 1e10) {
      EXPECT_HAS(e, "s since 1970: not a time in the years 0000-9999)");
    }
  }
}

TEST(HostileLadcpNetcdf, TimesBeyondTheCalendarAreRefusedNamingTheEnsemble) {
  const std::string dir = compasscal_test::tempFolder("hnc");
  LadcpLayout L = ladcpLayout();
  std::vector<double>& t = L.var("time").values;
  for (std::size_t j = 0; j < t.size(); ++j) t[j] = 1e300 * (1.0 + 1e-3 * static_cast<double>(j));
  writeTestFile(dir + "/t.nc", L.dims, L.vars, L.globals);
  EXPECT_HAS(errorOf([&] { readLadcpNetcdf(dir + "/t.nc"); }),
             dir + "/t.nc: variable 'time': ensemble 0 is at (1e+300 s since 1970: not a time in "
                   "the years 0000-9999), not a measurement time (1900 to 2200");
}

// Issue 12: an all-fill SADCP left every station "without an SADCP
// profile" (exit 0 then); the reader now says what is wrong with the file.
TEST(HostileCodasNetcdf, AllFillVelocitiesAreRefused) {
  const std::string dir = compasscal_test::tempFolder("hcodas");
  CodasLayout L = codasLayout();
  for (const char* name : {"u", "v"}) L.var(name).values.assign(L.var(name).values.size(), 1e38);
  writeTestFile(dir + "/fill.nc", L.dims, L.vars, {});
  EXPECT_HAS(errorOf([&] { readCodasNetcdf(dir + "/fill.nc"); }),
             dir + "/fill.nc: variables u, v: no valid velocity: all " +
                 std::to_string(L.sadcp.u.size()) + " values are missing or fill values");
}
