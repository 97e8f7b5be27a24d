// CODAS/LDEO MATLAB SADCP reader.  Spot values of the real WS1501 file were
// printed by an independent path: a stdlib-only Python MAT-v5 parser
// (zlib + struct, no matio), which also printed adp.date_string.
#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "compasscal/core/conventions.h"
#include "compasscal/io/ctd_cnv.h"
#include "compasscal/io/sadcp_mat.h"

namespace compasscal {
namespace {

const std::string kMat = COMPASSCAL_SOURCE_DIR "/../shared/data/ladcp/WS1501_codas3_sadcp.mat";
const std::string kCnv = COMPASSCAL_SOURCE_DIR "/../shared/data/ladcp/WS1501_time_004.cnv";

bool exists(const std::string& p) { return static_cast<bool>(std::ifstream(p)); }

double at(const std::vector<double>& a, const SadcpProfiles& s, std::size_t k, std::size_t c) {
  return a[k * s.cells + c];
}

TEST(SadcpMat, RealFileDimensionsAndDepths) {
  if (!exists(kMat)) GTEST_SKIP() << "real data not found: " << kMat;
  const SadcpProfiles s = readSadcpMat(kMat);
  EXPECT_EQ(s.source, kMat);
  EXPECT_EQ(s.profiles(), 224u);
  EXPECT_EQ(s.cells, 80u);
  ASSERT_EQ(s.u.size(), 224u * 80u);
  ASSERT_EQ(s.v.size(), 224u * 80u);
  ASSERT_EQ(s.depth.size(), 224u * 80u);
  ASSERT_EQ(s.lat.size(), 224u);
  ASSERT_EQ(s.lon.size(), 224u);
  // depth is stored as uint16 5, 15, ..., 795 (cell centres): the same for every profile.
  for (std::size_t k : {0u, 130u, 223u}) {
    EXPECT_DOUBLE_EQ(at(s.depth, s, k, 0), 5.0);
    EXPECT_DOUBLE_EQ(at(s.depth, s, k, 10), 105.0);
    EXPECT_DOUBLE_EQ(at(s.depth, s, k, 79), 795.0);
  }
}

TEST(SadcpMat, RealFileSpotValuesInMetresPerSecond) {
  if (!exists(kMat)) GTEST_SKIP() << "real data not found: " << kMat;
  const SadcpProfiles s = readSadcpMat(kMat);
  // (profile, cell, u cm/s, v cm/s) from the independent parser.
  struct Spot { std::size_t k, c; double u, v; };
  const Spot spots[] = {
      {0, 10, 7.9158201813697815, 93.8816249370575},
      {100, 10, -14.184704422950745, 105.92261552810669},
      {100, 40, -1.6965946182608604, 75.4145622253418},
      {130, 5, 1.5850463882088661, 132.44473934173584},
      {130, 10, -17.392101883888245, 133.13101530075073},
      {133, 20, -0.17781242495402694, 113.99856805801392},
      {136, 3, -3.0379127711057663, 131.4375638961792},
  };
  for (const Spot& p : spots) {
    EXPECT_NEAR(at(s.u, s, p.k, p.c), p.u / 100.0, 1e-15) << "k=" << p.k << " c=" << p.c;
    EXPECT_NEAR(at(s.v, s, p.k, p.c), p.v / 100.0, 1e-15) << "k=" << p.k << " c=" << p.c;
  }
  // The Florida Current: |v| peaks at 1.559 m/s in the file (not 155.9: units converted).
  double vmax = 0;
  for (double x : s.v)
    if (std::isfinite(x)) vmax = std::max(vmax, std::fabs(x));
  EXPECT_NEAR(vmax, 1.5593245029449463, 1e-12);
}

TEST(SadcpMat, RealFileNaNGapsKept) {
  if (!exists(kMat)) GTEST_SKIP() << "real data not found: " << kMat;
  const SadcpProfiles s = readSadcpMat(kMat);
  std::size_t nu = 0, nv = 0, mismatch = 0;
  for (std::size_t i = 0; i < s.u.size(); ++i) {
    nu += std::isnan(s.u[i]);
    nv += std::isnan(s.v[i]);
    mismatch += std::isnan(s.u[i]) != std::isnan(s.v[i]);
  }
  EXPECT_EQ(nu, 10928u);
  EXPECT_EQ(nv, 10928u);
  EXPECT_EQ(mismatch, 0u);
  // Profile 130: cells 0-2 empty (near surface), 35 empty in all.
  EXPECT_TRUE(std::isnan(at(s.u, s, 130, 0)));
  EXPECT_TRUE(std::isnan(at(s.u, s, 130, 2)));
  EXPECT_FALSE(std::isnan(at(s.u, s, 130, 3)));
  std::size_t n130 = 0;
  for (std::size_t c = 0; c < s.cells; ++c) n130 += std::isnan(at(s.u, s, 130, c));
  EXPECT_EQ(n130, 35u);
}

TEST(SadcpMat, RealFileTimesAndPositions) {
  if (!exists(kMat)) GTEST_SKIP() << "real data not found: " << kMat;
  const SadcpProfiles s = readSadcpMat(kMat);
  // adp.date_string rows: "12-Jan-2015 18:44:38", "13-Jan-2015 06:10:13", "13-Jan-2015 18:35:16".
  EXPECT_EQ(isoTime(s.time[0]), "2015-01-12T18:44:38Z");
  EXPECT_EQ(isoTime(s.time[130]), "2015-01-13T06:10:13Z");
  EXPECT_EQ(isoTime(s.time[223]), "2015-01-13T18:35:16Z");
  // tday is zero-based: tday[0] = 11.78099537037037 -> Jan 1 + 11.781 days.
  EXPECT_NEAR(s.time[0], utcSeconds(2015, 1, 1) + 11.78099537037037 * 86400.0, 1e-3);
  EXPECT_DOUBLE_EQ(s.lat[130], 26.995261111111112);
  EXPECT_DOUBLE_EQ(s.lon[130], -79.61548333333332);
  EXPECT_DOUBLE_EQ(s.lat[0], 26.32124027777778);
  EXPECT_DOUBLE_EQ(s.lon[223], -80.00919722222221);
  // Same times when the year is given for tday (cross-checked against matdate).
  SadcpMatOptions o;
  o.year = 2015;
  const SadcpProfiles s2 = readSadcpMat(kMat, o);
  for (std::size_t k = 0; k < s.profiles(); ++k) EXPECT_NEAR(s2.time[k], s.time[k], 1e-3);
  // A wrong year contradicts matdate: error naming both times.
  o.year = 2014;
  try {
    readSadcpMat(kMat, o);
    ADD_FAILURE() << "no exception for year 2014";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("2014-01-12T18:44:38Z"), std::string::npos) << m;
    EXPECT_NE(m.find("2015-01-12T18:44:38Z"), std::string::npos) << m;
  }
}

TEST(SadcpMat, RealFileCoversTheCtdCast) {
  if (!exists(kMat) || !exists(kCnv)) GTEST_SKIP() << "real data not found: " << kMat << ", " << kCnv;
  const SadcpProfiles s = readSadcpMat(kMat);
  const CtdCast ctd = readCtdCnv(kCnv);
  const double t0 = ctd.time.front(), t1 = ctd.time.back();  // 06:09:02 .. 06:42:47 UTC
  std::vector<std::size_t> inside;
  for (std::size_t k = 0; k < s.profiles(); ++k)
    if (s.time[k] >= t0 && s.time[k] <= t1) inside.push_back(k);
  // Mid-times 06:10:13 (k=130) .. 06:40:15 (k=136), read from adp.date_string.
  ASSERT_EQ(inside.size(), 7u);
  EXPECT_EQ(inside.front(), 130u);
  EXPECT_EQ(inside.back(), 136u);
  // 5-minute averages overlapping the CTD record: k = 130..137 (137 spans 06:42:43-06:47:43).
  std::size_t overlapping = 0;
  for (std::size_t k = 0; k < s.profiles(); ++k)
    overlapping += (s.time[k] + 150.0 >= t0 && s.time[k] - 150.0 <= t1);
  EXPECT_EQ(overlapping, 8u);
  // The ship stays within 2 km of the CTD's NMEA start position (26 59.67 N, 79 36.96 W).
  for (std::size_t k : inside) {
    const double dn = (s.lat[k] - ctd.lat) * 111.2;
    const double de = (s.lon[k] - ctd.lon) * 111.2 * std::cos(ctd.lat * kDegToRad);
    EXPECT_LT(std::hypot(dn, de), 2.0) << "profile " << k;
  }
  // The first profile is 85 m north and 52 m east of it.
  EXPECT_NEAR((s.lat[130] - ctd.lat) * 111.2, 0.085, 0.005);
}

// ---- synthetic files written with matio

struct Field {
  std::string name;
  std::vector<double> data;
  std::size_t rows, cols;
  std::string text;  // for char fields (data empty)
};

matvar_t* makeVar(const Field& f) {
  if (!f.text.empty()) {
    std::size_t dims[2] = {1, f.text.size()};
    return Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UINT8, 2, dims,
                         const_cast<char*>(f.text.data()), 0);
  }
  std::size_t dims[2] = {f.rows, f.cols};
  return Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                       const_cast<double*>(f.data.data()), 0);
}

