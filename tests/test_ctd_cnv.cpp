// Sea-Bird .cnv reader: real WS1501/AB1502 files (values read by hand from
// their headers and data lines) and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>

#include "compasscal/core/conventions.h"
#include "compasscal/io/ctd_cnv.h"

namespace compasscal {
namespace {

const std::string kData = COMPASSCAL_SOURCE_DIR "/../shared/data/ladcp/";

bool exists(const std::string& p) { return static_cast<bool>(std::ifstream(p)); }

// Write text to a file in the test temp dir and return its path.
std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "compasscal_cnv_" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// Expect readCtdCnv(path) to throw a runtime_error whose message contains
// every one of the given fragments.
void expectError(const std::string& path, std::initializer_list<std::string> fragments) {
  try {
    readCtdCnv(path);
    ADD_FAILURE() << "no exception for " << path;
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "message: " << msg;
  }
}

const char* kMiniHeader =
    "* Sea-Bird SBE 9 Data File:\r\n"
    "* NMEA Latitude = 26 59.67 N\r\n"
    "* NMEA Longitude = 079 36.96 W\r\n"
    "* NMEA UTC (Time) = Jan 13 2015  06:07:54\r\n"
    "* System UTC = Jan 13 2015 06:07:55\r\n"
    "# nquan = 3\r\n"
    "# name 0 = timeS: Time, Elapsed [seconds]\r\n"
    "# name 1 = prDM: Pressure, Digiquartz [db]\r\n"
    "# name 2 = t090C: Temperature [ITS-90, deg C]\r\n"
    "# interval = seconds: 0.5\r\n"
    "# start_time = Jan 13 2015 06:07:54 [NMEA time, header]\r\n"
    "# bad_flag = -9.990e-29\r\n"
    "*END*\r\n";

TEST(CtdCnv, RealTimeSeriesHeaderAndData) {
  const std::string path = kData + "WS1501_time_004.cnv";
  if (!exists(path)) GTEST_SKIP() << "real data not found: " << path;
  const CtdCast c = readCtdCnv(path);
  // "# nvalues = 2026", "# nquan = 21"
  EXPECT_EQ(c.scans(), 2026u);
  ASSERT_EQ(c.column_names.size(), 21u);
  EXPECT_EQ(c.column_names[0], "timeS");
  EXPECT_EQ(c.column_names[1], "prDM");
  EXPECT_EQ(c.column_names[20], "flag");
  EXPECT_EQ(c.column_descriptions[1], "Pressure, Digiquartz [db]");
  EXPECT_EQ(c.pressure_column, "prDM");
  // "* NMEA Latitude = 26 59.67 N", "* NMEA Longitude = 079 36.96 W"
  EXPECT_NEAR(c.lat, 26.0 + 59.67 / 60.0, 1e-12);
  EXPECT_NEAR(c.lon, -(79.0 + 36.96 / 60.0), 1e-12);
  // "# start_time = Jan 13 2015 06:07:54 [NMEA time, header]"
  EXPECT_DOUBLE_EQ(c.start_time, utcSeconds(2015, 1, 13, 6, 7, 54));
  EXPECT_EQ(c.start_time_source, "start_time");
  EXPECT_DOUBLE_EQ(c.system_utc, utcSeconds(2015, 1, 13, 6, 7, 55));
  EXPECT_DOUBLE_EQ(c.nmea_utc, utcSeconds(2015, 1, 13, 6, 7, 54));
  EXPECT_DOUBLE_EQ(c.interval_s, 1.0);
  EXPECT_EQ(c.interval_unit, "seconds");
  EXPECT_DOUBLE_EQ(c.bad_flag, -9.990e-29);
  // First data line "68.354 3.902 26.0758 ...", last "2093.292 5.136 ...".
  EXPECT_DOUBLE_EQ(c.elapsed_s.front(), 68.354);
  EXPECT_DOUBLE_EQ(c.pressure_dbar.front(), 3.902);
  EXPECT_DOUBLE_EQ(c.elapsed_s.back(), 2093.292);
  EXPECT_DOUBLE_EQ(c.pressure_dbar.back(), 5.136);
  EXPECT_DOUBLE_EQ(c.column("t090C").front(), 26.0758);
  EXPECT_DOUBLE_EQ(c.column("sal11").back(), 36.2787);
  EXPECT_DOUBLE_EQ(c.time.front(), utcSeconds(2015, 1, 13, 6, 7, 54) + 68.354);
  EXPECT_EQ(isoTime(c.time.back()), "2015-01-13T06:42:47Z");
  // "# span 1 = 3.792, 639.953": the pressure range of the file.
  EXPECT_DOUBLE_EQ(*std::min_element(c.pressure_dbar.begin(), c.pressure_dbar.end()), 3.792);
  EXPECT_DOUBLE_EQ(*std::max_element(c.pressure_dbar.begin(), c.pressure_dbar.end()), 639.953);
  EXPECT_TRUE(c.depth_m.empty());
  EXPECT_TRUE(c.scan_lat.empty());
  EXPECT_THROW(c.column("nosuch"), std::out_of_range);
}

TEST(CtdCnv, ChosenTimeReference) {
  const std::string path = kData + "WS1501_time_004.cnv";
  if (!exists(path)) GTEST_SKIP() << "real data not found: " << path;
  const CtdCast c = readCtdCnv(path, CnvTimeReference::kSystemUtc);
  EXPECT_EQ(c.start_time_source, "System UTC");
  EXPECT_DOUBLE_EQ(c.time.front(), utcSeconds(2015, 1, 13, 6, 7, 55) + 68.354);
}

TEST(CtdCnv, RealBinnedProfile) {
  const std::string path = kData + "WS1501_profile_004.cnv";
  if (!exists(path)) GTEST_SKIP() << "real data not found: " << path;
  const CtdCast c = readCtdCnv(path);
  EXPECT_EQ(c.scans(), 637u);  // "# nvalues = 637"
  EXPECT_EQ(c.column_names.size(), 23u);
  EXPECT_EQ(c.interval_unit, "decibars");
  EXPECT_TRUE(std::isnan(c.interval_s));
  ASSERT_EQ(c.depth_m.size(), 637u);
  // First line "62.749 4.000 ... 94.20 3.974 ...", last "876.310 640.000 ... 634.811".
  EXPECT_DOUBLE_EQ(c.pressure_dbar.front(), 4.0);
  EXPECT_DOUBLE_EQ(c.depth_m.front(), 3.974);
  EXPECT_DOUBLE_EQ(c.column("altM").front(), 94.20);
  EXPECT_DOUBLE_EQ(c.pressure_dbar.back(), 640.0);
  EXPECT_DOUBLE_EQ(c.depth_m.back(), 634.811);
  EXPECT_DOUBLE_EQ(c.elapsed_s.back(), 876.310);
}

TEST(CtdCnv, RealBadFlagsBecomeNaN) {
  const std::string path = kData + "AB1502_time_053.cnv";
  if (!exists(path)) GTEST_SKIP() << "real data not found: " << path;
  const CtdCast c = readCtdCnv(path);
  EXPECT_EQ(c.scans(), 1291u);  // "# nvalues = 1291"
  // "* NMEA Latitude = 26 02.91 N", "* NMEA Longitude = 079 13.99 W"
  EXPECT_NEAR(c.lat, 26.0 + 2.91 / 60.0, 1e-12);
  EXPECT_NEAR(c.lon, -(79.0 + 13.99 / 60.0), 1e-12);
  EXPECT_DOUBLE_EQ(c.start_time, utcSeconds(2015, 2, 26, 15, 15, 7));
  // Data line 1287: "1454.646 0.416 -9.990e-29 ... 2.5458 2.8328 -9.990e-29 ..."
  const std::size_t i = 1286;
  EXPECT_DOUBLE_EQ(c.elapsed_s[i], 1454.646);
  EXPECT_DOUBLE_EQ(c.pressure_dbar[i], 0.416);
  EXPECT_TRUE(std::isnan(c.column("t090C")[i]));
  EXPECT_TRUE(std::isnan(c.column("sal00")[i]));
  EXPECT_DOUBLE_EQ(c.column("sbeox0V")[i], 2.5458);
  EXPECT_DOUBLE_EQ(c.column("flag")[i], 0.0);
  // Data line 1291 (last): only sbeox1V (col 7) and two oxygen columns are bad.
  EXPECT_TRUE(std::isnan(c.column("sbeox1V")[1290]));
  EXPECT_DOUBLE_EQ(c.column("t090C")[1290], 25.1853);
  // Count of NaN temperatures = data lines with the flag in t090C: 1287, 1288.
  const auto t = c.column("t090C");
  EXPECT_EQ(std::count_if(t.begin(), t.end(), [](double x) { return std::isnan(x); }), 2);
}

TEST(CtdCnv, SyntheticFileWithLatLonAndTimeJColumns) {
  std::string text =
      "* System UTC = Dec 31 2015 23:59:58\n"
      "# nquan = 5\n"
      "# name 0 = timeJ: Julian Days\n"
      "# name 1 = prdM: Pressure, Strain Gauge [db]\n"
      "# name 2 = latitude: Latitude [deg]\n"
      "# name 3 = longitude: Longitude [deg]\n"
      "# name 4 = depSM: Depth [salt water, m]\n"
      "# bad_flag = -9.990e-29\n"
      "*END*\n"
      "365.9999884 1.000 26.5 -79.25 0.990\n"
      "\n"
      "1.0000116 2.000 -9.990e-29 -79.26 1.980\n";
  const CtdCast c = readCtdCnv(writeTemp("timej.cnv", text));
  ASSERT_EQ(c.scans(), 2u);
  EXPECT_EQ(c.pressure_column, "prdM");
  EXPECT_EQ(c.start_time_source, "System UTC");
  // timeJ 365.9999884 of 2015 = Dec 31 23:59:59.0 (1-based day: (365 - 1 + 0.9999884) days);
  // 1.0000116 after the turn of the year = 2016-01-01 00:00:01.0.
  EXPECT_NEAR(c.time[0], utcSeconds(2015, 1, 1) + (364.9999884) * 86400.0, 1e-6);
  EXPECT_NEAR(c.time[0], utcSeconds(2015, 12, 31, 23, 59, 59), 0.01);
  EXPECT_NEAR(c.time[1], utcSeconds(2016, 1, 1, 0, 0, 1), 0.01);
  EXPECT_TRUE(std::isnan(c.lat));
  ASSERT_EQ(c.scan_lat.size(), 2u);
  EXPECT_DOUBLE_EQ(c.scan_lat[0], 26.5);
  EXPECT_TRUE(std::isnan(c.scan_lat[1]));
  EXPECT_DOUBLE_EQ(c.scan_lon[1], -79.26);
  EXPECT_DOUBLE_EQ(c.depth_m[1], 1.980);
}

TEST(CtdCnv, SyntheticTimeQ) {
  std::string text =
      "# name 0 = timeQ: Time, Elapsed [seconds since Jan 1, 2000]\n"
      "# name 1 = prSM: Pressure, Strain Gauge [db]\n"
      "*END*\n"
      "474444474.5 3.0\n";
  const CtdCast c = readCtdCnv(writeTemp("timeq.cnv", text));
  // 2000-01-01 is 946684800 s after 1970; + 474444474.5 s = 2015-01-13T06:07:54.5Z
  EXPECT_DOUBLE_EQ(c.time[0], utcSeconds(2015, 1, 13, 6, 7, 54.5));
  EXPECT_TRUE(std::isnan(c.start_time));
}

TEST(CtdCnv, MiniFileAndInterval) {
  const CtdCast c = readCtdCnv(writeTemp("mini.cnv", std::string(kMiniHeader) +
                                                         "  0.000  1.5  20.0\r\n  0.500  1.6  20.1\r\n"));
  EXPECT_EQ(c.scans(), 2u);
  EXPECT_DOUBLE_EQ(c.interval_s, 0.5);
  EXPECT_DOUBLE_EQ(c.time[1], utcSeconds(2015, 1, 13, 6, 7, 54.5));
}

TEST(CtdCnv, HeaderParsers) {
  EXPECT_DOUBLE_EQ(parseNmeaPosition("26 59.67 N"), 26.9945);
  EXPECT_DOUBLE_EQ(parseNmeaPosition("079 36.96 W"), -79.616);
  EXPECT_DOUBLE_EQ(parseNmeaPosition("33 30.00 S"), -33.5);
  EXPECT_DOUBLE_EQ(parseNmeaPosition("010 06.00E"), 10.1);
  EXPECT_THROW(parseNmeaPosition("26 61.00 N"), std::invalid_argument);
  EXPECT_THROW(parseNmeaPosition("95 00.00 N"), std::invalid_argument);
  EXPECT_THROW(parseNmeaPosition("26 59.67"), std::invalid_argument);
  EXPECT_THROW(parseNmeaPosition("26.5 10 N"), std::invalid_argument);
  EXPECT_DOUBLE_EQ(parseSeabirdTime("Jan 13 2015  06:07:54"), utcSeconds(2015, 1, 13, 6, 7, 54));
  EXPECT_DOUBLE_EQ(parseSeabirdTime("Feb 26 2015 15:15:07 [NMEA time, header]"),
                   utcSeconds(2015, 2, 26, 15, 15, 7));
  EXPECT_THROW(parseSeabirdTime("Foo 13 2015 06:07:54"), std::invalid_argument);
  EXPECT_THROW(parseSeabirdTime("Jan 13 2015 25:07:54"), std::invalid_argument);
  EXPECT_THROW(parseSeabirdTime("Jan 13 2015"), std::invalid_argument);
}

TEST(CtdCnvBadInput, MissingFile) {
  expectError(::testing::TempDir() + "no_such_file.cnv", {"no_such_file.cnv", "cannot open"});
}

TEST(CtdCnvBadInput, TruncatedHeader) {
  std::string h = kMiniHeader;
  h = h.substr(0, h.find("# interval"));  // cut before *END*
  expectError(writeTemp("trunc.cnv", h), {"trunc.cnv", "*END*", "truncated"});
}

TEST(CtdCnvBadInput, RealFileTruncatedInHeader) {
  const std::string path = kData + "WS1501_time_004.cnv";
  if (!exists(path)) GTEST_SKIP() << "real data not found: " << path;
  std::ifstream in(path, std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  expectError(writeTemp("real_trunc.cnv", all.substr(0, 5000)), {"real_trunc.cnv", "*END*"});
}

TEST(CtdCnvBadInput, GarbageDataLineNamesLine) {
  // Header is 13 lines; the garbage is on file line 15.
  expectError(writeTemp("garbage.cnv", std::string(kMiniHeader) + "0.0 1.5 20.0\n0.5 1.x 20.1\n"),
              {"garbage.cnv:15:", "prDM", "not a number", "1.x"});
}

TEST(CtdCnvBadInput, ShortDataLineNamesLine) {
  expectError(writeTemp("short.cnv", std::string(kMiniHeader) + "0.0 1.5 20.0\n0.5 1.6\n"),
              {"short.cnv:15:", "2 values", "3"});
  expectError(writeTemp("long.cnv", std::string(kMiniHeader) + "0.0 1.5 20.0 7\n"),
              {"long.cnv:14:", "more than"});
}

TEST(CtdCnvBadInput, RealFileTruncatedAtALineEnd) {
  const std::string path = kData + "WS1501_time_004.cnv";
  if (!exists(path)) GTEST_SKIP() << "real data not found: " << path;
  std::ifstream in(path, std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Drop the last 3 lines (each ends in CRLF).
  std::size_t cut = all.size();
  for (int k = 0; k < 4; ++k) cut = all.rfind('\n', cut - 1);
  expectError(writeTemp("real_cut.cnv", all.substr(0, cut + 1)),
              {"real_cut.cnv", "2023 data lines", "nvalues = 2026", "truncated"});
  // Cut 40 bytes into the next line (file line 2353): the short line is named.
  expectError(writeTemp("real_mid.cnv", all.substr(0, cut + 40)), {"real_mid.cnv:2353:", "4 values"});
}

TEST(CtdCnvBadInput, NonFiniteValue) {
  expectError(writeTemp("inf.cnv", std::string(kMiniHeader) + "0.0 inf 20.0\n"), {"inf.cnv:14:", "'inf'"});
  expectError(writeTemp("nan.cnv", std::string(kMiniHeader) + "0.0 1.0 nan\n"), {"nan.cnv:14:", "t090C"});
}

TEST(CtdCnvBadInput, NoPressureColumn) {
  std::string h = kMiniHeader;
  h.replace(h.find("prDM"), 4, "xxxx");
  expectError(writeTemp("nopr.cnv", h + "0 1 2\n"), {"nopr.cnv", "no pressure column"});
}

TEST(CtdCnvBadInput, NquanMismatchAndOrder) {
  std::string h = kMiniHeader;
  h.replace(h.find("nquan = 3"), 9, "nquan = 4");
  expectError(writeTemp("nquan.cnv", h + "0 1 2\n"), {"nquan.cnv", "nquan = 4", "3 '# name'"});
  std::string h2 = kMiniHeader;
  h2.replace(h2.find("# name 2"), 8, "# name 5");
  expectError(writeTemp("order.cnv", h2 + "0 1 2\n"), {"order.cnv:9:", "out of order"});
}

TEST(CtdCnvBadInput, BadHeaderValues) {
  std::string h = kMiniHeader;
  h.replace(h.find("26 59.67 N"), 10, "26 xx.67 N");
  expectError(writeTemp("badlat.cnv", h + "0 1 2\n"), {"badlat.cnv:2:", "26 xx.67 N"});
  std::string h2 = kMiniHeader;
  h2.replace(h2.find("Jan 13 2015 06:07:55"), 20, "Jan 13 2015 06:07");
  expectError(writeTemp("badtime.cnv", h2 + "0 1 2\n"), {"badtime.cnv:5:", "Sea-Bird time"});
}

TEST(CtdCnvBadInput, NoDataAndBinary) {
  expectError(writeTemp("nodata.cnv", kMiniHeader), {"nodata.cnv", "no data lines"});
  expectError(writeTemp("binary.cnv", std::string("\x7f\x45\x4c\x46\x02\x01\x01\0\0\0", 10)),
              {"binary.cnv:1:", "header line"});
  expectError(writeTemp("empty.cnv", ""), {"empty.cnv", "*END*"});
}

TEST(CtdCnvBadInput, RequestedReferenceMissing) {
  std::string h = kMiniHeader;
  h.erase(h.find("* System UTC"), std::string("* System UTC = Jan 13 2015 06:07:55\r\n").size());
  const std::string path = writeTemp("nosys.cnv", h + "0 1 2\n");
  EXPECT_NO_THROW(readCtdCnv(path));
  try {
    readCtdCnv(path, CnvTimeReference::kSystemUtc);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("System UTC"), std::string::npos);
  }
}

// Issue 12: pressure x 1000 (87 km deep casts) was accepted.
TEST(CtdCnv, PressureDeeperThanAnyOceanIsRefusedNamingTheLine) {
  const std::string text = std::string(kMiniHeader) +
                           "0.000 1.000 20.0\r\n"
                           "0.500 87000.000 20.0\r\n";
  expectError(writeTemp("kpa.cnv", text),
              {"compasscal_cnv_kpa.cnv:15:", "pressure 87000 dbar (prDM)", "deeper than any ocean"});
}

// Issue 12: a binary file given as the .cnv copied raw bytes into messages
// (and from there into summary.json).
TEST(CtdCnv, BinaryFileGivesAPrintableMessage) {
  std::string bytes = "\x7f\x7f\x0a\x02\xff\xfe\xc3\x28garbage";
  bytes += std::string("\x80\x81\n", 3);
  const std::string path = writeTemp("binary.cnv", bytes);
  try {
    readCtdCnv(path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path + ":1: header line does not start with '*' or '#'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("\\x7f\\x7f"), std::string::npos) << msg;
    for (char c : msg) EXPECT_TRUE(static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f) << msg;
  }
}

TEST(CtdCnv, RealPd0FileGivenAsCnvIsRefusedPrintably) {
  const std::string path = kData + "WS1501_004_01m.000";
  if (!exists(path)) GTEST_SKIP() << "real data not found: " << path;
  try {
    readCtdCnv(path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path + ":1: "), std::string::npos) << msg;
    for (char c : msg) EXPECT_TRUE(static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f) << msg;
  }
}

// Issue 12: the pressure-binned profile .cnv given instead of the time
// series gave "covers 0%".
TEST(CtdCnv, ProfileInsteadOfTimeSeriesIsNamed) {
  const std::string path = kData + "WS1501_profile_004.cnv";
  if (!exists(path)) GTEST_SKIP() << "real data not found: " << path;
  const CtdCast c = readCtdCnv(path);
  try {
    requireCtdTimeSeries(c);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path + ": a profile binned by decibars"), std::string::npos) << msg;
    EXPECT_NE(msg.find("not the CTD time series"), std::string::npos) << msg;
  }
  EXPECT_NO_THROW(requireCtdTimeSeries(readCtdCnv(kData + "WS1501_time_004.cnv")));
  // scans out of time order
  const std::string text = std::string(kMiniHeader) + "0.500 1.000 20.0\r\n0.000 2.000 20.0\r\n";
  try {
    requireCtdTimeSeries(readCtdCnv(writeTemp("order.cnv", text)));
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("scan 1 ("), std::string::npos) << e.what();
  }
}

