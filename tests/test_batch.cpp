// Many cruises in one go: one folder per cruise, an index, a failed cruise
// reported without stopping the others, the same outputs as a single run.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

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

}  // namespace

TEST(Batch, FailedCruiseReportedOthersWrittenAsSingleRuns) {
  const std::string dir = compasscal_test::tempFolder("batch");
  compasscal_test::writeSmallSimulatedConfig(dir + "/a.yaml", "alpha", 1);
  compasscal_test::writeSmallSimulatedConfig(dir + "/b.yaml", "beta", 2);
  compasscal_test::writeSmallSimulatedConfig(dir + "/b2.yaml", "beta", 3);  // same cruise name: beta_2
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

// A report that fails (figures that cannot be written, say) is recorded in
// its cruise and said; the other cruises' reports are still drawn, and the
// cruises without outputs are not drawn at all.
TEST(Batch, FailedReportIsRecordedAndTheOthersDrawn) {
  std::vector<BatchCruise> cruises(4);
  const char* folders[] = {"out/a", "out/b", "out/c", "out/d"};
  for (std::size_t i = 0; i < cruises.size(); ++i) {
    cruises[i].output_folder = folders[i];
    cruises[i].ok = i != 2;  // c: its run failed, no outputs
  }
  for (int processes : {1, 2}) {
    for (BatchCruise& b : cruises) b.report_error = b.report_summary = "";
    const int failed = drawReports(&cruises, processes, [&](const std::string& folder) {
      if (folder == "out/b") throw std::runtime_error("out/b/figures/misfit_orig.png: disk full");
      return "drew " + folder;
    });
    EXPECT_EQ(failed, 1) << processes;
    EXPECT_EQ(cruises[0].report_summary, "drew out/a") << processes;
    EXPECT_EQ(cruises[1].report_summary, "") << processes;
    EXPECT_EQ(cruises[2].report_summary, "") << processes;  // not drawn: no outputs
    EXPECT_EQ(cruises[3].report_summary, "drew out/d") << processes;
    EXPECT_EQ(cruises[1].report_error, "out/b/figures/misfit_orig.png: disk full") << processes;
    EXPECT_TRUE(cruises[0].report_error.empty());
    EXPECT_TRUE(cruises[2].report_error.empty());
    EXPECT_TRUE(cruises[3].report_error.empty());
  }
}
