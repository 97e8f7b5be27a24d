// compasscal: the joint nonlinear least-squares fit of a whole cruise (docs/design.md
// §4, "the heart").  One parameter block x_k = (a_k, b_k) per station, a
// residual block per station with its virtual casts' misfits
// (V_v(x_k) - S_v)/sigma_v under a robust loss, a random-walk smoothness prior
// (x_{k+1} - x_k)/(q sqrt(dt_k)) between consecutive stations of one compass
// segment, and a weak prior x_k/sigma_0 towards zero.  Solved with Ceres
// (sparse normal Cholesky: the normal equations are block tridiagonal).
// This header knows no Ceres and no file format.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "compasscal/core/enum_names.h"
#include "compasscal/reduce/virtual_cast.h"
#include "compasscal/solvers/robust_loss.h"
#include "compasscal/solvers/station_headings.h"

namespace compasscal {

/// The random walk's time step: per sqrt(day) of the cast start times, or
/// one unit per station (config model.joint.step: "day", "station").
enum class WalkStep { kDay, kStation };
const std::vector<EnumName<WalkStep>>& enumNames(WalkStep);

/// Where the joint fit starts: at each JointStation's start_a_deg /
/// start_b_deg (in a run the grid search's solution: "grid") or at zero
/// ("zero").
enum class JointStart { kGrid, kZero };
const std::vector<EnumName<JointStart>>& enumNames(JointStart);

/// How the marginal covariances are computed: "tridiagonal" (the 2x2
/// blocks of the inverse of the Gauss-Newton Hessian J^T J that Ceres
/// evaluates, by the block-tridiagonal recursion, O(n)) or "ceres"
/// (ceres::Covariance, SPARSE_QR: the same blocks, its cost growing as n^2
/// on a chain).
enum class CovarianceMethod { kTridiagonal, kCeres };
const std::vector<EnumName<CovarianceMethod>>& enumNames(CovarianceMethod);

/// The candidate factors on the heading-oscillation evidence's stated
/// sigmas that the walks' evidence chooses among by default: a ladder of
/// factor sqrt 2 from 0.354 to 2 (docs/design.md §4.3).
inline std::vector<double> defaultOscillationSigmaFactors() { return {0.354, 0.5, 0.707, 1, 1.41, 2}; }

/// Settings of the joint fit (config section model.joint).
struct JointFitSettings {
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_cm_s = 5.0;   ///< robust-loss scale of a station's misfit, cm/s, > 0
  /// Choose the random-walk step per segment by its evidence (the marginal
  /// likelihood of the linearised fit) among q_candidates_deg, and
  /// marginalise the covariances over it (docs/design.md §4.3); false: q_deg.
  bool auto_q = true;
  double q_deg = 3.0;             ///< fixed random-walk step, deg per sqrt(day) (or per station)
  WalkStep step = WalkStep::kDay; ///< the walk's time step
  double zero_prior_deg = 90.0;   ///< sigma of the weak prior towards zero, deg, > 0
  JointStart start = JointStart::kGrid;
  /// Estimate the noise level at the starting point (fine when that is the
  /// grid's solution of the same misfits); false, or starting from zero:
  /// after a rough solve.
  bool noise_from_start = true;
  int max_iterations = 200;
  /// Ceres' function tolerance |d cost|/cost of the final solve (parameter
  /// tolerance 1/100 of it), in (0, 1).  At 1e-7 the estimates lie within
  /// 0.01 sigma of the 1e-13 optimum on the simulated cruises
  /// (benchmarks/RESULTS.md); the Kalman/RTS oracle test uses 1e-14.
  double function_tolerance = 1e-7;
  bool scale_by_noise = true;     ///< rescale sigma_v by the fitted noise level
  /// Candidates for auto_q (log-spaced: the evidence's prior is uniform over them).
  std::vector<double> q_candidates_deg{0.5, 1, 2, 4, 8, 16, 32, 64};
  /// With auto_q and beside SADCP: candidates for a factor on the
  /// heading-oscillation evidence's stated sigmas, chosen per segment by the
  /// evidence together with the step and marginalised with it
  /// (docs/design.md §4.3).  Log-spaced, each > 0; {1}: the stated sigmas.
  /// Default defaultOscillationSigmaFactors() since 2026-12-24 ({1} until
  /// then).  Config model.joint.oscillation_sigma_factors.
  std::vector<double> oscillation_sigma_factors = defaultOscillationSigmaFactors();
  /// Beside SADCP: the heading-oscillation rows' scatter about the fit as a
  /// floor on their sigmas in the covariance blocks (the estimates keep the
  /// evidence's factor): where chi^2/(m - p_eff) of a segment's rows exceeds
  /// 1 (with at least 20 degrees of freedom), their sigmas are widened by its
  /// root (docs/design.md §4.3, "The oscillation rows' scatter").  Config
  /// model.joint.oscillation_scatter_floor.
  bool oscillation_scatter_floor = true;
  CovarianceMethod covariance = CovarianceMethod::kTridiagonal;
  /// Add each station's heading-oscillation evidence (docs/design.md §3: the flow
  /// direction past a turning package oscillates by C(theta); LADCP only) as
  /// a residual block: r = L^T (x - x_osc), L L^T its information matrix.
  bool heading_oscillation = true;
  /// > 0: the random walk gets a drift g per compass segment,
  ///   r = (x_{k+1} - x_k - g dt_k)/(q sqrt(dt_k)),
  /// with a weak prior g ~ N(0, drift_prior^2) (parameter units per day, or
  /// per station); 0: no drift (the plain random walk).  Config
  /// model.joint.drift_deg_per_day, default 20: a steady change of (a, b)
  /// through a segment, as a spurious field against a changing H gives.
  double drift_prior = 20;

