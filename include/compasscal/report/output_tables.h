// compasscal: the files of a run's output folder read back as plain tables,
// so that everything drawn or reported from a run (figures, report.html,
// stations.nc) is built from what the run wrote and `compasscal report OUT`
// takes the same path as `compasscal run` (docs/design.md §9).
#pragma once

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "compasscal/core/heading_model.h"

namespace compasscal {

/// A CSV file with a header line: columns by name, cells as text.  Quoted
/// cells ("...", with "" for a quote) are unquoted.
struct CsvTable {
  std::string source;                          ///< file it was read from
  std::vector<std::string> columns;            ///< header, in file order
  std::vector<std::vector<std::string>> rows;  ///< each as long as columns

  /// Index of a column, -1 when absent.
  int column(const std::string& name) const;
  bool has(const std::string& name) const { return column(name) >= 0; }
  /// Cell as text ("" when the column is absent).
  const std::string& text(std::size_t row, const std::string& name) const;
  /// Cell as a number; NaN when empty, absent or not a number.
  double number(std::size_t row, const std::string& name) const;
  /// A whole column as numbers (NaN where empty); all NaN when absent.
  std::vector<double> numbers(const std::string& name) const;
};

/// Read a CSV file.  Throws std::runtime_error naming the file and line when
/// it cannot be read or a row has a different number of cells than the header.
CsvTable readCsvTable(const std::string& path);

/// What summary.json says that the report shows (the rest stays in the file).
struct RunSummary {
  std::string software, cruise, config, declination;
  int stations = 0, used = 0, skipped = 0;
  struct Skipped { int station = 0; std::string source, reason; };
  std::vector<Skipped> skipped_stations;
  std::vector<std::string> warnings;            ///< the run's own
  struct StationWarning { int station = 0; std::string text; };
  std::vector<StationWarning> station_warnings; ///< each station's
  /// Flattened "key: value" lines of the settings, joint and hard-iron
  /// summaries (for the report's settings table).
  std::vector<std::pair<std::string, std::string>> settings;
  /// GCV curves: joint q (deg) and the hard-iron walk (nT per sqrt(day)).
  std::vector<double> joint_q_deg, joint_gcv, walk_nT, walk_gcv;
  double joint_q_chosen_deg = 0, walk_chosen_nT = 0;
  double down_minutes = NAN, up_minutes = NAN;  ///< the virtual casts' windows, min
  bool hard_iron_done = false;
  /// The hard-iron fit's field per segment (nT, forward and starboard).
  struct SegmentField { std::string segment; double bf_nT = 0, br_nT = 0; };
  std::vector<SegmentField> hard_iron_segments;
};

/// Parse summary.json.  Throws std::runtime_error naming the file when it
/// is not valid JSON.
RunSummary readRunSummary(const std::string& path);

/// The output folder read back: stations.csv, table1.csv and summary.json
/// (required); headings.csv and compass_comparison.csv when present.
struct RunOutputFolder {
  std::string folder;
  CsvTable stations, table1;
  RunSummary summary;
  bool has_headings = false;
  CsvTable headings;            ///< station, heading_bin_deg, ensembles
  bool has_comparison = false;
  CsvTable comparison;          ///< station, down_heading_deg, pairs, up_minus_down_deg
  bool has_truth() const { return stations.has("truth_a_deg"); }
};

/// Read an output folder.  Throws std::runtime_error naming the missing or
/// unreadable file.
RunOutputFolder readRunOutputFolder(const std::string& folder);

/// Names of the correction models as table1.csv and stations.csv use them.
enum class CorrectionModel { kConstant, kGrid, kJoint, kHardIron };
/// "heading_independent", "heading_dependent_grid", "heading_dependent_joint",
/// "hard_iron".
const char* correctionModelName(CorrectionModel m);
/// Parse one of those names (or the short "const", "grid", "joint",
/// "hard_iron"); false when unknown.
bool parseCorrectionModel(const std::string& name, CorrectionModel* m);

/// The model a run recommends: the `best_model` column of stations.csv where
/// it exists (its most frequent value among used stations), else the
/// hard-iron model when that fit ran (any station has a field), else the
/// joint sinusoid when it ran, else the grid.  This one function decides it
/// for the figures and for `compasscal apply`.
CorrectionModel recommendedModel(const RunOutputFolder& run);

/// Station `row`'s correction C(theta_M) under model m from its stations.csv
/// columns (const_deg; grid_a/b_deg; joint_a/b_deg; hard_iron_bf/br_nT with
/// H_nT).  False (model untouched) when the station has no such fit.
bool stationCorrection(const CsvTable& stations, std::size_t row, CorrectionModel m,
                       HeadingModel* model);

}  // namespace compasscal
