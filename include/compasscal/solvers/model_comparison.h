// compasscal: model choice by the data (docs/design.md §12).  Each candidate
// heading model is refitted K times, each time without one fold of stations
// (station k of a segment in fold k mod K); a held-out station's parameters
// are the linear interpolation in time between its nearest fitted
// neighbours of the same segment (the posterior mean of a random walk, or
// of one that drifts, between two of its points; the nearest neighbour at a
// segment's end); its virtual-cast misfits under that model are scored with
// the fits' robust loss.  By default the simplest model within one standard
// error of the lowest summed score of a segment is recommended for it
// (ChoiceRule): the cross-validated misfit penalises a model's complexity by
// what it costs in prediction, and the rule keeps a richer model from
// winning by the cross-validation's own scatter.  This header knows no Ceres.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "compasscal/core/enum_names.h"
#include "compasscal/core/heading_model.h"
#include "compasscal/solvers/joint_fit.h"

namespace compasscal {

/// One candidate's fit of a set of stations: per station its parameter
/// vector (physical units; interpolated for held-out stations).
struct CandidateFit {
  bool ok = false;
  std::string note;  ///< why not
  std::vector<std::vector<double>> params;
};

/// A candidate model: how to fit it to a subset of the stations and what
/// heading model a parameter vector means at a station with field H_nT.
struct ModelCandidate {
  std::string name;  ///< e.g. "constant", "sinusoid", "hard_iron", "deviation_card", "five_term"
  std::function<CandidateFit(const std::vector<JointStation>& train)> fit;
  std::function<HeadingModel(const std::vector<double>& params, double H_nT)> model;
  /// Its parameters per station (constant 1, sinusoid and hard iron 2,
  /// cards 5): the complexity order of the one-standard-error rule.
  int parameters_per_station = 2;
  /// Per segment (empty: every segment may recommend it): why the candidate
  /// may not be recommended there although it is scored and compared, e.g.
  /// "not converged" (its full-data fit did not), "not identifiable"; "" where
  /// it may.  The rule is then applied among the others (SegmentComparison).
  std::vector<std::string> set_aside = {};
  /// Per segment (empty: none known): why the candidate has no fit there at
  /// all (e.g. its not-identifiable reason), said in its score's note when
  /// no station of the segment is scored.
  std::vector<std::string> not_fitted = {};
};

struct ModelScore {
  std::string model;
  bool ok = false;       ///< every fold's fit gave parameters
  std::string note;      ///< why not
  double cv = NAN;       ///< summed held-out robust misfit (sigma units squared)
  double delta = NAN;    ///< cv - the segment's lowest cv
  double delta_se = NAN; ///< standard error of delta over the segment's stations
  int stations = 0;      ///< held-out stations scored
};

struct SegmentComparison {
  int segment = 0;
  std::vector<ModelScore> score;  ///< in candidate order
  int best = -1;                  ///< index of the recommended candidate (-1: none)
  int lowest = -1;                ///< index of the lowest cross-validated score (-1: none)
  /// The rule's choice among all candidates where it was set aside
  /// (ModelCandidate::set_aside) and `best` is the rule applied among the
  /// rest; -1 where the rule's choice stands (then best is it).
  int set_aside = -1;
  std::string set_aside_why;      ///< the set-aside candidate's reason ("" where none)
};

/// How the recommended model is chosen from the cross-validated scores
/// (docs/design.md §12): "lowest" the lowest summed score; "one_se" the
/// simplest candidate (fewest parameters per station; among equals the
/// lower score) whose score exceeds the lowest by at most one standard
/// error of the difference (Breiman's one-standard-error rule: a richer
/// model must beat the simpler one by more than the cross-validation's
/// own scatter); a model of one parameter per station (no heading
/// dependence) only where its score is the lowest.
enum class ChoiceRule { kLowest, kOneStandardError };
const std::vector<EnumName<ChoiceRule>>& enumNames(ChoiceRule);

/// What a held-out station's score measures (docs/design.md §12): its
/// virtual casts' misfit to the SADCP, or, on a cruise without SADCP, its
/// heading-oscillation evidence's misfit to the model's first harmonic
/// (Mahalanobis distance in its information, under Huber at
/// kOscillationScoreSigmas).  A station without that evidence is not scored.
enum class HeldOutEvidence { kSadcp, kOscillation };
const std::vector<EnumName<HeldOutEvidence>>& enumNames(HeldOutEvidence);

/// Huber scale of the oscillation score, in sigmas of the evidence.
constexpr double kOscillationScoreSigmas = 2.0;

struct ComparisonSettings {
  bool enabled = true;
  /// Set by the run, not the config: the oscillation where no station has SADCP.
  HeldOutEvidence scored_on = HeldOutEvidence::kSadcp;
  int folds = 5;                 ///< K >= 2 (fewer stations: leave one out)
  double loss_scale_cm_s = 5.0;  ///< Huber scale of the score, cm/s, > 0
  ChoiceRule rule = ChoiceRule::kOneStandardError;
  /// Threads for the candidates' fold refits (0: the hardware's, 1: serial,
  /// in order); the scores do not depend on it (each refit is independent).
  int threads = 0;

  /// Are the settings usable? false, with the reason in *error (may be
  /// null), if not: folds >= 2, loss_scale_cm_s > 0, threads >= 0.
  bool IsValid(std::string* error) const;
};

/// Called after each (candidate, fold) refit with how many of them are done
/// and how many there are, from one thread at a time.
using RefitProgress = std::function<void(int done, int total)>;

/// Compare the candidates on the stations (time order; their segment
/// indices in [0, segments)).  The candidates' fit functions are called
/// concurrently (settings.threads) and must not share mutable state;
/// `progress` (may be empty) hears of each refit.  Throws
/// std::invalid_argument for invalid settings.
std::vector<SegmentComparison> compareModels(const std::vector<JointStation>& stations,
                                             int segments,
                                             const std::vector<ModelCandidate>& candidates,
                                             const ComparisonSettings& settings,
                                             const RefitProgress& progress = nullptr);

}  // namespace compasscal
