// compasscal: from a cast's ensembles to its virtual casts (docs/design.md §3).
//
// The shear method with the GPS constraint, built as explicit linear
// operators so that each virtual cast becomes
//     V_v(p) = D_v + sum_j exp(-i C(theta_j; p)) c_vj.
// The reduction knows no file format: it takes plain structs.
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "compasscal/core/enum_names.h"
#include "compasscal/core/heading_model.h"
#include "compasscal/core/ladcp_cast.h"
#include "compasscal/core/navigation.h"
#include "compasscal/core/sadcp_profiles.h"
#include "compasscal/reduce/virtual_cast.h"

namespace compasscal {

/// Which harmonics of C the heading-oscillation regression takes: the first
/// alone, or the second too as a nuisance (unbiased beside soft iron, at a
/// cost in variance that grows with the first harmonic); kAuto: both
/// evidences are computed and the run takes the second-harmonic one in the
/// segments whose stations' pooled second harmonic is significant
/// (docs/design.md §3).
enum class OscillationHarmonics { kFirst, kSecond, kAuto };
const std::vector<EnumName<OscillationHarmonics>>& enumNames(OscillationHarmonics);

/// Where the down and up virtual casts take their barotropic reference
/// (docs/design.md §3): kWindow, the ship's displacement over the window
/// and the flow past the package in it (the package taken to move with the
/// ship over the window); kCast, the whole cast's (the paper's: the package
/// starts and ends at the ship only over the whole cast), so the down and
/// up casts differ from the mean cast by their shear profiles alone.
enum class BarotropicReference { kWindow, kCast };
const std::vector<EnumName<BarotropicReference>>& enumNames(BarotropicReference);

/// Settings of the reduction; defaults follow the paper (20-minute windows).
struct ReductionSettings {
  double depth_cell_m = 10.0;     ///< shear gridding cell, m, > 0
  int reference_bin_first = 2;    ///< 1-based first bin of the barotropic reference
  int reference_bin_last = 6;     ///< 1-based last bin (>= first)
  double layer_top_m = 30.0;      ///< SADCP comparison layer, m, top < bottom
  double layer_bottom_m = 300.0;
  double down_window_s = 1200.0;  ///< "down-cast": first 20 minutes, s, > 0
  double up_window_s = 1200.0;    ///< "up-cast": last 20 minutes, s, > 0
  double sadcp_sigma_floor = 0.01;///< floor added in quadrature to sigma_v, m/s
  double sadcp_time_slack_s = 0;  ///< SADCP profiles up to this far outside a
                                  ///< window still count, s (>= 0)
  double sadcp_max_distance_km = 20; ///< SADCP profiles farther from the
                                     ///< station are not used, km (> 0)
  double nav_max_gap_s = kDefaultNavMaxGapS;  ///< largest navigation gap bridged, s (900)
  int min_ensembles = 20;         ///< fewer usable ensembles: station skipped
  double min_layer_coverage = 0.5;///< fraction of the layer the LADCP must cover
  double oscillation_window_s = 300;   ///< smoothing of the flow past the package, s
  double oscillation_min_flow_ms = 0.1;///< weaker smoothed flow is not used, m/s
  /// Which harmonics the heading-oscillation regression takes (config
  /// reduction.oscillation_harmonics, docs/design.md §3).
  OscillationHarmonics oscillation_harmonics = OscillationHarmonics::kAuto;
  /// The down and up casts' barotropic reference (config
  /// virtual_casts.barotropic).
  BarotropicReference barotropic = BarotropicReference::kWindow;

