// compasscal: one run over a cruise — read, reduce, fit, report.  This is the
// wiring the CLI calls; readers, reduction and solvers stay separate.
#pragma once

#include <array>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "compasscal/reduce/cast_reduction.h"
#include "compasscal/reduce/second_harmonic_pool.h"
#include "compasscal/solvers/constant_offset.h"
#include "compasscal/app/cruise_config.h"
#include "compasscal/app/model_choice.h"
#include "compasscal/app/run_progress.h"
#include "compasscal/solvers/hard_iron_fit.h"
#include "compasscal/solvers/hard_iron_walk.h"
#include "compasscal/solvers/joint_fit.h"
#include "compasscal/solvers/station_headings.h"
#include "compasscal/app/raw_station.h"
#include "compasscal/io/truth_table.h"
#include "compasscal/solvers/dual_head_fit.h"

namespace compasscal {

/// Models whose misfits are reported (Table 1 rows).
enum class FitModel { kOrig = 0, kConstant, kGrid, kJoint, kHardIron, kRecommended, kTruth, kCount };
const char* modelName(FitModel m);  ///< "orig", "heading_independent", ...

/// One station's results.
struct StationResult {
  int number = 0;
  std::string segment;
  int segment_index = -1;
  std::string source;               ///< file the cast came from
  double declination_deg = 0;
  double H_nT = NAN;                ///< Earth's horizontal field at the cast start
  bool skipped = false;
  std::string skip_reason;
  StationReduction reduction;
  /// The fitted casts decorrelated (cast_correlation.h), what every fit
  /// after the first joint sinusoid sees; empty: the reduction's casts.
  std::vector<VirtualCast> decorrelated_casts;
  /// the fitted casts' headings prepared once for every physical fit of
  /// the station (set with in_joint; station_headings.h)
  std::shared_ptr<const StationHeadings> headings;
  ConstantFit constant;
  ConstantFit constant_scan;
  double grid_a_deg = 0, grid_b_deg = 0;         ///< after the running mean
  double grid_station_a_deg = 0, grid_station_b_deg = 0;  ///< own grid only
  double grid_contrast_ms = 0;
  bool in_joint = false;            ///< entered the joint fit
  std::string joint_note;           ///< why not, or a covariance note
  JointStationFit joint;            ///< the joint sinusoid fit
  JointStationFit joint_constant;   ///< the joint constant-offset fit
  bool hard_iron_walk = false;      ///< the station's own field was fitted
  double hard_iron_bf_nT = NAN, hard_iron_br_nT = NAN;       ///< its field
  double hard_iron_bf_sd_nT = NAN, hard_iron_br_sd_nT = NAN; ///< and sigmas
  double hard_iron_rho = NAN;                                 ///< their correlation
  std::string hard_iron_note;  ///< why the walk's field of the station is NaN (its segment's note)
  /// where the walk's solve ended, nT (also where its field is NaN): the refits' start
  double hard_iron_walk_end_bf_nT = NAN, hard_iron_walk_end_br_nT = NAN;
  /// The deviation cards (indices into CruiseResult::choice.card/five_term
  /// station estimates, -1 without) and the recommended model's correction
  /// (model_choice.h).
  int card_index = -1, five_term_index = -1;
  ModelCorrection best;
  /// Absolute LADCP profile (m/s, true north) at depths k * profile_dz:
  /// uncorrected, with the joint correction, and with the hard-iron model
  /// (empty without one); NaN where not covered.
  std::vector<Complex> profile_orig, profile_joint, profile_hard_iron;
  std::vector<Complex> profile_recommended;  ///< with the recommended model (empty without)
  double profile_dz = 0;
  /// The package's offset from the ship at the end of the down window and
  /// the start of the up window, the LADCP's own estimate at the
  /// recommended correction (packageOffset, docs/design.md §3; with
  /// profile_recommended).
  PackageOffset package_offset;
  bool has_package_offset = false;
  bool has_truth = false;
  TruthRow truth;
  // raw (PD0 + CTD) inputs
  bool raw_loaded = false;
  /// The processed head's PD0 velocity coordinates ("beam", ..., "earth";
  /// LadcpCast::recorded_coordinates), "" without raw input.
  std::string recorded_coordinates;
  double lag_s = 0, lag_correlation = 0;  ///< t_ctd = t_ladcp + lag_s
  /// The other head's clock offset as applied to its times (s): t_main =
  /// t_other + head_lag_s; 0 where none was applied (RawStation).
  double head_lag_s = 0;
  std::vector<HeadStatistics> heads;
  bool has_comparison = false;
  CompassComparison comparison;
  std::vector<CompassPairBin> pair_bins;  ///< the comparison as evidence (both heads)
  // the up head's own compass (head both, up_compass own; docs/design.md §14)
  bool has_up_joint = false;
  JointStationFit up_joint;         ///< its sinusoid, beside the down head's `joint`
  /// What fixed the station's (a, b): "sadcp", "oscillation" (down head),
  /// "up_oscillation", "compass_comparison", joined by '+'; "prior" alone
  /// when none did (the random walk from its neighbours).
  std::string evidence;
  std::vector<std::string> warnings;
  /// LADCP - SADCP (m/s) per model and virtual cast; NaN where not available.
  std::array<std::array<Complex, 3>, static_cast<int>(FitModel::kCount)> misfit;
};

/// A Table 1 row: LADCP - SADCP statistics in cm/s.
struct Table1Row {
  std::string segment;
  CastWindow cast = CastWindow::kMean;
  FitModel model = FitModel::kOrig;
  int n = 0;
  double mean_u = 0, mean_v = 0, mean_mag = 0, rms_u = 0, rms_v = 0;
};

/// RMS error of fitted (a, b) against the truth per segment.
struct AbError {
  std::string segment;
  std::string estimator;  ///< "grid" or "joint"
  int n = 0;
  double rms_deg = 0;     ///< sqrt(mean((a - a_t)^2 + (b - b_t)^2)), deg
};

struct RunOptions {
  std::string truth_file;     ///< overrides the config's inputs.truth
  ProgressCallback progress;  ///< none: silent
  /// Threads loading and reducing stations (0: the hardware's, 1: serial);
  /// results do not depend on it.
  int threads = 0;
  /// Reprocess every cast for the corrected profiles (corrected.nc); false
  /// skips that stage (studies that need only the fits).
  bool profiles = true;
};

/// Everything a run produced.
struct CruiseResult {
  CruiseConfig config;
  std::vector<StationResult> stations;
  std::vector<Table1Row> table1;
  std::vector<AbError> ab_errors;
  /// Wall time per stage, s (read and reduce: summed over stations and
  /// threads; load_reduce: their wall time).
  std::map<std::string, double> timings_s;
  JointFitResult joint;                     ///< the joint fit's summary
  /// The virtual casts' correlation estimated at the first joint fit, with
  /// which the fits saw them decorrelated (identity, with a note, where not).
  CastCorrelation cast_correlation;
  /// Per segment (reduction.oscillation_harmonics auto): its stations'
  /// pooled second harmonic and whether the run took the evidence with it
  /// regressed (docs/design.md §3); empty in the other modes.
  std::vector<SecondHarmonicPool> second_harmonic;
  /// The same for the up head's own compass, per segment, where the heads
  /// are fitted separately (inputs.ladcp.up_compass: own); empty elsewhere.
  std::vector<SecondHarmonicPool> up_second_harmonic;
  JointFitResult joint_constant;
  bool hard_iron_done = false;
  std::string hard_iron_note;               ///< why the physical fit did not run
  HardIronFitResult hard_iron;              ///< one field per segment
  HardIronWalkResult hard_iron_walk;        ///< per-station fields (the walk)
  ModelChoice choice;                       ///< the cards and the model choice
  /// Fraction of stations whose truth lies inside the joint fit's 95% ellipse
  /// (NaN without truth).
  double joint_coverage95 = NAN;
  /// The same for the hard-iron walk's field (b_f, b_r) against a simulated
  /// spurious field (NaN without one, or without the walk).
  double hard_iron_coverage95 = NAN;
  /// The same for the recommended model's first harmonic (best_a/b against
  /// the truth's first harmonic; NaN without a model choice).
  double recommended_coverage95 = NAN;
  int joint_coverage_stations = 0;      ///< stations behind joint_coverage95
  int hard_iron_coverage_stations = 0;  ///< stations behind hard_iron_coverage95
  int recommended_coverage_stations = 0;  ///< stations behind recommended_coverage95
  std::vector<std::string> warnings;
  bool has_truth = false;
  /// Which evidence the run uses (said at its start), e.g. that there is no
  /// SADCP and the heading-oscillation evidence was switched on.
  std::vector<std::string> evidence_notes;
  /// Stations fitted that each source pinned (keys as StationResult::evidence).
  std::map<std::string, int> evidence_counts;
  bool dual_head = false;           ///< the two heads' compasses fitted separately
  DualHeadFitResult dual_head_fit;  ///< their fit (mounting azimuth per segment)
  /// Dual-head runs: each head's hard-iron field per segment, fitted on its
  /// own evidence (fitDualHeadHardIron, docs/design.md §14); the down
  /// head's is then also the `hard_iron_*` of its stations.
  bool dual_hard_iron_done = false;
  DualHeadHardIronResult dual_hard_iron;
  /// Fraction of stations whose up head's true (a, b) lies inside its 95%
  /// ellipse (NaN without an up head's truth), and how many stations.
  double up_joint_coverage95 = NAN;
  int up_joint_coverage_stations = 0;
  int skipped() const;
  /// Some hard-iron field was fitted (one compass, or each head's of a dual-head run).
  bool hasHardIron() const { return hard_iron_done || dual_hard_iron_done; }
};

/// A station's hard-iron field (nT, package forward and starboard, with its
/// sigmas and their correlation): its own from the walk, else its
/// segment's; NaN throughout where the hard-iron fit gave it none.
struct StationHardIronField {
  bool ok = false;
  double bf_nT = NAN, br_nT = NAN, bf_sd_nT = NAN, br_sd_nT = NAN, rho = NAN;
  std::string note;  ///< why the field or its sigmas are NaN (the fit's note)
};
StationHardIronField stationHardIronField(const CruiseResult& result, const StationResult& st);
/// The same for the up head of a dual-head run (its segment's field from
/// the two-head physical fit; NaN throughout without one).
StationHardIronField stationUpHardIronField(const CruiseResult& result, const StationResult& st);

/// The station's hard-iron correction C = asin((b_r cos θ + b_f sin θ)/H)
/// from that field and its H; false (and *model untouched) where there is no
/// field, no H, or the field reaches H.
bool stationHardIronModel(const CruiseResult& result, const StationResult& st,
                          HeadingModel* model);
/// The up head's hard-iron correction from stationUpHardIronField, likewise.
bool stationUpHardIronModel(const CruiseResult& result, const StationResult& st,
                            HeadingModel* model);

/// The joint fits' view of a station: its fitted casts, the grid's start
/// (or its oscillation estimate without one) and its heading-oscillation
/// evidence; the model choice's refits use the same (docs/design.md §12).
JointStation stationJointStation(const StationResult& s, const CruiseConfig& c);

/// The station's virtual casts that enter the fits (the config's fit list,
/// those with SADCP; empty without SADCP).
std::vector<const VirtualCast*> stationFitCasts(const StationResult& st, const CruiseConfig& config);

/// Does the config fit each head's compass separately (head both, up_compass own)?
bool fitsHeadsSeparately(const CruiseConfig& config);

/// The dual-head fit (docs/design.md §14) of the stations in the joint fit:
/// replaces their `joint` by the down head's own result, fills `up_joint`,
/// result->dual_head_fit and the warnings.
void fitBothCompasses(CruiseResult* result);

/// The physical model per head of a dual-head run (docs/design.md §14):
/// each head's hard-iron field per segment (fitDualHeadHardIron) from the
/// stations in the joint fit that have H; fills result->dual_hard_iron and
/// the warnings, or says in result->hard_iron_note why it did not run.
void fitBothHardIron(CruiseResult* result);

/// Before the fits: where SADCP is missing, switch on the heading-oscillation
/// evidence (result->config.joint) and say so in result->evidence_notes.
void chooseEvidence(CruiseResult* result);

/// Table 1's companions for the up head of a dual-head run with truth: the
/// RMS error of its own (a, b) ("up_joint") and of the down head's taken for
/// it ("up_as_down"), appended to result->ab_errors for one segment.
void addUpHeadErrors(CruiseResult* result, int segment, const std::string& name);

/// Is the truth offset (dx, dy) inside the fit's 95% ellipse?  (false when
/// its covariance is not positive definite)
bool inside95(double dx, double dy, const JointStationFit& fit);

/// Each fitted station's `evidence` (and a note on a station that only the
/// prior carries), and result->evidence_counts.
void describeEvidence(CruiseResult* result);

/// The run's text on the evidence: the notes, the counts per source, and
/// (dual-head) the mounting azimuths and each head's correction with sigma.
std::string formatEvidence(const CruiseResult& result);

/// Run the whole pipeline.  Throws std::runtime_error (naming the file) for
/// unreadable inputs; a station that cannot be used is skipped with a reason.
CruiseResult runCruise(const CruiseConfig& config, const RunOptions& options);

/// Table 1 for a set of station results (fills result->table1, ab_errors).
void computeTable1(CruiseResult* result);

/// Write the outputs (stations.csv, table1.csv, summary.json, ...) as a set:
/// into a staging folder beside `folder`, then swapped into its place, so a
/// failed run leaves an earlier run's outputs intact (never a mix).  Other
/// files in the folder (not outputs of a run) are carried over.
void writeRunOutputs(const CruiseResult& result, const std::string& folder);

/// Throw ConfigError unless folder may receive a run's outputs: it must not
/// hold any of the run's inputs (a second run would read its own outputs)
/// and must not be a file.  writeRunOutputs checks it; the CLI also checks
/// it before any work starts.
void checkOutputFolder(const CruiseConfig& config, const std::string& folder);

/// corrected.nc: per station the virtual casts (SADCP, LADCP uncorrected and
/// joint-corrected) and the corrected upper-ocean profile (CF-style netCDF,
/// temporary file + rename).
void writeCorrectedNetcdf(const CruiseResult& result, const std::string& path);

/// Per-station text: virtual casts, SADCP and LADCP velocities, misfits of
/// each model, fitted parameters with uncertainties (for small cruises).
std::string formatStationReport(const CruiseResult& result);

/// Table 1 as text (the paper's layout, mean cast; then down and up).
std::string formatTable1(const CruiseResult& result);

/// The run's note on exports.csv's LADCPproc -c terms where the stations'
/// PD0 files are not in earth coordinates ("" where all are, or the run
/// read none): LADCPproc applies -c only to earth-coordinate data, so the
/// files are to be corrected with `compasscal apply`.
std::string formatExportsNote(const CruiseResult& result);

}  // namespace compasscal