// Write a struct "adp" with the given fields (and optional notes) to a MAT v5
// file (or another version: MAT_FT_MAT73 is MATLAB's `save -v7.3`, HDF5).
std::string writeMat(const std::string& name, const std::vector<Field>& fields,
                     const std::vector<Field>& notes = {}, const char* struct_name = "adp",
                     mat_ft version = MAT_FT_MAT5) {
  const std::string path = ::testing::TempDir() + "compasscal_sadcp_" + name;
  mat_t* m = Mat_CreateVer(path.c_str(), nullptr, version);
  EXPECT_NE(m, nullptr);
  std::vector<const char*> names;
  for (const auto& f : fields) names.push_back(f.name.c_str());
  if (!notes.empty()) names.push_back("notes");
  std::size_t one[2] = {1, 1};
  matvar_t* s = Mat_VarCreateStruct(struct_name, 2, one, names.data(), static_cast<unsigned>(names.size()));
  for (const auto& f : fields) Mat_VarSetStructFieldByName(s, f.name.c_str(), 0, makeVar(f));
  if (!notes.empty()) {
    std::vector<const char*> nn;
    for (const auto& f : notes) nn.push_back(f.name.c_str());
    matvar_t* ns = Mat_VarCreateStruct(nullptr, 2, one, nn.data(), static_cast<unsigned>(nn.size()));
    for (const auto& f : notes) Mat_VarSetStructFieldByName(ns, f.name.c_str(), 0, makeVar(f));
    Mat_VarSetStructFieldByName(s, "notes", 0, ns);
  }
  Mat_VarWrite(m, s, MAT_COMPRESSION_NONE);
  Mat_VarFree(s);
  Mat_Close(m);
  return path;
}

