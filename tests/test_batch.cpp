// Many cruises in one go: one folder per cruise, an index, a failed cruise
// reported without stopping the others, the same outputs as a single run.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "compasscal/app/cruise_batch.h"
#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "fixtures.h"

using namespace compasscal;

namespace {
std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A small cruise simulated in memory (fixed field: no model files).
void writeSimulatedConfig(const std::string& path, const std::string& cruise, int seed) {
  std::ofstream f(path);
  f << "cruise: " << cruise << "\n"
    << "inputs:\n  simulate:\n    scenario: " << cruise << "\n    seed: " << seed << "\n"
    << "    start_time: 2001-05-01T00:00:00Z\n    station_interval_h: 3\n"
    << "    track: [[50, -30], [52, -32]]\n"
    << "    magnetic: {horizontal_field_nT: 18000, declination_deg: -12.5}\n"
    << "    compasses:\n      - {name: C1, stations: 6, spurious_field_nT: "
       "{forward: [4000, 4000], starboard: [-2000, -2000]}}\n"
    << "    cast: {depth_m: [600, 1000], ensemble_s: 2.0}\n";
}
}  // namespace

TEST(Batch, FailedCruiseReportedOthersWrittenAsSingleRuns) {
  const std::string dir = compasscal_test::tempFolder("batch");
  writeSimulatedConfig(dir + "/a.yaml", "alpha", 1);
  writeSimulatedConfig(dir + "/b.yaml", "beta", 2);
  writeSimulatedConfig(dir + "/b2.yaml", "beta", 3);  // same cruise name: beta_2
  std::ofstream(dir + "/bad.yaml") << "cruise: bad\ninputs: {ladcp: {files: \"nope/*.nc\"}, "
                                      "sadcp: {file: nope.nc}}\n";
  std::ofstream(dir + "/junk.nc") << "not a netCDF file";
  std::ofstream(dir + "/sta_001.nc") << "not a netCDF file either";
  std::ofstream(dir + "/broken.yaml") << "cruise: broken\ninputs: {ladcp: {files: \"sta_*.nc\"}, "
                                         "sadcp: {file: junk.nc}}\n"
                                         "magnetic: {declination_deg: 0}\n";
  const std::vector<std::string> configs = {dir + "/a.yaml", dir + "/bad.yaml", dir + "/b.yaml",
                                            dir + "/broken.yaml", dir + "/b2.yaml"};
  BatchOptions o;
  o.output_root = dir + "/out";
  o.jobs = 2;
  int calls = 0;
  o.on_done = [&](const BatchCruise&, int done, int total) {
    ++calls;
    EXPECT_EQ(done, calls);
    EXPECT_EQ(total, 5);
  };
  const std::vector<BatchCruise> B = runBatch(configs, o);
  EXPECT_EQ(calls, 5);
  ASSERT_EQ(B.size(), 5u);
  EXPECT_TRUE(B[0].ok) << B[0].error;
  EXPECT_FALSE(B[1].ok);  // a config error
  EXPECT_NE(B[1].error.find("bad.yaml"), std::string::npos) << B[1].error;
  EXPECT_TRUE(B[2].ok) << B[2].error;
  EXPECT_FALSE(B[3].ok);  // an unreadable SADCP file: the run fails, naming it
  EXPECT_NE(B[3].error.find("junk.nc"), std::string::npos) << B[3].error;
  EXPECT_TRUE(B[4].ok) << B[4].error;
  EXPECT_EQ(B[0].output_folder, dir + "/out/alpha");
  EXPECT_EQ(B[2].output_folder, dir + "/out/beta");
  EXPECT_EQ(B[4].output_folder, dir + "/out/beta_2");
  EXPECT_EQ(B[0].stations, 6);
  // each cruise's outputs are those of a run of its own
  CruiseConfig single = readCruiseConfig(dir + "/b.yaml");
  RunOptions ro;
  writeRunOutputs(runCruise(single, ro), dir + "/single_beta");
  for (const char* f : {"stations.csv", "table1.csv", "exports.csv"})
    EXPECT_EQ(slurp(dir + "/out/beta/" + f), slurp(dir + "/single_beta/" + f)) << f;
  EXPECT_NE(slurp(dir + "/out/beta/stations.csv"), slurp(dir + "/out/beta_2/stations.csv"));
  writeBatchIndex(B, dir + "/out");
  const std::string index = slurp(dir + "/out/index.csv");
  EXPECT_EQ(index.substr(0, index.find('\n')),
            "config,cruise,status,output,stations,skipped,seconds,error");
  int lines = 0;
  for (char c : index) lines += c == '\n';
  EXPECT_EQ(lines, 6);
  EXPECT_NE(index.find(",alpha,ok,"), std::string::npos) << index;
  EXPECT_NE(index.find(",broken,failed,"), std::string::npos) << index;
  EXPECT_NE(slurp(dir + "/out/index.json").find("\"status\": \"failed\""), std::string::npos);
  // the CLI: several configs are a batch; a failed cruise gives exit code 1
  const std::string cmd = std::string(COMPASSCAL_BINARY) + " run " + dir + "/a.yaml " + dir +
                          "/bad.yaml --out " + dir + "/cli --jobs 2 >/dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 1);
  EXPECT_TRUE(std::ifstream(dir + "/cli/alpha/stations.csv").good());
  EXPECT_TRUE(std::ifstream(dir + "/cli/index.csv").good());
}
