// compasscal: the deviation cards of a run and the model the data choose
// (docs/design.md §12).  After the joint and the hard-iron fits, the
// physical card (where H is known) and the five-term card are fitted, every
// model is cross-validated over stations (model_comparison.h), and each
// segment's stations get the correction of the model its rule recommends
// (the simplest within one standard error of the lowest held-out misfit,
// among the models whose full fit converged and is identifiable there).
#pragma once

#include <string>
#include <vector>

#include "compasscal/app/run_progress.h"
#include "compasscal/core/heading_model.h"
#include "compasscal/solvers/deviation_card_fit.h"
#include "compasscal/solvers/model_comparison.h"

namespace compasscal {

struct CruiseConfig;
struct CruiseResult;
struct StationResult;

/// A station's correction by one model, as harmonics of C(θ) with their
/// sigmas (deg; NaN where not computable): c0 the mean, (a, b) the first
/// harmonic (correlation rho), (a2, b2) the second.
struct ModelCorrection {
  bool ok = false;
  std::string model;     ///< candidate name
  HeadingModel heading;  ///< the exact correction (of the down head, in a dual-head run)
  /// A dual-head run whose heads are fitted separately: the up head's own
  /// correction (the sinusoid's up_joint).  stationCorrection sets it for
  /// the sinusoid only (the constant and the cards have no fit per head:
  /// per_head false, `heading` would turn both heads); the recommended
  /// correction (StationResult::best) of such a run always has it, the up
  /// head's own sinusoid where its model has none.
  bool per_head = false;
  HeadingModel up_heading;
  double const_deg = NAN, const_sd_deg = NAN;
  double a_deg = NAN, b_deg = NAN, sa_deg = NAN, sb_deg = NAN, rho = NAN;
  double a2_deg = NAN, b2_deg = NAN, a2_sd_deg = NAN, b2_sd_deg = NAN;
};

/// What the model choice produced for a run.
struct ModelChoice {
  bool done = false;
  std::string note;                         ///< why not, or what was left out
  bool card_done = false, five_term_done = false;
  DeviationCardFit card, five_term;         ///< station estimates in input order
  std::vector<std::string> candidates;      ///< names, in comparison order
  /// What the held-out stations were scored on (the oscillation evidence
  /// where no station has SADCP; solvers/model_comparison.h).
  HeldOutEvidence scored_on = HeldOutEvidence::kSadcp;
  std::vector<SegmentComparison> comparison;  ///< per segment
  std::vector<std::string> recommended;     ///< per segment ("" when none)
  /// per segment: why the rule's choice was set aside, the rule then
  /// choosing among the others ("not converged", "not identifiable"; ""
  /// where it stands)
  std::vector<std::string> set_aside;
  bool recommended_converged = true;        ///< every recommended model's solve converged
  double seconds = 0;
};

/// Fit the cards, compare the models, set every station's recommended
/// correction (StationResult::best) and result->choice; `progress` (may be
/// empty) hears of each cross-validation refit (stage "model choice").
void chooseModels(const CruiseConfig& config, CruiseResult* result,
                  const ProgressCallback& progress = nullptr);

/// The station's correction by the named model ("constant", "sinusoid",
/// "hard_iron", "deviation_card", "five_term"); ok false where that model
/// gave the station none.  with_sigmas false: the harmonics only (sigmas
/// NaN for the physical models and the cards, whose propagation costs ten
/// more evaluations of the exact shape).
ModelCorrection stationCorrection(const CruiseResult& result, const StationResult& station,
                                  const std::string& model, bool with_sigmas = true);

/// Why a card has no estimate in segment g: its per-segment note (e.g.
/// "not identifiable: 4 stations, ..."), else its walk's not-identifiable
/// reason; "" where neither says anything.
std::string cardSegmentNote(const DeviationCardFit& card, int segment);

/// The model comparison as text (one block per segment).
std::string formatModelComparison(const CruiseResult& result);

}  // namespace compasscal