// 2 cells x 3 profiles, column-major as MATLAB: u(c, k) = 100*k + c (cm/s).
std::vector<Field> smallFields() {
  const double nan = std::nan("");
  return {
      {"u", {0, 1, 100, nan, 200, 201}, 2, 3, ""},
      {"v", {10, 11, 110, nan, 210, 211}, 2, 3, ""},
      {"depth", {20, 30}, 2, 1, ""},
      {"tday", {0.0, 0.5, 31.25}, 1, 3, ""},
      {"lon", {-79.5, -79.6, nan}, 1, 3, ""},
      {"lat", {26.9, 27.0, 27.1}, 1, 3, ""},
  };
}

void expectError(const std::string& path, const SadcpMatOptions& o,
                 std::initializer_list<std::string> fragments) {
  try {
    readSadcpMat(path, o);
    ADD_FAILURE() << "no exception for " << path;
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "message: " << msg;
  }
}

// A file saved with `save -v7.3` (HDF5 inside the MAT header) reads as the
// same struct saved as Level 5: the header check leaves it to matio, which
// reads HDF5.
TEST(SadcpMat, Version73ReadsAsLevel5) {
  SadcpMatOptions o;
  o.year = 2016;
  const std::string v73 = writeMat("small73.mat", smallFields(), {}, "adp", MAT_FT_MAT73);
  std::ifstream in(v73, std::ios::binary);
  std::string head(128, '\0');
  ASSERT_TRUE(in.read(&head[0], 128));
  ASSERT_EQ(head.rfind("MATLAB 7.3 MAT-file", 0), 0u) << head.substr(0, 40);
  const SadcpProfiles a = readSadcpMat(writeMat("small5.mat", smallFields()), o);
  const SadcpProfiles b = readSadcpMat(v73, o);
  ASSERT_EQ(b.profiles(), a.profiles());
  ASSERT_EQ(b.cells, a.cells);
  auto same = [](const std::vector<double>& x, const std::vector<double>& y) {
    if (x.size() != y.size()) return false;
    for (std::size_t i = 0; i < x.size(); ++i)
      if (!(x[i] == y[i] || (std::isnan(x[i]) && std::isnan(y[i])))) return false;
    return true;
  };
  EXPECT_TRUE(same(b.u, a.u));
  EXPECT_TRUE(same(b.v, a.v));
  EXPECT_TRUE(same(b.depth, a.depth));
  EXPECT_TRUE(same(b.time, a.time));
  EXPECT_TRUE(same(b.lon, a.lon));
  EXPECT_TRUE(same(b.lat, a.lat));
}