  /// Are the settings usable (as Ceres' Solver::Options::IsValid)? false,
  /// with the reason in *error (may be null), if not.  The ranges:
  /// depth_cell_m in [0.5, 100]; 1 <= reference_bin_first <=
  /// reference_bin_last <= 255; 0 <= layer_top_m < layer_bottom_m <= 12000;
  /// windows, sadcp_sigma_floor, sadcp_max_distance_km, nav_max_gap_s and
  /// oscillation_window_s > 0; sadcp_time_slack_s and
  /// oscillation_min_flow_ms >= 0; min_ensembles >= 2; min_layer_coverage
  /// in (0, 1].  (reduction_settings.cpp)
  bool IsValid(std::string* error) const;
};

/// The time bookkeeping of a cast: usable ensembles, their time weights,
/// down/up phase and the three windows.  Shared by both processing routes.
struct CastPlan {
  std::vector<std::size_t> ensemble;  ///< indices into LadcpCast of usable ones
  std::vector<double> dt;             ///< time weight of each, s (sums to T)
  std::vector<double> edge;           ///< interval edges, size ensemble+1, s
  std::vector<int> phase;             ///< 0 = down, 1 = up, per usable ensemble
  struct Window {
    std::size_t first = 0, last = 0;  ///< positions in `ensemble`, inclusive
    double lo = 0, hi = 0;            ///< time span, UTC s
    Complex drift;                    ///< ship displacement / (hi - lo), m/s
    bool ok = false;
    std::string reason;
  };
  std::array<Window, 3> window;       ///< indexed by CastWindow
  double bottom_time = 0;             ///< time of the deepest ensemble, UTC s
};

/// Build the plan; throws std::runtime_error with a reason when the cast
/// cannot be used (too few ensembles, no navigation at its start or end).
CastPlan planCast(const LadcpCast& cast, const Navigation& nav,
                  const ReductionSettings& settings);

/// A processed LADCP profile: velocity at depth nodes z_k = k * dz.
struct ShearProfile {
  double dz = 0;
  std::array<std::vector<Complex>, 2> node;  ///< [down/up][k], m/s (zero mean
                                             ///< over the covered nodes)
  std::array<int, 2> first_node{{0, 0}};     ///< covered node range per phase
  std::array<int, 2> last_node{{-1, -1}};
  /// Velocity of phase p at depth z (m), linear, clamped to the covered range.
  Complex at(int p, double z) const;
};

/// Full processing of a cast with a heading correction applied to every
/// ensemble of every head (the reference implementation, ensemble by
/// ensemble; second as in reduceStation; second_correction, if given, is
/// the second head's own correction instead of correction): returns the
/// absolute LADCP velocity of each virtual cast averaged over the layer
/// (the settings' whole layer, not cut to an SADCP's span as reduceStation's
/// virtual casts are; indexed by CastWindow) and, if profile != nullptr, the relative profiles
/// plus, in *barotropic, the whole-cast U_0 (m/s), and in *references
/// (if not null) each window's barotropic reference U_0 as the settings'
/// `barotropic` makes it (m/s, indexed by CastWindow).
std::array<Complex, 3> processCast(const LadcpCast& cast, double declination_deg,
                                   const HeadingModel& correction,
                                   const CastPlan& plan,
                                   const ReductionSettings& settings,
                                   ShearProfile* profile = nullptr,
                                   Complex* barotropic = nullptr,
                                   const LadcpCast* second = nullptr,
                                   const HeadingModel* second_correction = nullptr,
                                   std::array<Complex, 3>* references = nullptr);

/// The package's horizontal offset from the ship (m, east + i north) that
/// the LADCP implies at the end of the down window and the start of the up
/// window (docs/design.md §3): over the whole cast the package starts and
/// ends at the ship, so the whole cast's reference U_0 is the package's own
/// mean velocity plus the flow past it, while a window's BarotropicReference
/// ::kWindow reference U_w takes the package to move with the ship.  Their
/// difference is the change of the offset over the window divided by its
/// length: X(end of down) = T_down (U_0 - U_down), X(start of up) = T_up
/// (U_up - U_0), from processCast's references under kWindow at a
/// correction.  The window's reference is off by |X| / T (m/s).
struct PackageOffset {
  Complex down_end_m, up_start_m;  ///< east + i north, m
  double down_s = 0, up_s = 0;     ///< the windows' lengths T, s
  /// The larger of |X| / T over the two windows, m/s.
  double windowBiasMs() const;
};
PackageOffset packageOffset(const CastPlan& plan, const std::array<Complex, 3>& window_references);

/// docs/design.md §3's second source of information, from the LADCP alone: while the
/// package turns in a slowly varying flow, the direction of the measured flow
/// past the package departs from its running mean by C(theta_j) minus the
/// running mean of C.  For the sinusoid that is linear in (a, b):
///   phi_j = a (cos theta_j - <cos>_j) + b (sin theta_j - <sin>_j) + noise,
/// so the station's evidence is a 2x2 information matrix and its solution.
/// With the second harmonic (ReductionSettings::oscillation_harmonics) the terms
/// a2 (cos 2theta_j - <cos 2theta>_j) + b2 (sin 2theta_j - <sin 2theta>_j)
/// join as a nuisance, (a, b)'s information then marginal over them: a
/// package spins evenly in its true heading, so it samples the measured
/// heading unevenly, and without them a second harmonic of C (soft iron)
/// biases (a, b) (docs/design.md §3).
/// The angle is known modulo 360 deg, so the fit is a circular M-estimate,
/// iterated: each pass turns the flow back by the estimate so far and
/// regresses sin of the residual angle with slope cos (docs/design.md §14).
/// The information is the inverse of that estimate's Newey-West sandwich
/// covariance over the oscillation window, never below the white-noise one
/// (the direction noise is not white: the package's pendulum swing, the
/// flow's own changes; docs/design.md §4.3).  sigma_deg is then the RMS of
/// sin(residual) in degrees for unit flow weight.
struct HeadingOscillation {
  bool ok = false;
  std::string reason;        ///< why not ok
  int ensembles = 0;         ///< ensembles used
  double info[3] = {0, 0, 0};///< information matrix (aa, ab, bb), 1/deg^2
  double a_deg = 0, b_deg = 0;  ///< this station's own estimate
  /// The second harmonic's estimate (a2 cos 2theta + b2 sin 2theta), deg,
  /// where it is regressed (else 0, second_regressed false): the
  /// regression's nuisance, its covariance (a2a2, a2b2, b2b2, deg^2) for
  /// the test of whether a segment has one (second_harmonic_pool.h).
  bool second_regressed = false;
  double second_a_deg = 0, second_b_deg = 0;
  double second_cov[3] = {NAN, NAN, NAN};
  double sigma_deg = 0;      ///< fitted direction noise for unit flow weight
};

/// The reduced station: its three virtual casts and diagnostics.
struct StationReduction {
  bool ok = false;
  std::string reason;                 ///< why not ok
  std::array<VirtualCast, 3> cast;    ///< indexed by CastWindow
  std::array<bool, 3> cast_ok{{false, false, false}};
  std::array<std::string, 3> cast_reason;
  /// The LADCP side of the window was computed (it covers the layer); with
  /// SADCP there too, cast_ok.  A station is ok when any window's LADCP
  /// side is (a cast cut short on the way up keeps its down window), SADCP
  /// or not (without it the LADCP-only evidence remains).
  std::array<bool, 3> ladcp_ok{{false, false, false}};
  double t_start = 0, t_end = 0;      ///< UTC s
  double lat = 0, lon = 0;            ///< ship position at the cast start
  double max_depth_m = 0;
  int ensembles_used = 0;
  int ensembles_total = 0;
  double package_turns = 0;           ///< net turns of the measured heading over the planned (in-water) ensembles
  double flow_past_package_ms = 0;    ///< mean |reference-bin velocity|, m/s
  /// Ensembles used per 10-degree bin of measured heading (bin k covers
  /// [10k, 10k + 10) deg): which headings the package sampled.
  std::array<int, 36> heading_histogram{};
  HeadingOscillation oscillation;     ///< the heading-oscillation evidence
  HeadingOscillation second_oscillation;  ///< the second head's own (if any)
  /// With oscillation_harmonics kAuto: this head's evidence with the second
  /// harmonic regressed too (oscillation holds the first harmonic's), for
  /// the run to choose per segment.
  HeadingOscillation oscillation_with_second;
  HeadingOscillation second_oscillation_with_second;  ///< the same of the second head's
  /// Does any virtual cast have SADCP?
  bool hasSadcp() const { return cast_ok[0] || cast_ok[1] || cast_ok[2]; }
};

/// Reduce a station: plan, explicit linear operators, c_vj, moments, and the
/// SADCP side of each window.  Never throws for bad data: a station that
/// cannot be used comes back with ok = false and a reason.
///
/// second: an optional second head (e.g. the up-looker of a dual-head
/// LADCP) whose shear joins the primary head's in the profiles; the primary
/// head alone carries the barotropic reference and the time windows.  Its
/// ensembles enter every virtual cast with their own headings, so a heading
/// model must describe both heads' compasses (see RawStationOptions::head =
/// "both", which refers the second head to the primary's compass).
StationReduction reduceStation(const LadcpCast& cast, double declination_deg,
                               const Navigation& nav, const SadcpProfiles& sadcp,
                               const ReductionSettings& settings,
                               const LadcpCast* second = nullptr);

/// How SADCP profiles are matched to a cast (as LDEO_IX does): a time slack
/// around each window and a largest distance from the station; and how much
/// of the comparison layer a profile must cover (docs/design.md §3).
struct SadcpMatch {
  double time_slack_s = 0;      ///< s, >= 0
  double max_distance_m = 0;    ///< m; <= 0: no position check
  double lat = NAN, lon = NAN;  ///< station position, deg
  /// A profile whose good cells cover less than this fraction of the layer
  /// is not used (0: any profile with a good cell in the layer is), in [0, 1].
  double min_layer_coverage = 0;
};

/// How a window's SADCP profiles cover the comparison layer [top, bottom]
/// (docs/design.md §3).  A profile's span runs from its shallowest good
/// cell inside the layer to its deepest; each end reaches the layer's edge
/// where the profile's next cell out would lie beyond that edge (its cells
/// then sample the whole layer there), else it ends half a cell spacing
/// beyond that cell (the cell's own extent).
struct SadcpCoverage {
  std::vector<double> top_m, bottom_m;  ///< span of each profile used, m
  int short_profiles = 0;  ///< profiles left out for covering too little of the layer
  /// The widest of those left out: its span in the layer and the depths of
  /// its good cells (m; NaN if none was left out).
  double short_top_m = NAN, short_bottom_m = NAN;
  double short_cells_top_m = NAN, short_cells_bottom_m = NAN;
};

/// SADCP mean over [t_lo - slack, t_hi + slack] and the layer: profiles whose
/// time falls in the window and that lie within the distance (or the nearest
/// such one when none does and it is within 5 min + slack), each averaged
/// over its cells inside the layer, then averaged; profiles covering less
/// than match.min_layer_coverage of the layer left out.  sigma is the
/// standard error of the profile means (0 with one profile) combined in
/// quadrature with floor.  Returns the number of profiles used (0: none);
/// their spans, and those left out, in *coverage if not null.
int sadcpWindowMean(const SadcpProfiles& sadcp, double t_lo, double t_hi,
                    double layer_top_m, double layer_bottom_m, double floor,
                    Complex* mean, double* sigma, const SadcpMatch& match = SadcpMatch(),
                    SadcpCoverage* coverage = nullptr);

}  // namespace compasscal