// Issue 12 (found by fuzz_cnv's reach into isoTime): a scan time beyond the
// calendar or implausible is refused naming the file and the scan.
TEST(CtdCnv, TimesBeyondTheCalendarAreRefusedNamingTheScan) {
  const std::string head =
      "# name 0 = timeQ: Time, Elapsed [seconds since Jan 1, 2000]\n"
      "# name 1 = prSM: Pressure, Strain Gauge [db]\n*END*\n474444474.5 3.0\n";
  for (const char* t : {"1e300", "-1e300", "1e13", "-4e9"}) {
    const std::string path = writeTemp("far.cnv", head + t + " 3.5\n");
    try {
      requireCtdTimeSeries(readCtdCnv(path));
      ADD_FAILURE() << "no error for " << t;
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path + ": scan 1 is at "), std::string::npos) << msg;
      EXPECT_NE(msg.find("not a measurement time (1900 to 2200"), std::string::npos) << msg;
    }
  }
}

// Issue 12: a scan without a time reached the alignment, whose message named
// an internal function ("ctdDescentRate: time[0] is not finite") and no file.
TEST(CtdCnv, ScanWithoutATimeIsRefusedNamingTheFileAndScan) {
  const std::string path =
      writeTemp("notime.cnv", std::string(kMiniHeader) + "-9.990e-29 1.5 20.0\r\n0.5 1.6 20.1\r\n");
  try {
    requireCtdTimeSeries(readCtdCnv(path));
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": scan 0 has no time");
  }
}

TEST(CtdCnv, ReadsFromAStreamAsFromTheFile) {
  const std::string text = std::string(kMiniHeader) + "0.000 1.000 20.0\r\n0.500 2.000 20.5\r\n";
  std::istringstream in(text);
  const CtdCast a = readCtdCnv(in, "memory.cnv");
  const CtdCast b = readCtdCnv(writeTemp("stream.cnv", text));
  ASSERT_EQ(a.scans(), 2u);
  EXPECT_EQ(a.source, "memory.cnv");
  EXPECT_EQ(a.values, b.values);
  EXPECT_EQ(a.time, b.time);
}

}  // namespace
}  // namespace compasscal