TEST(SadcpMat, SyntheticLayoutUnitsAndTday) {
  SadcpMatOptions o;
  o.year = 2016;
  const SadcpProfiles s = readSadcpMat(writeMat("small.mat", smallFields()), o);
  ASSERT_EQ(s.profiles(), 3u);
  ASSERT_EQ(s.cells, 2u);
  // row-major profile by profile, m/s
  EXPECT_DOUBLE_EQ(s.u[0 * 2 + 1], 0.01);
  EXPECT_DOUBLE_EQ(s.u[1 * 2 + 0], 1.00);
  EXPECT_TRUE(std::isnan(s.u[1 * 2 + 1]));
  EXPECT_TRUE(std::isnan(s.v[1 * 2 + 1]));
  EXPECT_DOUBLE_EQ(s.v[2 * 2 + 1], 2.11);
  EXPECT_DOUBLE_EQ(s.depth[2 * 2 + 0], 20.0);
  EXPECT_DOUBLE_EQ(s.depth[2 * 2 + 1], 30.0);
  // tday zero-based: 0 = Jan 1 00:00, 31.25 = Feb 1 06:00 (2016).
  EXPECT_DOUBLE_EQ(s.time[0], utcSeconds(2016, 1, 1));
  EXPECT_DOUBLE_EQ(s.time[1], utcSeconds(2016, 1, 1, 12));
  EXPECT_DOUBLE_EQ(s.time[2], utcSeconds(2016, 2, 1, 6));
  EXPECT_TRUE(std::isnan(s.lon[2]));
  EXPECT_DOUBLE_EQ(s.lat[2], 27.1);
}

// CODAS writes 1e38 where a profile has no position (the case nav_fill:
// the station was skipped as "non-finite misfit or sigma", naming nothing):
// read as NaN, as the netCDF reader does, for the navigation screen to
// count as "without a position".
TEST(SadcpMat, FillPositionsReadAsNaN) {
  SadcpMatOptions o;
  o.year = 2016;
  auto f = smallFields();
  f[4].data = {-79.5, 1e38, -79.7};
  f[5].data = {26.9, 1e38, 27.1};
  const SadcpProfiles s = readSadcpMat(writeMat("fill.mat", f), o);
  EXPECT_DOUBLE_EQ(s.lat[0], 26.9);
  EXPECT_TRUE(std::isnan(s.lat[1]));
  EXPECT_TRUE(std::isnan(s.lon[1]));
  EXPECT_DOUBLE_EQ(s.lon[2], -79.7);
}

