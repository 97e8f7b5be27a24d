// The run as stages: the thread pool, the column table, the station source
// loaded in parallel (equal to serial), progress through a callback.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/app/station_columns.h"
#include "compasscal/core/csv_text.h"
#include "compasscal/core/parallel_for.h"
#include "compasscal/report/column_table.h"
#include "compasscal/io/truth_table.h"
#include "compasscal/simulate/simulator.h"
#include "fixtures.h"

using namespace compasscal;

namespace {
std::string slurp(const std::string& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
}  // namespace

TEST(ParallelFor, EveryIndexOnceAndTheLowestFailureRethrown) {
  std::vector<std::atomic<int>> hits(1000);
  parallelFor(hits.size(), 4, [&](std::size_t i) { ++hits[i]; });
  for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
  try {
    parallelFor(100, 3, [](std::size_t i) {
      if (i == 17 || i == 60) throw std::runtime_error("task " + std::to_string(i));
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "task 17");
  }
  parallelFor(0, 4, [](std::size_t) { FAIL(); });
  EXPECT_GE(resolveThreads(0), 1);
  EXPECT_EQ(resolveThreads(3), 3);
}

TEST(ColumnTable, CsvCellsAndQuoting) {
  EXPECT_EQ(formatNumberCell(ColumnKind::kReal, 3, -0.0004), "0.000");
  EXPECT_EQ(formatNumberCell(ColumnKind::kReal, 2, 1.005e3), "1005.00");
  EXPECT_EQ(formatNumberCell(ColumnKind::kReal, 2, NAN), "");
  EXPECT_EQ(formatNumberCell(ColumnKind::kInteger, 0, -12), "-12");
  EXPECT_EQ(formatNumberCell(ColumnKind::kTime, 0, 0), "");
  EXPECT_EQ(formatNumberCell(ColumnKind::kTime, 0, 86400), "1970-01-02T00:00:00Z");
  EXPECT_EQ(csvField("plain"), "plain");
  EXPECT_EQ(csvField("-c 1,2,3"), "\"-c 1,2,3\"");
  EXPECT_EQ(csvField("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(oneLineNote("a, b\nc"), "a; b;c");
  struct Row {
    int id;
    double x;
    std::string s;
  };
  const std::vector<Column<Row>> cols = {
      integerColumn<Row>("id", "identifier", [](const Row& r) { return r.id; }),
      realColumn<Row>("x_m", "m", "distance", 1, [](const Row& r) { return r.x; }),
      textColumn<Row>("note", "note", [](const Row& r) { return r.s; })};
  std::ostringstream o;
  writeCsv(o, cols, std::vector<Row>{{1, 2.25, "a"}, {2, NAN, "b,c"}});
  EXPECT_EQ(o.str(), "id,x_m,note\n1,2.2,a\n2,,\"b,c\"\n");
}

// A line split back into its fields (core/csv_text.h), the inverse of
// csvField on every field.
TEST(ColumnTable, SplitCsvLineUndoesCsvField) {
  const std::vector<std::string> fields = {"plain", "-c 1,2,3", "say \"hi\"", "", "a\"", "x,\"y\",z"};
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) line += (i ? "," : "") + csvField(fields[i]);
  EXPECT_EQ(splitCsvLine(line), fields);
  EXPECT_EQ(splitCsvLine("a,b\r"), (std::vector<std::string>{"a", "b"}));
}

// The simulator's cruise.yaml and truth.csv keep a compass name with a
// comma and a quote (and a scenario name with a colon): the config reads
// back with the same segment names, the truth table with the same
// segments, in the netCDF and the raw layout.  Before, cruise.yaml had
// name: "KVH, "second"" (a YAML error) and truth.csv split the row.
TEST(Stages, SimulatedCruiseKeepsNamesWithCommasAndQuotes) {
  REQUIRE_SHARED();
  Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
  s.compasses[0].stations = 3;
  s.compasses[1].stations = 2;
  s.compasses[1].name = "KVH, \"second\"";
  s.name = "kn: a test";
  const SimulatedCruise sim = simulateCruise(s);
  const std::string dir = compasscal_test::tempFolder("names");
  writeSimulatedCruiseRaw(sim, s, dir + "/raw");
  writeSimulatedCruise(sim, s, dir + "/nc");
  for (const char* route : {"raw", "nc"}) {
    const std::string folder = dir + "/" + route;
    const CruiseConfig c = readCruiseConfig(folder + "/cruise.yaml");
    EXPECT_EQ(c.cruise, "kn: a test") << route;
    ASSERT_EQ(c.segments.size(), 2u) << route;
    EXPECT_EQ(c.segments[0].name, s.compasses[0].name) << route;
    EXPECT_EQ(c.segments[1].name, "KVH, \"second\"") << route;
    const std::vector<TruthRow> truth = readTruthCsv(folder + "/truth.csv");
    ASSERT_EQ(truth.size(), 5u) << route;
    EXPECT_EQ(truth[4].segment, "KVH, \"second\"") << route;
    EXPECT_EQ(truth[4].package, sim.truth[4].package) << route;
    EXPECT_NEAR(truth[4].a_deg, sim.truth[4].a_deg, 1e-6) << route;
  }
}

TEST(Stages, StationColumnsHaveNamesUnitsAndLongNames) {
  CruiseResult R;
  R.stations.resize(1);
  const auto without = stationColumns(R);
  R.has_truth = true;
  const auto with = stationColumns(R);
  // truth misfits per cast; truth a, b; the true mean and second harmonic
  EXPECT_EQ(with.size(), without.size() + 3 * 3 + 2 + 3);
  for (const StationColumn& c : with) {
    EXPECT_FALSE(c.name.empty());
    EXPECT_FALSE(c.long_name.empty()) << c.name;
    if (c.kind == ColumnKind::kText) {
      EXPECT_TRUE(bool(c.text)) << c.name;
    } else {
      EXPECT_FALSE(c.units.empty()) << c.name;
      EXPECT_TRUE(bool(c.number)) << c.name;
    }
  }
  EXPECT_EQ(with.front().name, "station");
  EXPECT_EQ(with.back().name, "warnings");
  EXPECT_EQ(with[with.size() - 2].name, "skipped");
  // osc_note: why a station gave no heading-oscillation evidence, on one line
  R.stations[0].reduction.oscillation.reason = "12 ensembles, fewer than 200\nsee there";
  const auto note = std::find_if(with.begin(), with.end(),
                                 [](const StationColumn& c) { return c.name == "osc_note"; });
  ASSERT_NE(note, with.end());
  EXPECT_EQ(note->text(R.stations[0]), "12 ensembles; fewer than 200;see there");
  R.stations[0].reduction.oscillation.ok = true;
  EXPECT_EQ(note->text(R.stations[0]), "");
}

// The model choice, the longest stage on a large cruise (45 s of 141 on
// 10 000 stations), reports each cross-validation refit: every one once,
// counting up to candidates x folds.
TEST(Stages, ModelChoiceReportsEachRefit) {
  const SimulatedCruise sim = simulateCruise(compasscal_test::smallScenario(12, 6000, -4000));
  const std::string dir = compasscal_test::tempFolder("stages_choice");
  writeSimulatedCruise(sim, compasscal_test::smallScenario(12, 6000, -4000), dir);
  const CruiseConfig c = readCruiseConfig(dir + "/cruise.yaml");
  RunOptions o;
  o.profiles = false;
  std::vector<RunProgress> refits;
  o.progress = [&](const RunProgress& p) {
    if (p.stage == "model choice") refits.push_back(p);
  };
  const CruiseResult R = runCruise(c, o);
  ASSERT_TRUE(R.choice.done) << R.choice.note;
  const int total = static_cast<int>(R.choice.candidates.size()) * c.compare.folds;
  EXPECT_GE(R.choice.candidates.size(), 3u);  // constant, sinusoid, five-term (no H here)
  ASSERT_EQ(static_cast<int>(refits.size()), total);
  for (int k = 0; k < total; ++k) {
    EXPECT_EQ(refits[k].done, k + 1);
    EXPECT_EQ(refits[k].total, total);
    EXPECT_EQ(refits[k].unit, "refits");
  }
}

TEST(Stages, ParallelLoadingEqualsSerialAndTheLibraryPrintsNothing) {
  REQUIRE_SHARED();
  const Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
  const SimulatedCruise sim = simulateCruise(s);
  const std::string dir = compasscal_test::tempFolder("stages");
  writeSimulatedCruiseRaw(sim, s, dir + "/raw");
  writeSimulatedCruise(sim, s, dir + "/nc");
  for (const char* route : {"raw", "nc"}) {
    CruiseConfig c = readCruiseConfig(dir + "/" + route + "/cruise.yaml");
    compasscal_test::withoutModelChoice(&c);  // loading and reduction only
    const bool raw = std::string(route) == "raw";
    std::vector<std::string> outputs;
    for (int threads : {1, 3}) {
      RunOptions o;
      o.threads = threads;
      std::vector<RunProgress> events;
      o.progress = [&](const RunProgress& p) { events.push_back(p); };
      testing::internal::CaptureStderr();
      testing::internal::CaptureStdout();
      const CruiseResult R = runCruise(c, o);
      const std::string out = dir + "/out_" + route + std::to_string(threads);
      writeRunOutputs(R, out);
      EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
      EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
      // (netCDF-C below worker threads prints nothing either: io/netcdf_lock.h)
      // every station reported once, in the read+reduce stage, ending at the total
      int reduce_events = 0;
      for (const RunProgress& p : events)
        if (p.stage == "read+reduce") {
          ++reduce_events;
          EXPECT_EQ(p.total, static_cast<int>(R.stations.size()));
          EXPECT_EQ(p.done, reduce_events);
        }
      EXPECT_EQ(reduce_events, static_cast<int>(R.stations.size()));
      EXPECT_EQ(R.skipped(), 0);
      for (const auto& st : R.stations) EXPECT_FALSE(st.profile_joint.empty()) << st.number;
      std::string all;
      for (const char* f :
           {"stations.csv", "table1.csv", "exports.csv", "deviation_table.csv", "corrected.nc"})
        all += slurp(out + "/" + f);
      if (raw)
        for (const char* f : {"heads.csv", "compass_comparison.csv"}) all += slurp(out + "/" + f);
      outputs.push_back(all);
    }
    EXPECT_TRUE(outputs[0] == outputs[1]) << route << ": outputs differ between 1 and 3 threads";
  }
}
