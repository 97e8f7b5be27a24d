#include "compasscal/app/cruise_batch.h"

#include <chrono>
#include <map>
#include <mutex>

#include <nlohmann/json.hpp>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/core/parallel_for.h"
#include "compasscal/io/atomic_file.h"
#include "compasscal/io/folder_lock.h"
#include "compasscal/report/column_table.h"
#include "compasscal/report/process_split.h"

namespace compasscal {

namespace {

/// The configs read (serially: cheap, and their names fix the folders).
std::vector<CruiseConfig> readConfigs(const std::vector<std::string>& paths,
                                      const BatchOptions& options,
                                      std::vector<BatchCruise>* cruises) {
  std::vector<CruiseConfig> configs(paths.size());
  std::map<std::string, int> seen;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    BatchCruise& b = (*cruises)[i];
    b.config = paths[i];
    try {
      configs[i] = readCruiseConfig(paths[i]);
    } catch (const std::exception& e) {
      b.error = e.what();
      continue;
    }
    b.cruise = configs[i].cruise;
    if (!options.output_root.empty()) {
      const int n = ++seen[b.cruise];
      configs[i].output_folder =
          options.output_root + "/" + b.cruise + (n > 1 ? "_" + std::to_string(n) : "");
    }
    b.output_folder = configs[i].output_folder;
  }
  return configs;
}

void runOne(const CruiseConfig& config, BatchCruise* b) {
  const auto t0 = std::chrono::steady_clock::now();
  try {
    RunOptions o;
    o.threads = 1;  // the batch runs cruises in parallel
    CruiseConfig one = config;
    one.compare.threads = 1;  // the model choice's fold refits too
    // (a single run into this cruise's folder meanwhile fails this cruise
    // with the lock's message, or is refused)
    const FolderLock lock(config.output_folder);
    const CruiseResult R = runCruise(one, o);
    writeRunOutputs(R, config.output_folder);
    b->ok = true;
    b->stations = static_cast<int>(R.stations.size());
    b->skipped = R.skipped();
    // the recommended model (model_choice.h), or the joint fit without a model choice
    b->joint_converged = R.choice.done ? R.choice.recommended_converged
                                       : !config.joint_enabled || R.joint.converged;
  } catch (const std::exception& e) {
    b->error = e.what();
  }
  b->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

const char* status(const BatchCruise& b) {
  return !b.ok ? "failed" : b.joint_converged ? "ok" : "not_converged";
}

std::vector<Column<BatchCruise>> indexColumns() {
  using B = BatchCruise;
  return {textColumn<B>("config", "cruise config file", [](const B& b) { return b.config; }),
          textColumn<B>("cruise", "cruise name", [](const B& b) { return b.cruise; }),
          textColumn<B>("status", "ok, not_converged (outputs written) or failed",
                        [](const B& b) { return std::string(status(b)); }),
          textColumn<B>("output", "output folder", [](const B& b) { return b.output_folder; }),
          integerColumn<B>("stations", "stations", [](const B& b) { return b.stations; }),
          integerColumn<B>("skipped", "stations skipped", [](const B& b) { return b.skipped; }),
          realColumn<B>("seconds", "s", "wall time of the run and its outputs", 3,
                        [](const B& b) { return b.seconds; }),
          textColumn<B>("error", "why the cruise failed", [](const B& b) { return oneLineNote(b.error); })};
}

}  // namespace

std::vector<BatchCruise> runBatch(const std::vector<std::string>& paths,
                                  const BatchOptions& options) {
  std::vector<BatchCruise> cruises(paths.size());
  const std::vector<CruiseConfig> configs = readConfigs(paths, options, &cruises);
  std::mutex done_mutex;
  int done = 0;
  const int total = static_cast<int>(paths.size());
  parallelFor(paths.size(), options.jobs, [&](std::size_t i) {
    if (cruises[i].error.empty()) runOne(configs[i], &cruises[i]);
    std::lock_guard<std::mutex> lock(done_mutex);
    ++done;
    if (options.on_done) options.on_done(cruises[i], done, total);
  });
  return cruises;
}

int drawReports(std::vector<BatchCruise>* cruises, int processes,
                const std::function<std::string(const std::string& output_folder)>& draw) {
  std::vector<BatchCruise*> written;
  for (BatchCruise& b : *cruises)
    if (b.ok) written.push_back(&b);
  std::vector<std::string> errors;
  const std::vector<std::string> said = collectAcrossProcesses(
      written.size(), processes,
      [&](std::size_t i) { return draw(written[i]->output_folder); }, &errors);
  int failed = 0;
  for (std::size_t i = 0; i < written.size(); ++i) {
    written[i]->report_summary = said[i];
    written[i]->report_error = errors[i];
    failed += !errors[i].empty();
  }
  return failed;
}

void writeBatchIndex(const std::vector<BatchCruise>& cruises, const std::string& folder) {
  makeFolders(folder);
  {
    AtomicTextFile f(folder + "/index.csv");
    writeCsv(f.out(), indexColumns(), cruises);
    f.commit();
  }
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const BatchCruise& b : cruises)
    j.push_back({{"config", b.config}, {"cruise", b.cruise}, {"status", status(b)},
                 {"output", b.output_folder}, {"stations", b.stations}, {"skipped", b.skipped},
                 {"seconds", b.seconds}, {"error", b.error}});
  AtomicTextFile f(folder + "/index.json");
  f.out() << j.dump(2) << '\n';
  f.commit();
}

}  // namespace compasscal