TEST(SadcpMat, SyntheticYearFromNotesAndMetresPerSecond) {
  auto f = smallFields();
  for (int i : {0, 1})
    for (double& x : f[i].data) x /= 100;  // the same currents in m/s
  const SadcpProfiles s = readSadcpMat(
      writeMat("notes.mat", f,
               {{"velocity_units", {}, 0, 0, "m/s"}, {"tday_info", {}, 0, 0, "2015 decimal year day"}}));
  EXPECT_DOUBLE_EQ(s.u[1 * 2 + 0], 1.0);  // m/s: no scaling
  EXPECT_DOUBLE_EQ(s.time[2], utcSeconds(2015, 2, 1, 6));
}

// Issue 12: a profile time beyond the calendar or implausible is refused
// naming the file and the profile.
TEST(SadcpMatBadInput, TimesBeyondTheCalendarAreRefusedNamingTheProfile) {
  for (double day : {1e300, 1e14, -50000.0 /* 1879 */}) {
    auto f = smallFields();
    f[3].data = {0.0, day, day + 1};  // tday
    SadcpMatOptions o;
    o.year = 2016;
    expectError(writeMat("far.mat", f), o,
                {"far.mat: ", "profile 1 is at ", "not a measurement time (1900 to 2200"});
  }
}

TEST(SadcpMatBadInput, AllMissingVelocitiesAreRefused) {
  auto f = smallFields();
  const double nan = std::nan("");
  f[0].data.assign(6, nan);
  SadcpMatOptions o;
  o.year = 2016;
  expectError(writeMat("nan.mat", f), o,
              {"nan.mat: 'adp.u', 'adp.v': no valid velocity: all 6 values are missing"});
}

TEST(SadcpMat, SyntheticMatdateAndPerProfileDepth) {
  auto f = smallFields();
  f.erase(f.begin() + 3);  // no tday
  f.push_back({"matdate", {719529.0, 719529.5, 736330.25}, 1, 3, ""});  // 736330 = 2016-01-01
  f[2] = {"depth", {20, 30, 21, 31, 22, 32}, 2, 3, ""};
  const SadcpProfiles s = readSadcpMat(writeMat("matdate.mat", f));
  EXPECT_DOUBLE_EQ(s.time[0], 0.0);
  EXPECT_DOUBLE_EQ(s.time[1], 43200.0);
  EXPECT_DOUBLE_EQ(s.time[2], utcSeconds(2016, 1, 1, 6));
  EXPECT_DOUBLE_EQ(s.depth[1 * 2 + 1], 31.0);
  EXPECT_DOUBLE_EQ(s.depth[2 * 2 + 0], 22.0);
}

TEST(SadcpMatBadInput, MissingAndNotMat) {
  expectError(::testing::TempDir() + "no_such.mat", {}, {"no_such.mat", "cannot open"});
  const std::string txt = ::testing::TempDir() + "compasscal_sadcp_text.mat";
  std::ofstream(txt) << "time,lat,lon\n1,2,3\n";
  expectError(txt, {}, {"compasscal_sadcp_text.mat", "cannot open"});
}

