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
/// it cannot be read, holds more than 1 GiB, or a row has a different number
/// of cells than the header.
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
  /// A random walk's step chosen by its evidence in one segment
  /// (summary.json joint.q_by_segment, joint_constant.q_by_segment,
  /// hard_iron.walk_by_segment; docs/design.md §4.3).
  struct StepEvidence {
    std::string fit;      ///< "sinusoid", "constant" or "hard_iron"
    std::string unit;     ///< of the step: "deg per sqrt(day)" or "nT per sqrt(day)"
    std::string segment;
    int stations = 0;
    double chosen = NAN;  ///< the step used
    /// per candidate step: -2 log p(data | step) up to a constant, and the
    /// posterior weight; empty when the step was fixed
    std::vector<double> step, m2_log_evidence, weight;
  };
  std::vector<StepEvidence> step_evidence;
  /// The model choice (summary.json model_choice; docs/design.md §12).
  bool model_choice_done = false;
  std::string model_choice_note;
  int model_choice_folds = 0;
  /// what the held-out stations were scored on: "sadcp" (the virtual casts'
  /// misfit; also "" from a summary.json before 2026-12-24) or "oscillation"
  std::string model_choice_scored_on;
  struct ModelScore {
    std::string model, note;  ///< note: why not compared
    double cv = NAN, delta = NAN, delta_se = NAN;  ///< held-out Huber score; its excess over the best, with its standard error
    int stations = 0;
  };
  struct SegmentChoice {
    std::string segment, recommended;
    std::string set_aside;  ///< why the rule's choice was set aside for the rule among the rest ("" where it stands)
    std::string set_aside_model;  ///< the set-aside model ("" where none)
    std::vector<ModelScore> scores;
  };
  std::vector<SegmentChoice> model_choice;
  double down_minutes = NAN, up_minutes = NAN;  ///< the virtual casts' windows, min
  bool hard_iron_done = false;
  /// The hard-iron fit's field per segment (nT, forward and starboard).
  /// A segment's one field, nT, and why it has no sigma (summary.json
  /// hard_iron.segments[].note: "" or e.g. "not converged: ...").
  struct SegmentField {
    std::string segment;
    double bf_nT = 0, br_nT = 0;
    std::string note;
  };
  std::vector<SegmentField> hard_iron_segments;
  /// Per segment, the heading oscillation's pooled second harmonic, deg,
  /// and whether the run took the evidence with it regressed (summary.json
  /// oscillation_harmonics.segments, then up_head_segments;
  /// reduction.oscillation_harmonics auto; docs/design.md §3).  Empty in
  /// the other modes.
  struct SecondHarmonic {
    std::string segment;
    std::string head;  ///< "" the compass of the (down) head, "up" the up head's own
    int stations = 0;
    double a2_deg = NAN, b2_deg = NAN, a2_sd_deg = NAN, b2_sd_deg = NAN, chi2 = NAN;
    bool regressed = false;
  };
  std::vector<SecondHarmonic> second_harmonic;
  /// A dual-head fit's mounting azimuth (up minus down heading) per
  /// segment, deg, with its sigma (summary.json dual_head.mounting_deg;
  /// docs/design.md §14).  Empty without a dual-head fit.
  struct Mounting {
    std::string segment;
    bool fitted = false;
    double deg = NAN, sd_deg = NAN;
  };
  std::vector<Mounting> mounting;
};

/// Whether a fit's step evidence says anything about the step: two or more
/// candidates whose evidence differs (a segment of one station has no step
/// to choose and a flat evidence).
bool stepIdentified(const RunSummary::StepEvidence& e);

/// Parse summary.json (read whole, at most 1 GiB).  Throws
/// std::runtime_error naming the file when it is not valid JSON.
RunSummary readRunSummary(const std::string& path);

/// The same from summary.json's text; `source` (a path) begins every error
/// (std::runtime_error: not JSON, not an object, nested beyond 64 levels).
RunSummary parseRunSummary(const std::string& json_text, const std::string& source);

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

/// The correction models a run fits, each appliable (`compasscal apply
/// --model NAME`) and drawn: the per-station ones of Table 1 and the
/// candidates of the model choice (docs/design.md §12).
enum class CorrectionModel {
  kConstant,       ///< heading-independent offset per station, closed form (const_deg)
  kGrid,           ///< sinusoid of the grid search, running mean (grid_a/b_deg)
  kJoint,          ///< sinusoid of the joint fit (joint_a/b_deg); "sinusoid" of the choice
  kHardIron,       ///< exact hard iron against H (hard_iron_bf/br_nT, H_nT)
  kJointConstant,  ///< constant of the joint fit (joint_const_deg); "constant" of the choice
  kDeviationCard,  ///< physical card: c, hard and soft iron against H (card_*, H_nT)
  kFiveTerm,       ///< c + a cos + b sin + a2 cos 2 + b2 sin 2 (five_term_*)
};
/// Every model, in the order above.
const std::vector<CorrectionModel>& correctionModels();
/// The name table1.csv, stations.csv and `--model` use: "heading_independent",
/// "heading_dependent_grid", "heading_dependent_joint", "hard_iron",
/// "constant", "deviation_card", "five_term".
const char* correctionModelName(CorrectionModel m);
/// What the model is, one short phrase (e.g. "exact hard iron against H").
const char* correctionModelDescription(CorrectionModel m);
/// Its other accepted names, ", "-separated ("" for none).
std::string correctionModelAliases(CorrectionModel m);
/// Every model as "NAME (ALIASES): what it is", "; "-separated, for help
/// and errors.
std::string correctionModelChoices();
/// Parse a name of correctionModelName, an alias ("const", "grid", "joint",
/// "sinusoid", "joint_constant") or a best_model value of stations.csv;
/// false when unknown.
bool parseCorrectionModel(const std::string& name, CorrectionModel* m);

/// The model a run recommends: the `best_model` column of stations.csv where
/// it exists (its most frequent value among used stations), else the
/// hard-iron model when that fit ran (any station has a field), else the
/// joint sinusoid when it ran, else the grid.  This one function decides it
/// for the figures and for `compasscal apply`.
CorrectionModel recommendedModel(const RunOutputFolder& run);

/// Station `row`'s correction C(theta_M) under model m from its stations.csv
/// columns (see CorrectionModel), exactly the model the fit evaluated per
/// ensemble.  False (model untouched) when the station has no such fit, or
/// when its values lie outside the model's domain (HeadingModel::valid: a
/// hard-iron field at least as strong as H, a table edited by hand);
/// *outside_domain (when given) says which.
bool stationCorrection(const CsvTable& stations, std::size_t row, CorrectionModel m,
                       HeadingModel* model, bool* outside_domain = nullptr);

/// The stations.csv columns stationCorrection builds model m from (all of
/// them, H_nT included for the physical models).
std::vector<std::string> correctionModelColumns(CorrectionModel m);

/// Station `row`'s recommended model: its own best_model where stations.csv
/// has one (the model choice per segment, or the sinusoid where that model
/// could not serve the station), else `cruise_model` (recommendedModel(run),
/// which reads every row: computed once by the caller, not per station).
CorrectionModel stationRecommendedModel(const RunOutputFolder& run, std::size_t row,
                                        CorrectionModel cruise_model);

}  // namespace compasscal
