// compasscal: the deviation card fitted to the virtual casts (docs/design.md
// §11).  Two cards, each first with one parameter vector per compass segment
// and then with a vector of its own per station (the joint fit's random
// walk, joint_fit.h):
//
//   physical: p = (c deg, b_f nT, b_r nT, sd, so), the exact error of
//             M = (I + S) h + b against each station's H (deviation_card.h),
//             only what the headings identify;
//   five-term: p = (c, a, b, a2, b2) deg,
//             C = c + a cos θ + b sin θ + a2 cos 2θ + b2 sin 2θ, where no
//             magnetic model gives H.
//
// This header knows no Ceres and no file format.
#pragma once

#include <array>
#include <functional>
#include <cmath>
#include <string>
#include <vector>

#include "compasscal/core/heading_model.h"
#include "compasscal/solvers/joint_fit.h"
#include "compasscal/solvers/robust_loss.h"

namespace compasscal {

enum class CardKind { kPhysical, kFiveTerm };
/// "deviation_card" or "five_term".
const char* cardKindName(CardKind kind);
/// Name and unit of parameter i (0..4), e.g. "bf_nT", "a2_deg".
const char* cardParameterName(CardKind kind, int i);

/// Settings (config section model.card).  The walk steps are per
/// sqrt(day) (or per station with model.joint.step: station).
struct DeviationCardSettings {
  bool enabled = true;
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_cm_s = 5.0;  ///< cm/s, > 0
  int max_iterations = 100;
  bool walk = true;              ///< then a card of its own per station
  double walk_const_deg = 0.3;           ///< c (both cards), deg
  double walk_hard_iron_nT = 300;        ///< b_f, b_r (physical), nT
  double walk_soft_iron = 0.002;         ///< sd, so (physical), dimensionless
  double walk_first_harmonic_deg = 3;    ///< a, b (five-term), deg
  double walk_second_harmonic_deg = 0.3; ///< a2, b2 (five-term), deg
  /// The walk's drift prior (a steady change per segment), in walk steps
  /// per day: sigma_g,i = drift_steps_per_day * walk_i; 0: no drift.
  double drift_steps_per_day = 0;
  /// The weak prior towards zero, in walk steps: sigma_0,i = zero_steps * walk_i.
  double zero_steps = 300;

  /// Every value in its range: false, with the reason in *error, if not.
  bool IsValid(std::string* error) const;
};

/// Parameters with covariance in physical units; NaN covariance (with a
/// note) where it could not be computed.
struct CardEstimate {
  std::array<double, 5> p{{0, 0, 0, 0, 0}};
  std::array<double, 25> cov;  ///< row-major, NaN when not computable
  bool cov_ok = false;
  CardEstimate() { cov.fill(NAN); }
  double sd(int i) const { return cov_ok ? std::sqrt(cov[i * 5 + i]) : NAN; }
};

struct CardSegmentFit {
  int stations = 0;
  double noise_scale = NAN;  ///< sqrt(chi^2 / (m - 5)) of the segment's misfits; its covariance scaled by its square
  CardEstimate estimate;
  std::string note;
};

struct DeviationCardFit {
  CardKind kind = CardKind::kPhysical;
  std::vector<CardSegmentFit> segment;  ///< per segment
  bool converged = false;               ///< the per-segment solve
  std::string termination;
  double noise_scale = 1;  ///< sqrt(chi^2 / (m - 5 * segments)) over the cruise (each segment's covariance is scaled by its own, CardSegmentFit)
  int iterations = 0;
  bool walk_done = false;
  JointFitResult walk;                 ///< the random walk (fitted units)
  std::vector<CardEstimate> station;   ///< per input station: its own (walk) or its segment's
  double seconds = 0;
};

/// Fit the card.  stations as for the joint fit (time order; H_nT > 0 for
/// the physical card), start one vector per segment in physical units
/// (e.g. c = 0, the hard-iron field, no soft iron).  walk_base gives the
/// joint fit's settings that the walk shares (step, tolerance, covariance
/// method); its q, priors and loss are replaced by the card's.
DeviationCardFit fitDeviationCard(const std::vector<JointStation>& stations, int segments,
                                  CardKind kind, const std::vector<std::array<double, 5>>& start,
                                  const DeviationCardSettings& settings,
                                  const JointFitSettings& walk_base);

/// Only the walk, started at a card per station (physical units, one per
/// station): a warm start for refits of subsets (cross-validation).
DeviationCardFit fitDeviationCardWalk(const std::vector<JointStation>& stations, CardKind kind,
                                      const std::vector<std::array<double, 5>>& station_start,
                                      const DeviationCardSettings& settings,
                                      const JointFitSettings& walk_base);

/// The heading model of physical parameters p (H_nT for the physical card).
HeadingModel cardModel(CardKind kind, const std::array<double, 5>& p, double H_nT);

/// A correction C(θ) as its harmonics over uniformly sampled measured
/// headings: h = (c0, a, b, a2, b2) deg with
/// C ~ c0 + a cos θ + b sin θ + a2 cos 2θ + b2 sin 2θ + higher orders, and
/// their covariance propagated linearly from the parameters' (numerical
/// derivatives); cov NaN (cov_ok false) without a parameter covariance.
struct CorrectionHarmonics {
  std::array<double, 5> h{{0, 0, 0, 0, 0}};
  std::array<double, 25> cov;
  bool cov_ok = false;
  CorrectionHarmonics() { cov.fill(NAN); }
  double sd(int i) const { return cov_ok ? std::sqrt(cov[i * 5 + i]) : NAN; }
};
/// Harmonics of model(p) (any five-parameter family) at the estimate e.
CorrectionHarmonics correctionHarmonics(
    const std::function<HeadingModel(const std::array<double, 5>&)>& model,
    const CardEstimate& e);

}  // namespace compasscal
