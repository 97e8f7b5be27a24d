// compasscal: the joint fit of a dual-head LADCP's two compasses
// (docs/design.md §14).  Each head h (0 = down, 1 = up) of station k has its
// own sinusoid x_kh = (a_kh, b_kh) in degrees, C_h(θ) = a cos θ + b sin θ at
// that head's own measured heading; the mounting azimuth mu_g between the
// heads is fitted per compass segment.  Residual blocks:
//   - SADCP comparison (stations with it): r_v = (V_v(x_k0, x_k1) - S_v)/(s σ_v),
//     every contributing ensemble turned by its own head's correction;
//   - heading oscillation per head: r = L^T (x_kh - x_osc), L L^T its information;
//   - compass comparison per heading bin:
//       r = (d_bin - mu_g - C_0(θ0) + C_1(θ0 + mu_g)) / (s_c σ_bin),
//     d_bin the bin's mean up - down heading, C_h through the bin's mean
//     cos/sin of the down heading (exact bin means for the sinusoid; the up
//     head's error at θ0 + mu instead of its measured heading is a
//     second-order difference), under a Huber loss;
//   - random walk per head between consecutive stations of a segment,
//     (x_{k+1,h} - x_kh)/(q_g sqrt(dt)), and the weak prior x_kh/σ_0, q_g
//     the segment's step (DualHeadSettings::segment_walk: marginalised over
//     its candidates).
// The noise scales s (SADCP) and s_c (comparison) are fitted as
// chi^2/(m - p_eff) of their own residuals; covariances are the blocks of the
// inverse Gauss-Newton Hessian (loss applied) at the solution.  This header
// knows no Ceres and no file format.
#pragma once

#include <string>
#include <vector>

#include "compasscal/solvers/joint_fit.h"
#include "compasscal/reduce/compass_pairs.h"
#include "compasscal/reduce/virtual_cast.h"

namespace compasscal {

/// One head's heading-oscillation evidence (cast_reduction.h).
struct HeadEvidence {
  bool ok = false;
  double a_deg = 0, b_deg = 0;       ///< its own estimate
  double info[3] = {0, 0, 0};        ///< information (aa, ab, bb), 1/deg^2
};

/// One station as the dual-head fit sees it.
struct DualHeadStation {
  int segment = 0;                       ///< compass segment index (0-based)
  double time_days = 0;                  ///< cast start, days
  /// Virtual casts with SADCP (may be empty); their contributors carry
  /// VirtualCast::second_count of the up head.
  std::vector<const VirtualCast*> casts;
  HeadEvidence oscillation[2];           ///< per head
  std::vector<CompassPairBin> comparison;///< bins of the compass comparison (may be empty)
  double start_deg[2][2] = {{0, 0}, {0, 0}};  ///< starting (a, b) per head
};

/// Settings: the joint fit's (loss, q, step, zero prior, iterations,
/// tolerance, noise scaling) plus the comparison's own.
struct DualHeadSettings {
  JointFitSettings joint;
  /// Floor added in quadrature to a bin's standard error, deg (> 0): what
  /// the sinusoid cannot describe (second harmonics, timing) in one bin.
  double comparison_floor_deg = 0.5;
  /// Huber scale of a bin's residual, in units of its sigma (> 0).
  double comparison_loss_sigmas = 2.0;
  /// Bins with fewer pairs are not used (>= 1).
  int comparison_min_pairs = 5;

  /// One segment's random walk, from the single-model fit's evidence
  /// (JointSegmentStep: its candidates' weights; docs/design.md §14): the
  /// fit uses the most probable step and marginalises each station's
  /// covariance over the candidates (the mixture of the Gaussian posteriors
  /// given q, about the most probable one's mean), as the single-model fit
  /// does (§4.3).
  struct SegmentWalk {
    std::vector<double> q_deg;   ///< candidate steps, deg per sqrt(day) (or per station), > 0
    std::vector<double> weight;  ///< their posterior probabilities (>= 0, not all 0), same size
    /// Factor on the heading-oscillation evidence's stated sigmas (> 0), both heads.
    double oscillation_sigma_factor = 1;
  };
  /// Per segment index; empty (or a segment beyond it): joint.q_deg, no
  /// marginalising, factor 1.
  std::vector<SegmentWalk> segment_walk;

  /// Every value in its range (the joint settings' too): false, with the
  /// reason in *error, if not.
  bool IsValid(std::string* error) const;
};

/// A segment's fitted mounting azimuth (up minus down heading), deg.
struct MountingFit {
  int segment = 0;
  bool fitted = false;     ///< some station of the segment had a comparison
  double deg = 0, sd_deg = NAN;
};

/// The result.  station[h][k]: head h of station k.
struct DualHeadFitResult {
  std::vector<JointStationFit> head[2];
  std::vector<MountingFit> mounting;   ///< per segment index
  bool converged = false;
  std::string termination;
  int iterations = 0;
  double noise_scale = 1;              ///< s of the SADCP residuals
  double comparison_scale = 1;         ///< s_c of the comparison residuals
  /// Per segment index: the walk's step used, deg per sqrt(day) (or per
  /// station), and whether the covariances were marginalised over the
  /// segment's candidate steps (DualHeadSettings::segment_walk).
  std::vector<double> segment_q_deg;
  std::vector<bool> marginalised;
  int sadcp_residuals = 0, comparison_residuals = 0;
  double effective_parameters = 0;     ///< p_eff of the SADCP and comparison rows
  double seconds = 0;
};

/// Fit both heads of every station.  Stations in time order; segments
/// 0..segments-1.  Throws std::invalid_argument for invalid settings; never
/// throws for bad numbers: a station whose SADCP
/// misfit is not finite at its start must have been left without casts by
/// the caller (see jointFitUsable).
DualHeadFitResult fitDualHead(const std::vector<DualHeadStation>& stations, int segments,
                              const DualHeadSettings& settings);

}  // namespace compasscal
