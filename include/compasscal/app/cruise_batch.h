// compasscal: many cruises in one go — each read, run and written on its
// own (one output folder per cruise), a number of them at once, a failed
// cruise reported in the index without stopping the others.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace compasscal {

/// How one cruise of a batch went.
struct BatchCruise {
  std::string config;         ///< the YAML file as given
  std::string cruise;         ///< its cruise name ("" if the config was unreadable)
  std::string output_folder;  ///< where its outputs went
  bool ok = false;            ///< outputs written
  bool joint_converged = false;
  std::string error;          ///< why not ok (the config or run error)
  std::string report_error;   ///< why its report (figures, report.html) failed; "" if drawn
  std::string report_summary;  ///< what drawing its report said (drawReports' draw)
  int stations = 0, skipped = 0;
  double seconds = 0;         ///< wall time of its run and outputs, s
};

struct BatchOptions {
  /// Outputs under this folder, one subfolder per cruise named after its
  /// cruise (repeated names get _2, _3 ... in config order); "" = each
  /// config's own output.folder.
  std::string output_root;
  int jobs = 1;  ///< cruises at once (each cruise's stations then serial); 0: the hardware's
  /// Called as each cruise finishes (from one thread at a time): the cruise,
  /// and how many of how many are done.
  std::function<void(const BatchCruise&, int done, int total)> on_done;
};

/// Run every config.  Never throws for a cruise's own problems (bad config,
/// unreadable inputs): they come back with ok false and the error.
std::vector<BatchCruise> runBatch(const std::vector<std::string>& configs,
                                  const BatchOptions& options);

/// Draw the report of every cruise written (ok) with draw(output_folder)
/// (the CLI's: figures, stations.nc, report.html; it returns the text to
/// say of it, kept in report_summary), the cruises split over `processes`
/// processes (PLplot draws one set at a time in a process; 1: one cruise
/// after the other here; report/process_split.h).  A report that throws is
/// recorded in its cruise's report_error and the others are still drawn;
/// the number that failed is returned.
int drawReports(std::vector<BatchCruise>* cruises, int processes,
                const std::function<std::string(const std::string& output_folder)>& draw);

/// index.csv and index.json in folder (created): one row per cruise, in
/// config order.
void writeBatchIndex(const std::vector<BatchCruise>& cruises, const std::string& folder);

}  // namespace compasscal
