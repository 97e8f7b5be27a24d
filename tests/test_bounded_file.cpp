// Inputs read whole with a limit (io/bounded_file.h): a regular file's size
// is checked before it is read, a pipe or device is read no further than the
// limit, and each reader says so naming the file.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/io/bounded_file.h"
#include "compasscal/io/codas_netcdf.h"
#include "compasscal/io/ctd_cnv.h"
#include "compasscal/io/gps_csv.h"
#include "compasscal/io/sadcp_mat.h"
#include "compasscal/io/truth_table.h"
#include "compasscal/io/yaml_fields.h"
#include "compasscal/report/output_tables.h"
#include "compasscal/simulate/simulator.h"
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

TEST(BoundedFile, NamedPipesNeverKeepAReaderWaiting) {
  using Clock = std::chrono::steady_clock;
  const std::string folder = compasscal_test::tempFolder("bounded");
  const std::string fifo = folder + "/nobody_writes";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // no writer: refused after the wait (a blocking open would wait for ever)
  PipeWaits quick;
  quick.writer_s = 0.3;
  quick.idle_s = 0.3;
  const Clock::time_point t0 = Clock::now();
  const std::string none = errorOf([&] { readBoundedFile(fifo, 10, "", quick); });
  const double waited = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_NE(none.find("a named pipe (FIFO) that no program writes to: nothing came in 0.3 s"),
            std::string::npos)
      << none;
  EXPECT_GE(waited, 0.3);
  EXPECT_LT(waited, 30.0);
  // a writer that comes after the reader opened: read whole
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::ofstream(fifo) << "late\n";
  });
  EXPECT_EQ(readBoundedFile(fifo, 10, ""), "late\n");
  late.join();
  // a writer that holds the pipe open and sends nothing: refused after idle_s
  std::thread silent([&] {
    std::ofstream out(fifo);
    std::this_thread::sleep_for(std::chrono::milliseconds(800));
  });
  const std::string idle = errorOf([&] { readBoundedFile(fifo, 10, "", quick); });
  EXPECT_NE(idle.find("the pipe's writer sent nothing for 0.3 s after 0 bytes"), std::string::npos)
      << idle;
  silent.join();

  // the readers whose libraries open the file: refused at once, saying what it is
  EXPECT_EQ(notARegularFile(fifo), "is a named pipe (FIFO), not a regular file");
  EXPECT_EQ(notARegularFile(folder + "/absent"), "file not found");
  EXPECT_EQ(notARegularFile("/dev/null"), "is a device, not a regular file");
  EXPECT_EQ(notARegularFile(folder), "is a folder, not a file");
  for (const auto& read : std::vector<std::function<void()>>{
           [&] { readCodasNetcdf(fifo); }, [&] { readSadcpMat(fifo); },
           [&] { readTruthCsv(fifo); }}) {
    const Clock::time_point t1 = Clock::now();
    const std::string m = errorOf(read);
    EXPECT_LT(std::chrono::duration<double>(Clock::now() - t1).count(), 5.0);
    EXPECT_NE(m.find(fifo), std::string::npos) << m;
    EXPECT_NE(m.find("is a named pipe (FIFO), not a regular file"), std::string::npos) << m;
  }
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

namespace compasscal {
namespace {

// A named pipe among a cruise's LADCP files (matched by its pattern) is a
// skipped station saying what it is; a folder that matches is no station.
// Until 2026-12-24 the pipe was left out of the match without a word.
TEST(BoundedFile, NamedPipeAmongTheCastsIsASkippedStation) {
  const Scenario s = compasscal_test::smallScenario(6, 3000, -2000, 31);
  const std::string dir = compasscal_test::tempFolder("fifo_cast");
  writeSimulatedCruise(simulateCruise(s), s, dir);
  const CruiseConfig before = readCruiseConfig(dir + "/cruise.yaml");
  ASSERT_EQ(before.ladcp_files.size(), 6u);
  const std::string cast = before.ladcp_files[2];
  ASSERT_EQ(std::remove(cast.c_str()), 0);
  ASSERT_EQ(::mkfifo(cast.c_str(), 0600), 0);
  std::filesystem::create_directory(std::filesystem::path(cast).parent_path() / "sta_999.nc");
  const CruiseConfig c = readCruiseConfig(dir + "/cruise.yaml");
  ASSERT_EQ(c.ladcp_files.size(), 6u);  // the pipe, not the folder
  RunOptions o;
  o.profiles = false;
  const CruiseResult R = runCruise(c, o);
  ASSERT_EQ(R.skipped(), 1);
  for (const StationResult& st : R.stations)
    if (st.skipped) {
      EXPECT_NE(st.skip_reason.find(cast + ": cannot open as netCDF: is a named pipe (FIFO)"),
                std::string::npos)
          << st.skip_reason;
    }
}

}  // namespace
}  // namespace compasscal
