// compasscal: the virtual casts' misfits are not independent, and the fits
// are told so (docs/design.md §3, "The casts' correlation").
//
// A station's three virtual casts share data: the mean cast holds the down
// and up casts' ensembles and its SADCP average holds their profiles.  Their
// normalised misfits e_v = (V_v - S_v) / sigma_v are therefore correlated
// (on the simulated kn9710 at the truth: 0.5-0.6 between the mean and each
// of down and up, -0.1 to -0.3 between down and up), and treating them as
// independent over-counts a station's SADCP information by a quarter to a
// third.  The run estimates the 3x3 covariance of e over the cruise's
// stations (pooled, at a first joint fit) and gives every fit decorrelated
// casts: linear combinations of the station's casts whose misfits are
// independent with equal variance under that covariance (an option,
// virtual_casts.correlation: estimate; the default treats them as
// independent: docs/design.md §3 has the measurements).  Each virtual cast
// is linear in its data (virtual_cast.h), so a combination of casts is again
// a virtual cast, and every fit uses it unchanged.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "compasscal/core/conventions.h"
#include "compasscal/core/enum_names.h"
#include "compasscal/reduce/virtual_cast.h"

namespace compasscal {

/// How the fits treat the casts' correlation (virtual_casts.correlation).
enum class CastCorrelationMode {
  kEstimate,  ///< estimate it from the cruise's misfits and decorrelate
  kNone,      ///< treat the casts as independent (the default; docs/design.md §3 says why)
};
const std::vector<EnumName<CastCorrelationMode>>& enumNames(CastCorrelationMode);

/// Fewest stations with a pair of casts for its correlation to be estimated.
constexpr int kCastCorrelationMinStations = 8;
/// Largest |correlation| used: an estimate beyond it is clipped (a station's
/// casts are never taken for copies of each other).
constexpr double kCastCorrelationMaxAbs = 0.9;

/// One station's normalised misfits e_v = (V_v - S_v) / sigma_v at a fit
/// (dimensionless, complex: u + i v), indexed by CastWindow; present says
/// which casts the station has.  direction (unit, complex) is the component
/// the estimate uses: along the flow past the package (M_0 / |M_0|); 0
/// uses both components.
struct CastMisfitSample {
  std::array<Complex, 3> misfit{};
  std::array<bool, 3> present{{false, false, false}};
  Complex direction{0, 0};
};

/// The covariance shape of the normalised misfits, indexed by CastWindow:
/// the correlations, and each cast's variance relative to the mean over the
/// casts estimated (its diagonal averages 1 there, so the fits' noise scale
/// keeps its meaning).  Identity where not estimated.
struct CastCorrelation {
  bool estimated = false;
  /// Why not (empty when estimated): one cast only, or too few stations.
  std::string note;
  /// Whether the note is a problem a user should hear of (too few stations
  /// to estimate it), not a configuration (one cast, or correlation: none).
  bool warn = false;
  std::array<int, 3> stations{{0, 0, 0}};  ///< stations behind each pair: du, dm, um
  std::array<std::array<double, 3>, 3> shape{{{{1, 0, 0}}, {{0, 1, 0}}, {{0, 0, 1}}}};
  /// shape[v][w] / sqrt(shape[v][v] shape[w][w]).
  double correlation(CastWindow v, CastWindow w) const;
  /// shape[v][v]: the cast's variance relative to the others'.
  double relativeVariance(CastWindow v) const;
};

/// The pooled estimate from the stations' samples, in the component each
/// names, about its mean over the stations.  Along the flow, because a
/// heading error moves the misfit across it, and a fit's own (a, b) takes
/// the casts' common part out of that component: there the residuals'
/// correlation is biased low (on the simulated kn9710, 18 stations, at
/// the joint fit 0.49 / 0.46 / -0.26 for down-mean / up-mean / down-up
/// against 0.59 / 0.56 / -0.11 at the truth), while along the flow, about
/// its mean, the fit's residuals give 0.61 / 0.52 / -0.16.  About the mean,
/// because the package's lag behind the ship shifts the down and up casts
/// along the flow by a cruise-wide amount.  Each station enters every pair
/// of casts it has, with a weight that bounds an outlier's pull (1, or 9 x
/// the median mean-square misfit over its own); a pair needs
/// kCastCorrelationMinStations stations, else nothing is estimated and the
/// note says why.  The result is positive definite (correlations clipped to
/// kCastCorrelationMaxAbs and shrunk towards 0 until it is).
CastCorrelation estimateCastCorrelation(const std::vector<CastMisfitSample>& samples);

/// The station's casts as the fits see them, in the same order: cast i is
///   sigma_i * sum_{j <= i} T_ij X_j / sigma_j     (X = D, c_vj, S)
/// with T the inverse of the Cholesky factor of the shape's block of the
/// casts present, and sigma_v as its stated sigma.  Under the shape their
/// misfits are independent with variances sigma_i^2.  Contributors keep
/// their headings; a second head's follow the primary's (second_count).
/// The window, times and profile count are cast i's.  An identity shape
/// gives copies.
std::vector<VirtualCast> decorrelateCasts(const std::vector<const VirtualCast*>& casts,
                                          const CastCorrelation& correlation);

}  // namespace compasscal
