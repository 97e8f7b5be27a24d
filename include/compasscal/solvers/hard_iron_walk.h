// compasscal: the hard-iron field as a slow random walk (docs/design.md §4's "slow
// random walk in nT"): a spurious field (b_f forward, b_r starboard, nT,
// package coordinates) of its own per station, its steps between
// consecutive stations of one compass segment penalised as a random walk in
// nT per sqrt(day), optionally with a steady drift per segment in nT per
// day; each station's heading error the exact hard-iron form
// C(theta) = asin((b_r cos theta + b_f sin theta)/H_k).  The same machinery
// as the joint fit (joint_fit.h), in the field's own units.  This header
// knows no Ceres and no file format.
#pragma once

#include <string>
#include <vector>

#include "compasscal/reduce/virtual_cast.h"
#include "compasscal/solvers/joint_fit.h"
#include "compasscal/solvers/robust_loss.h"

namespace compasscal {

/// Settings of the walk (config model.hard_iron; its step and covariance
/// method follow model.joint).
struct HardIronWalkSettings {
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_cm_s = 5.0;           ///< cm/s, > 0
  /// Random-walk step, nT per sqrt(day) (per station with step kStation),
  /// > 0 unless walk_auto.  Config `walk_nT_per_sqrt_day`, default 300.
  double walk_nT_per_sqrt_day = 300;
  /// Choose the walk per segment by its evidence among the candidates and
  /// marginalise the covariances over it (config `walk_nT_per_sqrt_day:
  /// auto`, the default; JointFitSettings::auto_q, docs/design.md §4.3).
  bool walk_auto = true;
  std::vector<double> walk_candidates_nT{30, 100, 300, 1000, 3000, 10000};  ///< each > 0, log-spaced
  /// Use each station's heading-oscillation evidence, through the exact first
  /// harmonic of its field (config model.joint.heading_oscillation).
  bool heading_oscillation = true;
  /// Candidates for a factor on that evidence's stated sigmas, chosen with
  /// the walk's step (JointFitSettings::oscillation_sigma_factors, whose
  /// default ladder it has); {1}: as stated.
  std::vector<double> oscillation_sigma_factors = defaultOscillationSigmaFactors();
  /// That evidence's scatter about the walk as a floor on its sigmas in the
  /// covariance (JointFitSettings::oscillation_scatter_floor).
  bool oscillation_scatter_floor = true;
  WalkStep step = WalkStep::kDay;
  double zero_prior_nT = 50000;           ///< sigma of the weak prior towards zero, nT, > 0
  /// > 0: the walk drifts by a steady change of the field per segment, with
  /// a weak prior of this sigma, nT per day (per station with kStation);
  /// 0: no drift.  Config `drift_nT_per_day`, default 10000 (1000 until
  /// 2026-12-15 held the 18-station kn9710's true 6400 nT/day at 6 sigma:
  /// docs/design.md §4).
  double drift_nT_per_day = 10000;
  int max_iterations = 200;               ///< >= 1
  double function_tolerance = 1e-7;       ///< in (0, 1)
  bool scale_by_noise = true;             ///< rescale sigma_v by the fitted noise level
  CovarianceMethod covariance = CovarianceMethod::kTridiagonal;
  /// A segment whose walk ends with a station's field at the edge of the
  /// model's domain (|sin C| >= 0.995 at one of its readings: a heading
  /// error near 90 deg) is reported not identifiable, its fields NaN with
  /// the note (its Gaussian ellipse does not hold there).  false: the
  /// fields as the solve ended (the model choice's refits, which score
  /// the predictions, not the ellipses).
  bool edge_not_identifiable = true;

  /// Every value in its range: false, with the reason in *error, if not.
  bool IsValid(std::string* error) const;
};

/// One station as the walk sees it.
struct HardIronWalkStation {
  int segment = 0;                        ///< compass segment index, >= 0
  double time_days = 0;                   ///< cast start, days (any origin)
  std::vector<const VirtualCast*> casts;  ///< usable virtual casts (>= 1)
  double H_nT = 0;                        ///< Earth's horizontal field, nT, > 0
  /// Starting field, nT (e.g. the segment's fit), with |b| < H.
  double start_bf_nT = 0, start_br_nT = 0;
  /// The heading-oscillation evidence about the first harmonic (a, b), deg
  /// (JointStation's fields of the same names).
  bool has_oscillation = false;
  double osc_a_deg = 0, osc_b_deg = 0;
  double osc_info[3] = {0, 0, 0};
  /// casts' headings prepared once (null: the fit prepares them)
  std::shared_ptr<const StationHeadings> headings = nullptr;
};

/// A station's field; sigmas NaN (with a note) where the covariance could
/// not be computed.
struct HardIronWalkStationFit {
  double bf_nT = 0, br_nT = 0;
  double bf_sd_nT = NAN, br_sd_nT = NAN, rho = NAN;
  std::string note;
  /// Where the solve ended, nT, also where the field is reported NaN
  /// (edge_not_identifiable): a start for refits of subsets.
  double end_bf_nT = NAN, end_br_nT = NAN;
};

/// A segment's drift of the field, nT per day (with step kStation the
/// walk's drift per station times the segment's stations per day).
struct HardIronWalkDrift {
  int segment = 0;
  double bf_nT_per_day = 0, br_nT_per_day = 0;
  double bf_sd_nT_per_day = NAN, br_sd_nT_per_day = NAN, rho = NAN;
};

struct HardIronWalkResult {
  std::vector<HardIronWalkStationFit> station;  ///< in the order given
  std::vector<HardIronWalkDrift> drift;         ///< per segment, when drift_nT_per_day > 0
  bool converged = false;
  std::string termination;                      ///< Ceres' termination type and message
  int iterations = 0;
  double noise_scale = 1;                       ///< sigma_v multiplied by this
  double walk_nT_per_sqrt_day = 0;              ///< the walk used (of the largest segment)
  std::vector<double> walk_curve_nT;            ///< walk_auto: the candidates
  /// Per run of chained stations: the walk used, each candidate's evidence
  /// and weight, and whether the field is identifiable there.
  std::vector<JointSegmentStep> segment_step;
  double seconds = 0;                           ///< wall s
};

/// Fit the walk.  Stations must be in time order.  Throws
/// std::invalid_argument for invalid settings or a station without H.
HardIronWalkResult fitHardIronWalk(const std::vector<HardIronWalkStation>& stations,
                                   const HardIronWalkSettings& settings);

}  // namespace compasscal
