// The netCDF header check (io/netcdf_header_check.h, docs/design.md §13):
// classic headers built here byte by byte from the format specification,
// valid ones opened by netCDF-C itself (the independent reader) and each
// absurd field refused with a message naming the file and the field; real
// and our writers' files still read.
#include <gtest/gtest.h>
#include <netcdf.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <netcdf>
#include <fstream>
#include <functional>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "compasscal/io/codas_netcdf.h"
#include "compasscal/io/ladcp_netcdf.h"
#include "compasscal/io/netcdf_header_check.h"
#include "compasscal/io/netcdf_lock.h"
#include "compasscal/io/netcdf_output.h"
#include "compasscal/simulate/simulator.h"
#include "fixtures.h"

using namespace compasscal;

namespace {

/// The fields of a small classic file: one dimension 'time', a global text
/// attribute 'title', and one double variable 'time'(time) with a text
/// attribute 'units' and the values 1, 2, 3.  Each field can be set to an
/// absurd value; negative "override" fields mean "the true value".
struct ClassicSpec {
  int version = 1;              ///< 1, 2 or 5
  bool record = false;          ///< 'time' unlimited, the values as 3 records
  long long numrecs = -1;       ///< record count (default 3 when record, else 0)
  long long dim_count = -1;     ///< dimension list count (default 1)
  long long dim_length = -1;    ///< length of 'time' (default 3; 0 when record)
  long long dim_name_length = -1;
  std::string var_name = "time";
  long long units_count = -1;   ///< value count of time:units
  long long dim_id = 0;         ///< the variable's dimension id
  unsigned var_type = 6;        ///< NC_DOUBLE
  long long vsize = -1;         ///< default 24 (8 when record)
  long long begin = -1;         ///< default: right after the header
  std::size_t title_bytes = 3;  ///< length of the global attribute
};

class Bytes {
 public:
  explicit Bytes(int version) : version_(version) {}
  void be(std::uint64_t v, int n) {
    for (int i = n - 1; i >= 0; --i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void count(std::uint64_t v) { be(v, version_ == 5 ? 8 : 4); }
  void text(const std::string& s) {
    b.insert(b.end(), s.begin(), s.end());
    while (b.size() % 4) b.push_back(0);
  }
  void name(const std::string& s, long long length = -1) {
    count(length < 0 ? s.size() : static_cast<std::uint64_t>(length));
    text(s);
  }
  void textAttribute(const std::string& n, const std::string& value, long long count_ = -1) {
    name(n);
    be(2, 4);  // NC_CHAR
    count(count_ < 0 ? value.size() : static_cast<std::uint64_t>(count_));
    text(value);
  }
  std::vector<std::uint8_t> b;

 private:
  int version_;
};

std::vector<std::uint8_t> classicFile(const ClassicSpec& s) {
  Bytes h(s.version);
  h.text(std::string("CDF") + static_cast<char>(s.version));
  h.count(s.numrecs >= 0 ? s.numrecs : s.record ? 3 : 0);
  h.be(0x0A, 4);  // NC_DIMENSION
  h.count(s.dim_count >= 0 ? s.dim_count : 1);
  h.name("time", s.dim_name_length);
  h.count(s.dim_length >= 0 ? s.dim_length : s.record ? 0 : 3);
  h.be(0x0C, 4);  // NC_ATTRIBUTE
  h.count(1);
  h.textAttribute("title", std::string(s.title_bytes, 'a'));
  h.be(0x0B, 4);  // NC_VARIABLE
  h.count(1);
  h.name(s.var_name);
  h.count(1);
  h.be(s.dim_id, s.version == 5 ? 8 : 4);
  h.be(0x0C, 4);
  h.count(1);
  h.textAttribute("units", "seconds since 1970-01-01", s.units_count);
  h.be(s.var_type, 4);
  h.count(s.vsize >= 0 ? s.vsize : s.record ? 8 : 24);
  const int offset_bytes = s.version == 1 ? 4 : 8;
  const std::uint64_t header = h.b.size() + offset_bytes;
  h.be(s.begin >= 0 ? s.begin : header, offset_bytes);
  for (double x : {1.0, 2.0, 3.0}) {
    std::uint64_t bits;
    std::memcpy(&bits, &x, 8);
    h.be(bits, 8);
  }
  return h.b;
}

std::string refusal(const std::vector<std::uint8_t>& bytes) {
  try {
    checkNetcdfHeader("x.nc", bytes.data(), bytes.size());
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(accepted)";
}

/// netCDF-C's reading of the crafted file: the values of 'time'.  (From a
/// file: nc_open_mem refuses a header longer than its first read, EPERM.)
std::vector<double> netcdfCValues(const std::string& path) {
  int nc = -1, var = -1;
  EXPECT_EQ(nc_open(path.c_str(), NC_NOWRITE, &nc), NC_NOERR);
  if (nc < 0) return {};
  std::vector<double> v(3, 0.0);
  EXPECT_EQ(nc_inq_varid(nc, "time", &var), NC_NOERR);
  EXPECT_EQ(nc_get_var_double(nc, var, v.data()), NC_NOERR);
  nc_close(nc);
  return v;
}

void writeBytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

std::vector<std::uint8_t> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

#define EXPECT_HAS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

std::string size(const std::vector<std::uint8_t>& b) { return std::to_string(b.size()); }

}  // namespace

TEST(NetcdfHeaderCheck, CraftedValidClassicFilesPassAndNetcdfCReadsThem) {
  for (int version : {1, 2, 5})
    for (bool record : {false, true})
      for (std::size_t title : {std::size_t(3), std::size_t(200000)}) {  // a header past 64 KiB
        ClassicSpec s;
        s.version = version;
        s.record = record;
        s.title_bytes = title;
        const std::vector<std::uint8_t> b = classicFile(s);
        SCOPED_TRACE("CDF-" + std::to_string(version) + (record ? " record" : " fixed") +
                     " title " + std::to_string(title));
        EXPECT_EQ(refusal(b), "(accepted)");
        const std::string path = compasscal_test::tempFolder("hdr") + "/ok.nc";
        writeBytes(path, b);
        EXPECT_NO_THROW(checkNetcdfFileHeader(path));
        EXPECT_EQ(netcdfCValues(path), (std::vector<double>{1, 2, 3}));
      }
}

TEST(NetcdfHeaderCheck, AbsurdDimensionLengthIsRefusedNamingTheVariableAndDimension) {
  ClassicSpec s;
  s.dim_length = 2147483647;
  std::vector<std::uint8_t> b = classicFile(s);
  std::string e = refusal(b);
  EXPECT_HAS(e, "x.nc: netCDF header: variable 'time' (time = 2147483647) x 8-byte values = "
                "17179869176 bytes from byte ");
  EXPECT_HAS(e, "exceed the file's " + size(b) + " bytes");
  s.version = 5;
  s.dim_length = 1ll << 40;
  b = classicFile(s);
  e = refusal(b);
  EXPECT_HAS(e, "variable 'time' (time = 1099511627776) x 8-byte values");
  s.dim_length = 1ll << 62;  // the byte count overflows 64 bits
  EXPECT_HAS(refusal(classicFile(s)), "= 18446744073709551615 bytes");
}

TEST(NetcdfHeaderCheck, CountsThatCannotFitInTheFileAreRefused) {
  ClassicSpec s;
  s.dim_count = 1000000000;
  const std::vector<std::uint8_t> b = classicFile(s);
  EXPECT_HAS(refusal(b), "x.nc: netCDF header: dimension list count 1000000000 at byte 12: "
                         "that many need at least 12000000000 bytes; only " +
                             std::to_string(b.size() - 16) + " of the file's " + size(b) +
                             " bytes follow");
  s = ClassicSpec();
  s.units_count = 2000000000;
  EXPECT_HAS(refusal(classicFile(s)),
             "attribute 'time:units': 2000000000 values x 1 bytes at byte ");
  s = ClassicSpec();
  s.version = 5;
  s.units_count = 1ll << 61;
  EXPECT_HAS(refusal(classicFile(s)), "attribute 'time:units': 2305843009213693952 values");
  s = ClassicSpec();
  s.dim_count = 0xFFFFFFF0;  // a negative 32-bit count
  EXPECT_HAS(refusal(classicFile(s)), "dimension list count is negative (bytes 0xFFFFFFF0)");
}

TEST(NetcdfHeaderCheck, NamesLongerThanNetcdfAllowsAreRefused) {
  ClassicSpec s;
  s.dim_name_length = 4000000;
  EXPECT_HAS(refusal(classicFile(s)),
             "dimension 0 name length 4000000 at byte 20: a netCDF name has 1 to 256 bytes");
  s.dim_name_length = 0;
  EXPECT_HAS(refusal(classicFile(s)), "dimension 0 name length 0");
  s = ClassicSpec();
  s.var_name = std::string(257, 'v');
  EXPECT_HAS(refusal(classicFile(s)), "variable 0 name length 257");
  s.var_name = "t\x01me";  // printed escaped
  s.dim_id = 3;
  EXPECT_HAS(refusal(classicFile(s)),
             "variable 't\\x01me' dimension 0 has id 3; the file defines 1 dimensions");
}

TEST(NetcdfHeaderCheck, VariableDataOutsideTheFileIsRefused) {
  ClassicSpec s;
  s.begin = 1000000;
  std::vector<std::uint8_t> b = classicFile(s);
  EXPECT_HAS(refusal(b), "x.nc: netCDF header: variable 'time' (time = 3) x 8-byte values = 24 "
                         "bytes from byte 1000000 exceed the file's " + size(b) + " bytes");
  s.begin = 8;
  EXPECT_HAS(refusal(classicFile(s)), "variable 'time' begins at byte 8, inside the header");
  s = ClassicSpec();
  s.version = 2;
  s.begin = 1ll << 62;
  EXPECT_HAS(refusal(classicFile(s)), "from byte 4611686018427387904 exceed");
  s = ClassicSpec();
  s.vsize = 2000000000;
  EXPECT_HAS(refusal(classicFile(s)), "variable 'time' vsize 2000000000 exceeds the file's");
  s.vsize = 0xFFFFFFFF;  // what a variable over 4 GiB has: not negative, but beyond this file
  EXPECT_HAS(refusal(classicFile(s)), "variable 'time' vsize 4294967295 exceeds the file's");
  s = ClassicSpec();
  s.var_type = 9;  // NC_UINT: CDF-5 only
  EXPECT_HAS(refusal(classicFile(s)), "variable 'time' has type code 9, not a type of netCDF "
                                      "format CDF-1");
}

TEST(NetcdfHeaderCheck, RecordsBeyondTheFileAreRefused) {
  ClassicSpec s;
  s.record = true;
  s.numrecs = 1000000;
  std::vector<std::uint8_t> b = classicFile(s);
  EXPECT_HAS(refusal(b), "x.nc: netCDF header: record count 1000000 exceeds the file's " +
                             size(b) + " bytes");
  s.numrecs = 10;  // fewer than the file's bytes, more records than it holds
  b = classicFile(s);
  EXPECT_HAS(refusal(b), "variable 'time' (time = 10 records) x 8-byte values: its last record "
                         "(of at least 8 bytes each) ends at byte ");
  EXPECT_HAS(refusal(b), "past the file's " + size(b) + " bytes");
}

TEST(NetcdfHeaderCheck, TruncatedHeaderAndOtherBytesAreRefused) {
  std::vector<std::uint8_t> b = classicFile(ClassicSpec());
  b.resize(50);
  EXPECT_HAS(refusal(b), "x.nc: netCDF header: global attribute list count 1 at byte 32: that "
                         "many need at least 16 bytes; only 14 of the file's 50 bytes follow");
  b.resize(6);
  EXPECT_HAS(refusal(b), "x.nc: netCDF header: record count at byte 4 needs 4 bytes; the file "
                         "ends at byte 6");
  const std::string text = "not a netCDF file";
  EXPECT_HAS(refusal({text.begin(), text.end()}),
             "x.nc: not a netCDF file: it begins with neither 'CDF'");
  EXPECT_HAS(refusal({}), "x.nc: not a netCDF file");
  const std::string folder = compasscal_test::tempFolder("hdr");
  try {
    checkNetcdfFileHeader(folder);
    ADD_FAILURE() << "a folder was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_HAS(e.what(), folder + ": cannot open as netCDF: is a folder, not a file");
  }
}

// The readers refuse before netCDF-C sees the header, from a file or memory.
TEST(NetcdfHeaderCheck, ReadersRefuseAbsurdHeadersNamingTheFile) {
  ClassicSpec s;
  s.dim_length = 2000000000;
  const std::vector<std::uint8_t> b = classicFile(s);
  const std::string path = compasscal_test::tempFolder("hdr") + "/huge.nc";
  writeBytes(path, b);
  for (const std::function<void()>& read : std::vector<std::function<void()>>{
           [&] { readCodasNetcdf(path); }, [&] { readLadcpNetcdf(path); }}) {
    try {
      read();
      ADD_FAILURE() << "accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_HAS(e.what(), path + ": netCDF header: variable 'time' (time = 2000000000)");
    }
  }
  try {
    readCodasNetcdfMemory("mem.nc", b.data(), b.size());
    ADD_FAILURE() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_HAS(e.what(), "mem.nc: netCDF header: variable 'time' (time = 2000000000)");
  }
}

TEST(NetcdfHeaderCheck, RealSadcpFileAndOurWritersFilesPass) {
  REQUIRE_SHARED();
  const std::string real = compasscal_test::sharedData() + "/sadcp/os150bb.nc";
  EXPECT_NO_THROW(checkNetcdfFileHeader(real));
  const std::vector<std::uint8_t> bytes = readBytes(real);
  EXPECT_EQ(refusal(bytes), "(accepted)");
  const SadcpProfiles s = readCodasNetcdf(real);
  const std::string dir = compasscal_test::tempFolder("hdr");
  const SimulatedCruise sim = simulateCruise(compasscal_test::smallScenario(1, 1000, 0));
  LadcpStationFile cast;
  cast.station = 3;
  cast.cast = sim.stations[0].cast;
  for (NetcdfFormat format : {NetcdfFormat::kClassic, NetcdfFormat::kNetcdf4}) {
    const std::string tag = format == NetcdfFormat::kClassic ? "classic" : "nc4";
    writeCodasNetcdf(s, "X", dir + "/sadcp_" + tag + ".nc", format);
    writeLadcpNetcdf(cast, dir + "/ladcp_" + tag + ".nc", format);
    EXPECT_NO_THROW(checkNetcdfFileHeader(dir + "/sadcp_" + tag + ".nc")) << tag;
    EXPECT_NO_THROW(checkNetcdfFileHeader(dir + "/ladcp_" + tag + ".nc")) << tag;
    EXPECT_EQ(readCodasNetcdf(dir + "/sadcp_" + tag + ".nc").u.size(), s.u.size()) << tag;
    EXPECT_EQ(readLadcpNetcdf(dir + "/ladcp_" + tag + ".nc").cast.u.size(), cast.cast.u.size())
        << tag;
  }
}

TEST(NetcdfHeaderCheck, TruncatedNetcdf4FileIsRefusedFromItsSuperblock) {
  const SimulatedCruise sim = simulateCruise(compasscal_test::smallScenario(1, 1000, 0));
  LadcpStationFile cast;
  cast.cast = sim.stations[0].cast;
  const std::string dir = compasscal_test::tempFolder("hdr");
  writeLadcpNetcdf(cast, dir + "/whole.nc", NetcdfFormat::kNetcdf4);
  std::vector<std::uint8_t> b = readBytes(dir + "/whole.nc");
  ASSERT_GT(b.size(), 1000u);
  const std::string whole = size(b);
  b.pop_back();
  writeBytes(dir + "/cut.nc", b);
  try {
    readLadcpNetcdf(dir + "/cut.nc");
    ADD_FAILURE() << "a truncated netCDF-4 file was read";
  } catch (const std::runtime_error& e) {
    EXPECT_HAS(e.what(), dir + "/cut.nc: netCDF-4 (HDF5) file of " + size(b) +
                             " bytes is truncated: its superblock says it ends at byte " + whole);
  }
  b.resize(30);
  EXPECT_HAS(refusal(b), "x.nc: netCDF-4 (HDF5) file of 30 bytes is shorter than its superblock");
}

// NetcdfOutput builds a file in memory and writes it whole: the classic
// file as long as netCDF-C's own on-disk writer makes it, the netCDF-4 file
// ending where its superblock says, both read back; without commit()
// nothing is written.
TEST(NetcdfOutput, FilesAreWholeReadableAndNoLongerThanTheirFormatSays) {
  const std::string dir = compasscal_test::tempFolder("ncout");
  std::vector<double> x(1000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = 0.25 * static_cast<double>(i);
  auto fill = [&](netCDF::NcGroup& g) {
    const netCDF::NcDim d = g.addDim("x", x.size());
    g.addVar("v", netCDF::ncDouble, d).putVar(x.data());
  };
  for (NetcdfFormat format : {NetcdfFormat::kClassic, NetcdfFormat::kNetcdf4}) {
    const bool classic = format == NetcdfFormat::kClassic;
    const std::string path = dir + (classic ? "/c.nc" : "/h.nc");
    {
      const NetcdfLock lock;
      NetcdfOutput out(path, format);
      fill(out.root());
      out.commit();
      NetcdfOutput discarded(dir + "/never.nc", format);
      fill(discarded.root());
    }
    EXPECT_FALSE(std::filesystem::exists(dir + "/never.nc"));
    const std::vector<std::uint8_t> b = readBytes(path);
    EXPECT_NO_THROW(checkNetcdfHeader(path, b.data(), b.size()));
    if (classic) {
      const std::string disk = dir + "/c_disk.nc";
      {
        const NetcdfLock lock;
        netCDF::NcFile f(disk, netCDF::NcFile::replace, netCDF::NcFile::classic64);
        fill(f);
      }
      EXPECT_EQ(b.size(), readBytes(disk).size());
    } else {
      EXPECT_EQ(hdf5EndOfFile(b.data(), b.size()), b.size());
    }
    const NetcdfLock lock;
    netCDF::NcFile f(path, netCDF::NcFile::read);
    std::vector<double> back(x.size());
    f.getVar("v").getVar(back.data());
    EXPECT_EQ(back, x) << path;
  }
}