  /// Every value in its range and every option one of its enum's (Ceres'
  /// Solver::Options::IsValid): false, with the reason in *error, if not.
  bool IsValid(std::string* error) const;
};

/// One station as the joint fit sees it.
struct JointStation {
  int segment = 0;                          ///< compass segment index
  double time_days = 0;                     ///< cast start, days (any origin)
  std::vector<const VirtualCast*> casts;    ///< virtual casts with SADCP (empty: none, docs/design.md §14)
  double start_a_deg = 0, start_b_deg = 0;  ///< starting point
  double H_nT = 0;                          ///< Earth's horizontal field, nT (the hard-iron walk's)
  /// The heading-oscillation evidence of the cast (cast_reduction.h), used
  /// when JointFitSettings::heading_oscillation: an information matrix
  /// (aa, ab, bb; 1/deg^2) about (osc_a_deg, osc_b_deg).
  bool has_oscillation = false;
  double osc_a_deg = 0, osc_b_deg = 0;
  double osc_info[3] = {0, 0, 0};
  /// Fits with more than two parameters (the deviation cards,
  /// deviation_card_fit.h): every starting value (overrides start_a/b_deg
  /// when of that length), which card, and the physical units of one fitted
  /// unit of each parameter (the walk and the priors act on fitted units).
  std::vector<double> start;
  bool card_five_term = false;
  std::array<double, 5> card_scale{{1, 1, 1, 1, 1}};
  /// casts' headings prepared once (prepareStationHeadings), for the
  /// physical misfits; null: each fit prepares its own.
  std::shared_ptr<const StationHeadings> headings;
};

/// Per-station result.  NaN (with a reason) where the covariance could not be
/// computed; never a made-up number.
struct JointStationFit {
  double a_deg = 0, b_deg = 0;
  double sa_deg = NAN, sb_deg = NAN, rho = NAN;
  double amp_deg = 0, amp_sd_deg = NAN, phase_deg = 0, phase_sd_deg = NAN;
  std::string covariance_note;  ///< why sigma is NaN, if it is
  /// Every parameter and the full covariance block (row-major), in fitted
  /// units (empty covariance where not computable).
  std::vector<double> x, cov;
};

/// The amplitude and phase of f's first harmonic (a, b) in deg, with their
/// sigmas by linear propagation from the 2x2 covariance C (row-major,
/// deg^2): amp_deg, phase_deg (of amp cos(θ − phase), 0..360), amp_sd_deg,
/// phase_sd_deg.  Where the amplitude is within its own sigma the phase is
/// undetermined: phase_sd_deg NaN and the reason in covariance_note.
void setAmplitudeAndPhase(const double C[4], JointStationFit* f);

/// A segment's drift of the random walk (JointFitSettings::drift_prior).
struct JointDrift {
  int segment = 0;
  /// Per day, parameter units; with step kStation the walk's drift per
  /// station times the segment's stations per day (until 2026-12-22 it was
  /// left per station, under names that said per day).
  double value[2] = {0, 0};
  double sd[2] = {NAN, NAN};     ///< its sigma (NaN if not computable)
  double rho = NAN;              ///< correlation of the two components
};

/// The random-walk step of one run of chained stations (a compass segment).
struct JointSegmentStep {
  int segment = 0;
  int stations = 0;
  double q = 0;  ///< the step used (the most probable candidate with auto_q)
  /// The factor on the heading-oscillation evidence's stated sigmas used
  /// (the most probable candidate with auto_q beside SADCP; else 1).
  double oscillation_sigma_factor = 1;
  /// The heading-oscillation rows' chi^2/(m - p_eff) at the solution, at
  /// that factor (NaN: not computed: no SADCP, too few rows, or
  /// JointFitSettings::oscillation_scatter_floor off), and the factor on
  /// their stated sigmas that the covariance used (the factor above times
  /// the root of that scatter where it exceeds 1).
  double oscillation_scatter = NAN;
  double oscillation_covariance_factor = 1;
  /// With auto_q, per candidate of JointFitResult::q_curve_deg:
  /// -2 log p(data | q) up to a constant, and the posterior probability.
  std::vector<double> m2_log_evidence, weight;
  /// Heading-dependent models: the headings the run's casts sample (deg of
  /// the circle, 10-degree bins) and, where too few stations or too narrow
  /// a coverage leave the model unidentified, the reason: its stations then
  /// carry NaN with that reason as their covariance_note, not numbers.
  double heading_coverage_deg = NAN;
  std::string not_identifiable;
  /// The sinusoid: the first-order sigma of (a, b) from the run's SADCP
  /// comparison alone (addFirstOrderInformation at a = b = 0, deg, times
  /// the fit's noise scale; INFINITY without one), and whether some
  /// station's heading-oscillation evidence entered the fit.
  double first_order_sigma_deg = NAN;
  bool oscillation = false;
};

/// Why segment g is not identifiable in these runs ("" where it is, or
/// where no run is of it).
inline std::string notIdentifiableIn(const std::vector<JointSegmentStep>& steps, int g) {
  for (const JointSegmentStep& s : steps)
    if (s.segment == g && !s.not_identifiable.empty()) return s.not_identifiable;
  return "";
}

/// The whole fit.
struct JointFitResult {
  std::vector<JointSegmentStep> segment_step;  ///< per run of chained stations
  std::vector<JointDrift> drift;  ///< per segment, when drift_prior > 0
  std::vector<JointStationFit> station;
  bool converged = false;
  std::string termination;        ///< Ceres' termination type and message
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;
  double noise_scale = 1;         ///< s: sigma_v multiplied by this (fitted noise)
  double effective_parameters = 0;///< trace of the data hat matrix
  std::string covariance_method;  ///< how the covariances were computed
  int data_residuals = 0;
  double q_deg = 0;               ///< the q used (of the largest segment: see segment_step)
  std::vector<double> q_curve_deg;///< auto: the candidates
  double seconds = 0;             ///< the whole fit, wall s
  double seconds_solve = 0;       ///< of which the final Ceres solve
  double seconds_covariance = 0;  ///< and the final covariance blocks
};

/// Fit the heading-dependent sinusoid jointly.  Stations must be in time
/// order.  Never throws for bad numbers: a station with a non-finite misfit at
/// the start must have been removed by the caller (see jointFitUsable).
JointFitResult fitJointSinusoid(const std::vector<JointStation>& stations,
                                const JointFitSettings& settings);

/// The constant-offset model fitted jointly with the same prior (one
/// parameter c_k per station, deg); results in a_deg (c) and sa_deg.
JointFitResult fitJointConstant(const std::vector<JointStation>& stations,
                                const JointFitSettings& settings);

/// The deviation card with its own parameters per station (random walk,
/// deviation_card_fit.h, which converts to physical units): 5 parameters
/// per station in fitted units; JointStation::card_* say which card and
/// its scales.
JointFitResult fitJointDeviationCard(const std::vector<JointStation>& stations,
                                     const JointFitSettings& settings);

/// Is the station's misfit finite at its starting point?  (reason if not)
bool jointFitUsable(const JointStation& station, std::string* reason);

}  // namespace compasscal
