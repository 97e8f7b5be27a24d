// compasscal: the kinds of the warnings a station carries (README, "Running
// a real cruise"), so that a run can count them by kind whatever its size.
#pragma once

#include <map>
#include <string>

#include "compasscal/solvers/constant_offset.h"

namespace compasscal {

struct CruiseResult;

/// The kind of a station warning, from the fragment each producer's message
/// carries: checksum, pd0_config_change, resync, decoder, impossible_attitude,
/// low_correlation, heading_bias, heading_alignment, no_ctd_latitude,
/// unpaired_up_ensembles, weak_lag_correlation, shallow_ensembles,
/// outside_ctd_record, ctd_depth_gaps, ctd_pressure_spikes, ctd_pressure_stuck,
/// tilted_ensembles, stuck_compass, recommended_without_sigma,
/// ship_on_station (navigation ctd_header), unusable_window,
/// truncated_ensemble, trailing_bytes, implausible_constant, no_correlation,
/// depth_rate_scale, invalid_clock, heads_apart, head_clock_lag,
/// head_clock_unchecked; "other" for anything else.
std::string warningKind(const std::string& message);

/// A station's closed-form constant beyond +-kMaxPlausibleConstantDeg: the
/// LADCP's velocity in the layer points away from the SADCP's, which no
/// compass mounted the right way round gives; a weak flow, or a
/// heading-dependent error that no constant represents (the simulated
/// kn9710's station 93: 150 deg at 5 cm/s of SADCP flow, where the card's
/// constant is -0.5 +- 0.5).  The warning (kind implausible_constant), or
/// "" where the constant is within the bound or undetermined; said because
/// the exports carry the constant as a heading offset.
constexpr double kMaxPlausibleConstantDeg = 90;
std::string implausibleConstantWarning(const ConstantFit& constant);

/// Does a warning of this kind say that whole ensembles of the station's
/// files were left out (pd0_config_change, checksum, resync,
/// tilted_ensembles, ctd_pressure_stuck)?  A station whose reduction then
/// fails names them in its skip reason.
bool dropsEnsembles(const std::string& kind);

/// Number of station warnings of each kind over the cruise (skipped
/// stations included).
std::map<std::string, int> warningCounts(const CruiseResult& result);

/// "N warnings: 3 low_correlation, 1 shallow_ensembles" ("no warnings" when
/// there are none), for the run's text.
std::string formatWarningCounts(const CruiseResult& result);

}  // namespace compasscal
