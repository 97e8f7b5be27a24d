// Inputs read whole with a limit (io/bounded_file.h): a regular file's size
// is checked before it is read, a pipe or device is read no further than the
// limit, and each reader says so naming the file.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "compasscal/io/bounded_file.h"
#include "compasscal/io/ctd_cnv.h"
#include "compasscal/io/gps_csv.h"
#include "compasscal/io/yaml_fields.h"
#include "compasscal/report/output_tables.h"
#include "fixtures.h"

namespace compasscal {
namespace {

using compasscal_test::errorOf;

/// A sparse regular file of `bytes` bytes (no disk used).
std::string sparseFile(const std::string& name, std::uintmax_t bytes) {
  const std::string path = compasscal_test::tempFolder("bounded") + "/" + name;
  std::ofstream(path) << "x";
  std::filesystem::resize_file(path, bytes);
  return path;
}

TEST(BoundedFile, ReadsRegularFilesAndStreamsUpToTheLimit) {
  const std::string path = compasscal_test::tempFolder("bounded") + "/ten.txt";
  std::ofstream(path) << "0123456789";
  EXPECT_EQ(readBoundedFile(path, 10, ""), "0123456789");
  EXPECT_EQ(readBoundedFile("/dev/null", 10, ""), "");
  // one byte over: refused before reading, with the size
  const std::string over = errorOf([&] { readBoundedFile(path, 9, "hint"); });
  EXPECT_NE(over.find("the file holds 10 bytes: more than 9 bytes"), std::string::npos) << over;
  EXPECT_NE(over.find("(hint)"), std::string::npos) << over;
  // an endless device: read no further than the limit (a megabyte here)
  const std::string zero = errorOf([] { readBoundedFile("/dev/zero", 1 << 20, ""); });
  EXPECT_NE(zero.find("read as a stream, it gave more than 1048576 bytes (1 MiB)"),
            std::string::npos)
      << zero;
  // a pipe within the limit is read whole
  const std::string fifo = compasscal_test::tempFolder("bounded") + "/fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::thread writer([&] { std::ofstream(fifo) << "abc\n"; });
  EXPECT_EQ(readBoundedFile(fifo, 10, ""), "abc\n");
  writer.join();
  const std::string folder = errorOf([] { readBoundedFile("/tmp", 10, ""); });
  EXPECT_NE(folder.find("is a folder, not a file"), std::string::npos) << folder;
  const std::string missing = errorOf([] { readBoundedFile("/no/such/file", 10, ""); });
  EXPECT_NE(missing.find("cannot open: No such file"), std::string::npos) << missing;
}

TEST(BoundedFile, EachTextReaderRefusesAFileBeyondItsLimitNamingIt) {
  const std::string cnv = sparseFile("huge.cnv", kMaxCnvFileBytes + 1);
  const std::string m1 = errorOf([&] { readCtdCnv(cnv); });
  EXPECT_NE(m1.find(cnv), std::string::npos) << m1;
  EXPECT_NE(m1.find("more than 1073741824 bytes"), std::string::npos) << m1;
  EXPECT_NE(m1.find("24 Hz"), std::string::npos) << m1;

  const std::string gps = sparseFile("huge.csv", kMaxGpsCsvFileBytes + 1);
  const std::string m2 = errorOf([&] { readGpsCsv(gps); });
  EXPECT_NE(m2.find(gps), std::string::npos) << m2;
  EXPECT_NE(m2.find("more than 2147483648 bytes"), std::string::npos) << m2;

  // a config from an endless device: stops at 16 MiB
  const std::string m3 = errorOf([] { loadYamlFile("/dev/zero"); });
  EXPECT_NE(m3.find("/dev/zero: read as a stream, it gave more than 16777216 bytes"),
            std::string::npos)
      << m3;
  EXPECT_NE(m3.find("a cruise config is a few kB"), std::string::npos) << m3;

  // an output folder's table (compasscal report, apply)
  const std::string table = sparseFile("stations.csv", (std::uintmax_t{1} << 30) + 1);
  const std::string m4 = errorOf([&] { readCsvTable(table); });
  EXPECT_NE(m4.find(table + ": the file holds 1073741825 bytes"), std::string::npos) << m4;
}

}  // namespace
}  // namespace compasscal
