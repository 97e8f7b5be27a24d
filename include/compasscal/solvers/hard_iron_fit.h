// compasscal: the physical fit (docs/design.md §4): one spurious magnetic field
// (b_f forward, b_r starboard, nT, package coordinates) per compass segment,
// fitted jointly to every station of the segment with the Earth's horizontal
// field H_k of each station from the magnetic model.  The heading error is
// the exact hard-iron form C(theta) = asin((b_r cos theta + b_f sin theta)/H_k),
// so corrections that grow towards the magnetic pole come from one field
// (paper §5, Fig. 20).  This header knows no Ceres and no file format.
#pragma once

#include <string>
#include <vector>

#include "compasscal/reduce/virtual_cast.h"
#include "compasscal/solvers/dual_head_fit.h"
#include "compasscal/solvers/robust_loss.h"
#include "compasscal/solvers/station_headings.h"

namespace compasscal {

/// Settings of the one-field-per-segment fit (config model.hard_iron).
struct HardIronFitSettings {
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_cm_s = 5.0;  ///< cm/s, > 0
  int max_iterations = 100;      ///< >= 1

  /// Every value in its range: false, with the reason in *error, if not.
  bool IsValid(std::string* error) const;
};

/// One station as the physical fit sees it.
struct HardIronStation {
  int segment = 0;                        ///< compass segment index, >= 0
  double H_nT = 0;                        ///< Earth's horizontal field, > 0
  std::vector<const VirtualCast*> casts;  ///< usable virtual casts (>= 1)
  /// casts' headings prepared once (null: the fit prepares them)
  std::shared_ptr<const StationHeadings> headings = nullptr;
};

/// The fitted field of one segment; sigmas NaN (with a note) where the
/// covariance could not be computed.
struct HardIronSegmentFit {
  int stations = 0;
  /// its own solve (each segment is solved apart) ended without converging
  /// (false where the segment was not fitted)
  bool not_converged = false;
  double bf_nT = 0, br_nT = 0;
  double sbf_nT = NAN, sbr_nT = NAN, rho = NAN;
  std::string note;
};

struct HardIronFitResult {
  std::vector<HardIronSegmentFit> segment;  ///< indexed by segment
  bool converged = false;   ///< every fitted segment's solve converged
  std::string termination;  ///< the first failed segment's termination, or that all converged
  int iterations = 0;       ///< summed over the segments' solves
  double noise_scale = 1;  ///< sqrt(chi^2 / (m - 2 * segments)): covariances scaled by its square
  double seconds = 0;
};

/// Fit one field per segment.  start_bf/start_br (per segment, nT) give the
/// starting point, e.g. from the joint sinusoid (b = b_f/H, a = b_r/H in
/// radians to first order).  A field that reaches |b| >= H at some station
/// is rejected by the solver (the compass would not cover 360 deg).
HardIronFitResult fitHardIron(const std::vector<HardIronStation>& stations, int segments,
                              const std::vector<double>& start_bf_nT,
                              const std::vector<double>& start_br_nT,
                              const HardIronFitSettings& settings);

/// One station of a dual-head LADCP as the two-head physical fit sees it.
struct DualHeadHardIronStation {
  int segment = 0;                        ///< compass segment index, >= 0
  double H_nT = 0;                        ///< Earth's horizontal field, > 0
  /// Virtual casts with SADCP (may be empty); the last second_count
  /// contributors of each are the up head's, each at its own measured heading.
  std::vector<const VirtualCast*> casts;
  HeadEvidence oscillation[2];            ///< each head's heading-oscillation evidence
};

/// Each head's field per segment (head[0] down, head[1] up; the shared
/// convergence, termination, iterations and seconds are in both).
/// noise_scale: the SADCP rows' fitted s, or without SADCP the oscillation
/// rows' (1 with too few of them), applied to those rows before the
/// covariance (so the sigmas need no further scaling).
struct DualHeadHardIronResult {
  HardIronFitResult head[2];
  int sadcp_residuals = 0, oscillation_residuals = 0;
};

/// The physical model per head of a dual-head LADCP (docs/design.md §14):
/// a spurious field (b_f, b_r) in nT per segment and head, C_h(θ) =
/// asin((b_r cos θ + b_f sin θ)/H_k) at that head's own measured heading,
/// fitted to each head's own evidence: the SADCP comparison where present
/// (each contributing ensemble turned exactly by its own head's field, so
/// the heads are fitted together there) and each head's heading-oscillation
/// evidence through the field's exact first harmonic.  The compass
/// comparison is not used (it fixes only the difference of the two heads'
/// errors, which the per-head sinusoid fit uses).  A head is fitted in a
/// segment where the SADCP identifies it (notIdentifiable: >= 3 stations,
/// >= 90 deg of headings) or some station has its oscillation evidence;
/// elsewhere its field is NaN with the reason.  start_bf/start_br[h][g]:
/// the start, nT (e.g. from the per-head sinusoids).
DualHeadHardIronResult fitDualHeadHardIron(const std::vector<DualHeadHardIronStation>& stations,
                                           int segments,
                                           const std::vector<double> start_bf_nT[2],
                                           const std::vector<double> start_br_nT[2],
                                           const HardIronFitSettings& settings);

}  // namespace compasscal
