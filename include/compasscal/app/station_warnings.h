// compasscal: the kinds of the warnings a station carries (README
// "Warnings"), so that a run can count them by kind whatever its size.
#pragma once

#include <map>
#include <string>

namespace compasscal {

struct CruiseResult;

/// The kind of a station warning, from the fragment each producer's message
/// carries: checksum, resync, decoder, impossible_attitude, low_correlation,
/// heading_bias, heading_alignment, no_ctd_latitude, unpaired_up_ensembles,
/// weak_lag_correlation, shallow_ensembles, outside_ctd_record,
/// recommended_without_sigma; "other" for anything else.
std::string warningKind(const std::string& message);

/// Number of station warnings of each kind over the cruise (skipped
/// stations included).
std::map<std::string, int> warningCounts(const CruiseResult& result);

/// "N warnings: 3 low_correlation, 1 shallow_ensembles" ("no warnings" when
/// there are none), for the run's text.
std::string formatWarningCounts(const CruiseResult& result);

}  // namespace compasscal