TEST(SadcpMatBadInput, TruncatedRealFile) {
  if (!exists(kMat)) GTEST_SKIP() << "real data not found: " << kMat;
  std::ifstream in(kMat, std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // The file holds adp (compressed, bytes 128..77239) then cruise_track.
  for (std::size_t len : {std::size_t{100}, std::size_t{300}, all.size() / 2, std::size_t{77000}}) {
    const std::string path = ::testing::TempDir() + "compasscal_sadcp_trunc" + std::to_string(len) + ".mat";
    std::ofstream(path, std::ios::binary) << all.substr(0, len);
    EXPECT_THROW(readSadcpMat(path), std::runtime_error) << "length " << len;
  }
  // Cut in the trailing cruise_track variable: also an error (matio itself
  // would read such files without complaint, leaving memory uninitialised).
  const std::string tail = ::testing::TempDir() + "compasscal_sadcp_trunc_tail.mat";
  std::ofstream(tail, std::ios::binary) << all.substr(0, all.size() - 10);
  try {
    readSadcpMat(tail);
    ADD_FAILURE() << "no exception for a truncated file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated MAT file"), std::string::npos) << e.what();
  }
}

TEST(SadcpMatBadInput, CorruptCompressedData) {
  // One flipped bit inside adp's zlib stream: matio alone returns garbled
  // numbers without an error; the reader must refuse the file.
  if (!exists(kMat)) GTEST_SKIP() << "real data not found: " << kMat;
  std::ifstream in(kMat, std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (std::size_t pos : {1000u, 20000u, 40000u, 60000u, 77000u}) {
    std::string m = all;
    m[pos] = static_cast<char>(m[pos] ^ 0x10);
    const std::string path = ::testing::TempDir() + "compasscal_sadcp_flip" + std::to_string(pos) + ".mat";
    std::ofstream(path, std::ios::binary) << m;
    expectError(path, {}, {"compasscal_sadcp_flip" + std::to_string(pos), "corrupt MAT file"});
  }
}

TEST(SadcpMatBadInput, MissingStructOrFields) {
  SadcpMatOptions o;
  o.year = 2015;
  expectError(writeMat("other.mat", smallFields(), {}, "sadcp"), o, {"other.mat", "'adp'"});
  auto f = smallFields();
  f.erase(f.begin());  // no u
  expectError(writeMat("nou.mat", f), o, {"nou.mat", "no field 'u'"});
  auto g = smallFields();
  g.erase(g.begin() + 3);  // no tday, no matdate
  expectError(writeMat("notime.mat", g), o, {"notime.mat", "neither 'tday' nor 'matdate'"});
  // tday but no year anywhere
  expectError(writeMat("noyear.mat", smallFields()), {}, {"noyear.mat", "no year"});
}

TEST(SadcpMatBadInput, InconsistentDimensionsAndUnits) {
  SadcpMatOptions o;
  o.year = 2015;
  auto f = smallFields();
  f[1] = {"v", {1, 2, 3, 4}, 2, 2, ""};
  expectError(writeMat("vdims.mat", f), o, {"vdims.mat", "adp.v", "2 x 2"});
  auto g = smallFields();
  g[2] = {"depth", {1, 2, 3}, 3, 1, ""};
  expectError(writeMat("ddims.mat", g), o, {"ddims.mat", "adp.depth", "3 x 1"});
  auto h = smallFields();
  h[3] = {"tday", {1, 2}, 1, 2, ""};
  expectError(writeMat("tdims.mat", h), o, {"tdims.mat", "adp.tday", "one value per profile"});
  expectError(writeMat("units.mat", smallFields(), {{"velocity_units", {}, 0, 0, "knots"}}), o,
              {"units.mat", "velocity_units", "knots"});
  auto k = smallFields();
  k[0] = {"u", {}, 0, 0, "abcdef"};
  expectError(writeMat("charu.mat", k), o, {"charu.mat", "adp.u", "not a numeric array"});
}

// Issue 12: a .mat in m/s without notes.velocity_units was read as cm/s
// (offsets of -125 deg, exit 0): the magnitudes give it away.
TEST(SadcpMatBadInput, MetresPerSecondReadAsCentimetresIsRefused) {
  std::vector<double> u, v, tday;
  for (int k = 0; k < 12; ++k) {
    tday.push_back(0.01 * k);
    for (int c = 0; c < 2; ++c) {
      u.push_back(0.2 + 0.01 * k);  // m/s, as a current is
      v.push_back(-0.1);
    }
  }
  std::vector<Field> f = {{"u", u, 2, 12, ""}, {"v", v, 2, 12, ""}, {"depth", {20, 30}, 2, 1, ""},
                          {"tday", tday, 1, 12, ""}};
  SadcpMatOptions o;
  o.year = 2015;
  expectError(writeMat("ms.mat", f), o,
              {"ms.mat", "'adp.u', 'adp.v' in cm/s (no notes.velocity_units)", "m/s read as cm/s?"});
  const SadcpProfiles s = readSadcpMat(writeMat("ms_noted.mat", f, {{"velocity_units", {}, 0, 0, "m/s"}}), o);
  EXPECT_DOUBLE_EQ(s.u[0], 0.2);
  for (double& x : f[0].data) x *= 1e4;  // cm/s labelled m/s
  for (double& x : f[1].data) x *= 1e4;
  expectError(writeMat("cm_as_m.mat", f, {{"velocity_units", {}, 0, 0, "m/s"}}), o,
              {"cm_as_m.mat", "cm/s labelled as m/s?"});
}


// The bytes of a file, and the same written back.
std::string fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
std::string writeBytes(const std::string& name, const std::string& bytes) {
  const std::string path = ::testing::TempDir() + "compasscal_sadcp_" + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// A file without a Level 5 header is refused before matio, which took the
// fuzzer's 152-byte file for MAT v4 and allocated the 2 GB its 20-byte
// header said (a wrong file given as the SADCP, e.g. a PD0 file, the same).
TEST(SadcpMatBadInput, NoLevel5HeaderIsRefusedBeforeMatio) {
  std::string v4(152, '\0');
  for (std::size_t k = 7; k < 100; ++k) v4[k] = 'y';
  v4[151] = '\x9f';
  expectError(writeBytes("v4.mat", v4), {}, {"compasscal_sadcp_v4.mat", "no Level 5 header", "MAT v4"});
  std::string bad = fileBytes(writeMat("version.mat", smallFields()));
  bad[124] = '\x07';  // version 0x0107
  expectError(writeBytes("version7.mat", bad), {}, {"unknown MAT version 0x0107"});
}

// An uncompressed v5 file whose array dimensions disagree with its data
// (here the 2 x 3 field u made 2 x 4000, and 2 x 2^31 - 1) is refused naming
// the variable and the field, before matio allocates what the dimensions
// say (7.5 GB from a 47 kB file under the fuzzer).
TEST(SadcpMatBadInput, DimensionsThatDisagreeWithTheDataAreRefused) {
  SadcpMatOptions o;
  o.year = 2015;
  const std::string good = fileBytes(writeMat("dims.mat", smallFields()));
  // the first 2 x 3 dimensions sub-element (miINT32, 8 bytes: 2, 3) is u's
  const std::string dims("\x05\0\0\0\x08\0\0\0\x02\0\0\0\x03\0\0\0", 16);
  const std::size_t at = good.find(dims);
  ASSERT_NE(at, std::string::npos);
  std::string more = good;
  more[at + 12] = '\xa0';  // 4000 = 0x0FA0
  more[at + 13] = '\x0f';
  expectError(writeBytes("dims4000.mat", more), o,
              {"compasscal_sadcp_dims4000.mat", "malformed MAT file", "variable 'adp'", "field 'u'",
               "its real part holds 48 bytes, its 8000 values of data type 9 need 64000"});
  std::string huge = good;
  for (int k = 0; k < 3; ++k) huge[at + 12 + k] = '\xff';
  huge[at + 15] = '\x7f';
  expectError(writeBytes("dimshuge.mat", huge), o, {"field 'u'", "give more than 2^28 values"});
  std::string negative = good;
  negative[at + 15] = '\xff';
  expectError(writeBytes("dimsneg.mat", negative), o, {"field 'u'", "a negative dimension"});
}

}  // namespace
}  // namespace compasscal
