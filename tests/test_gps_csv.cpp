// GPS CSV reader.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

#include "compasscal/core/conventions.h"
#include "compasscal/io/gps_csv.h"

namespace compasscal {
namespace {

std::string writeCsv(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "compasscal_gps_" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

void expectError(const std::string& path, std::initializer_list<std::string> fragments) {
  try {
    readGpsCsv(path);
    ADD_FAILURE() << "no exception for " << path;
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "message: " << msg;
  }
}

TEST(GpsCsv, IsoAndEpochTimes) {
  const std::string path = writeCsv("ok.csv",
                                    "time,lat,lon\n"
                                    "2015-01-13T06:07:54Z,26.9945,-79.616\n"
                                    "# a comment\n"
                                    "\n"
                                    "1421129334.5, 26.9950 , -79.6155\n"
                                    "2015-01-13 06:10:00,27.0,280.5\n");
  const Navigation nav = readGpsCsv(path);
  EXPECT_EQ(nav.source, path);
  ASSERT_EQ(nav.fixes.size(), 3u);
  // 2015-01-13T06:07:54Z = 16448 days * 86400 + 22074 s = 1421129274 s
  EXPECT_DOUBLE_EQ(nav.fixes[0].time, 1421129274.0);
  EXPECT_DOUBLE_EQ(nav.fixes[0].time, utcSeconds(2015, 1, 13, 6, 7, 54));
  EXPECT_DOUBLE_EQ(nav.fixes[0].lat, 26.9945);
  EXPECT_DOUBLE_EQ(nav.fixes[0].lon, -79.616);
  EXPECT_DOUBLE_EQ(nav.fixes[1].time, 1421129334.5);
  EXPECT_DOUBLE_EQ(nav.fixes[1].lat, 26.995);
  EXPECT_DOUBLE_EQ(nav.fixes[2].time, utcSeconds(2015, 1, 13, 6, 10, 0));
  EXPECT_DOUBLE_EQ(nav.fixes[2].lon, 280.5 - 360.0);  // east longitude mapped to [-180, 180)
  // It interpolates like any Navigation: half-way between fixes 0 and 1.
  double la, lo;
  ASSERT_TRUE(nav.positionAt(1421129304.25, 120.0, &la, &lo));
  EXPECT_NEAR(la, 0.5 * (26.9945 + 26.995), 1e-12);
  EXPECT_NEAR(lo, 0.5 * (-79.616 - 79.6155), 1e-12);
}

TEST(GpsCsv, ColumnOrderExtraColumnsCrlfBomAndSorting) {
  const Navigation nav = readGpsCsv(writeCsv("order.csv",
                                             "\xEF\xBB\xBFLongitude,quality,Time,Latitude\r\n"
                                             "-79.5,1,100.0,26.0\r\n"
                                             "-79.4,1,50.0,26.5\r\n"
                                             "-79.3,2,2015-01-13T00:00:00.25Z,27.0\r\n"));
  ASSERT_EQ(nav.fixes.size(), 3u);
  EXPECT_DOUBLE_EQ(nav.fixes[0].time, 50.0);  // sorted
  EXPECT_DOUBLE_EQ(nav.fixes[0].lon, -79.4);
  EXPECT_DOUBLE_EQ(nav.fixes[1].lat, 26.0);
  EXPECT_DOUBLE_EQ(nav.fixes[2].time, utcSeconds(2015, 1, 13, 0, 0, 0.25));
}

TEST(GpsCsvBadInput, MissingFileAndEmpty) {
  expectError(::testing::TempDir() + "no_such.csv", {"no_such.csv", "cannot open"});
  expectError(writeCsv("empty.csv", ""), {"empty.csv", "no 'time,lat,lon' header"});
  expectError(writeCsv("headeronly.csv", "time,lat,lon\n"), {"headeronly.csv", "no fixes"});
}

TEST(GpsCsvBadInput, BadHeader) {
  expectError(writeCsv("hdr.csv", "t,lat,lon\n1,2,3\n"), {"hdr.csv:1:", "time, lat and lon"});
  expectError(writeCsv("hdr2.csv", "1421129274,26.9,-79.6\n"), {"hdr2.csv:1:", "header"});
}

// Bytes that are not printable ASCII (a binary file given as the GPS, or
// a stray byte in a time, as the fuzzer's "2015\xd501-13 ...") are quoted
// as \xNN and long fields cut, so no raw byte reaches the outputs or a
// terminal.
TEST(GpsCsvBadInput, UnprintableBytesAreQuotedPrintable) {
  const std::string head = "time,lat,lon\n0,1,2\n";
  expectError(writeCsv("u1.csv", head + "2015\xd5" "01-13 06:08:54Z,1,2\n"),
              {"u1.csv:3:", "time '2015\\xd501-13 06:08:54Z' is neither"});
  expectError(writeCsv("u2.csv", head + "10," + std::string(500, '7') + "x,2\n"),
              {"u2.csv:3:", "latitude '" + std::string(40, '7') + "...' is not a number"});
  expectError(writeCsv("u3.csv", std::string("\x01\x02time,lat\n")), {"u3.csv:1:", "header '\\x01\\x02time,lat'"});
}

TEST(GpsCsvBadInput, GarbageLinesNameTheLine) {
  const std::string head = "time,lat,lon\n0,1,2\n";
  expectError(writeCsv("g1.csv", head + "10,abc,2\n"), {"g1.csv:3:", "latitude 'abc'"});
  expectError(writeCsv("g2.csv", head + "10,1\n"), {"g2.csv:3:", "2 comma-separated fields, but the header has 3"});
  expectError(writeCsv("g3.csv", head + "yesterday,1,2\n"), {"g3.csv:3:", "time 'yesterday'"});
  expectError(writeCsv("g4.csv", head + "2015-13-01T00:00:00Z,1,2\n"), {"g4.csv:3:", "2015-13-01"});
  expectError(writeCsv("g5.csv", head + "2015-01-13T06:07:54+02:00,1,2\n"), {"g5.csv:3:", "time-zone"});
  expectError(writeCsv("g6.csv", head + "10,91.0,2\n"), {"g6.csv:3:", "[-90, 90]"});
  expectError(writeCsv("g7.csv", head + "10,1,360\n"), {"g7.csv:3:", "longitude '360'"});
  expectError(writeCsv("g8.csv", head + "10,nan,2\n"), {"g8.csv:3:", "latitude 'nan'"});
  expectError(writeCsv("g9.csv", head + "inf,1,2\n"), {"g9.csv:3:", "not finite"});
  expectError(writeCsv("g10.csv", head + "10,,2\n"), {"g10.csv:3:", "latitude ''"});
  expectError(writeCsv("g11.csv", head + "10 ,1.5x,2\n"), {"g11.csv:3:", "1.5x"});
  // issue 12: a time beyond the calendar, or not a measurement time
  expectError(writeCsv("g12.csv", head + "1e300,1,2\n"),
              {"g12.csv:3:", "time '1e300' is at (1e+300 s since 1970: not a time in the years "
                             "0000-9999), not a measurement time (1900 to 2200"});
  expectError(writeCsv("g13.csv", head + "-3e9,1,2\n"),
              {"g13.csv:3:", "time '-3e9' is at 1874-12-07T18:40:00Z, not a measurement time"});
  expectError(writeCsv("g14.csv", head + "2201-01-01T00:00:00Z,1,2\n"),
              {"g14.csv:3:", "is at 2201-01-01T00:00:00Z, not a measurement time"});
}

// A European locale's export: decimal commas in a comma-separated file
// ("38,5,-28,6" read as lat 38, lon 5 until hunt 2); a row of more or of
// fewer fields than the header is refused naming the line and both counts.
TEST(GpsCsvBadInput, RowsOfAnotherFieldCountThanTheHeaderAreRefused) {
  expectError(writeCsv("comma.csv", "time,lat,lon\n1997-10-19T23:49:59Z,38,5,-28,6\n"),
              {"comma.csv:2:", "5 comma-separated fields, but the header has 3 (decimal commas?)"});
  expectError(writeCsv("extra.csv", "time,lat,lon,quality\n10,1,2,1\n11,1,2\n"),
              {"extra.csv:3:", "3 comma-separated fields, but the header has 4"});
  expectError(writeCsv("more.csv", "time,lat,lon\n10,1,2\n11,1,2,7\n"),
              {"more.csv:3:", "4 comma-separated fields, but the header has 3"});
  // a trailing comma (an empty last field, as spreadsheets export) shifts nothing
  const Navigation nav = readGpsCsv(writeCsv("trailing.csv", "time,lat,lon\n2001-01-01T00:00:00Z,1,2,\n"
                                                                "2001-01-01T00:01:00Z,1.5,2.5,\n"));
  ASSERT_EQ(nav.fixes.size(), 2u);
  EXPECT_DOUBLE_EQ(nav.fixes[1].lat, 1.5);
  EXPECT_DOUBLE_EQ(nav.fixes[1].lon, 2.5);
}

}  // namespace
}  // namespace compasscal
