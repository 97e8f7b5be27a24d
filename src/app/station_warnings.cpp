#include "compasscal/app/station_warnings.h"

#include "compasscal/app/cruise_run.h"

#include <cmath>
#include <cstdio>

namespace compasscal {

namespace {
struct Kind {
  const char* fragment;  ///< what the producer's message says
  const char* name;
  bool drops_ensembles = false;  ///< whole ensembles of the files left out
};
// The producers: io/pd0_reader.cpp (checksum, resync, decoder),
// io/pd0_cast.cpp (heading_bias, heading_alignment), app/raw_station.cpp,
// app/model_choice.cpp (recommended_without_sigma), app/cruise_run.cpp
// (implausible_constant), app/station_source.cpp (navigation_fixes_left_out,
// ctd_position_apart).
const Kind kKinds[] = {
    {"ensembles skipped (checksum)", "checksum", true},
    {"skipped: configuration changed", "pd0_config_change", true},
    {"bytes skipped", "resync", true},
    {"checksum mismatch (stored", "checksum", true},
    {"no valid ensemble follows the bad one", "resync", true},
    {"further warnings suppressed", "decoder"},
    {"impossible attitude", "impossible_attitude"},
    {"below correlation", "low_correlation"},
    {"without a correlation data type", "no_correlation"},
    {"heading bias EB", "heading_bias"},
    {"heading alignment EA", "heading_alignment"},
    {"no NMEA latitude", "no_ctd_latitude"},
    {"without a down ensemble", "unpaired_up_ensembles"},
    {"weak LADCP-CTD", "weak_lag_correlation"},
    {"x the LADCP's vertical velocity", "depth_rate_scale"},
    {"shallower than", "shallow_ensembles"},
    {"outside the CTD record", "outside_ctd_record"},
    {"is not a valid date; time set to NaN", "invalid_clock"},
    {"ensembles without a valid clock", "invalid_clock"},
    {"pre-Y2K real-time clock disagree", "clock_disagreement"},
    {"off UTC by", "clock_off_utc"},
    {"in gaps of the CTD record's depths", "ctd_depth_gaps"},
    {"with a pressure spike", "ctd_pressure_spikes"},
    {"pressure constant at", "ctd_pressure_stuck", true},
    {"ensembles tilted more than", "tilted_ensembles", true},
    {"a stuck or disconnected compass", "stuck_compass"},
    {"the heads' records overlap", "heads_apart"},
    {"heads' clocks differ", "head_clock_lag"},
    {"heads' clocks not compared", "head_clock_unchecked"},
    {"has no uncertainty", "recommended_without_sigma"},
    {"navigation from the header position only", "ship_on_station"},
    {"virtual cast unusable", "unusable_window"},
    {"compared over the SADCP's depths only", "sadcp_partial_layer"},
    {": truncated: the header announces", "truncated_ensemble"},
    {"trailing bytes hold no complete PD0 ensemble", "trailing_bytes"},
    {"closed-form constant offset", "implausible_constant"},
    {"navigation fixes left out", "navigation_fixes_left_out"},
    {"from the navigation's", "ctd_position_apart"},
};
}  // namespace

std::string implausibleConstantWarning(const ConstantFit& c) {
  if (!c.determined || !(std::fabs(c.c_deg) > kMaxPlausibleConstantDeg)) return "";
  char b[256];
  std::snprintf(b, sizeof b,
                "closed-form constant offset %.1f deg (sigma %.1f) beyond +-%.0f deg: the LADCP's "
                "velocity points away from the SADCP's (a weak flow or an error the constant "
                "cannot represent); not a heading offset to apply",
                c.c_deg, c.sd_deg, kMaxPlausibleConstantDeg);
  return b;
}

std::string warningKind(const std::string& message) {
  for (const Kind& k : kKinds)
    if (message.find(k.fragment) != std::string::npos) return k.name;
  return "other";
}

bool dropsEnsembles(const std::string& kind) {
  for (const Kind& k : kKinds)
    if (kind == k.name) return k.drops_ensembles;
  return false;
}

std::map<std::string, int> warningCounts(const CruiseResult& R) {
  std::map<std::string, int> counts;
  for (const StationResult& st : R.stations)
    for (const std::string& w : st.warnings) ++counts[warningKind(w)];
  return counts;
}

std::string formatWarningCounts(const CruiseResult& R) {
  const std::map<std::string, int> counts = warningCounts(R);
  int total = 0;
  std::string parts;
  for (const auto& [kind, n] : counts) {
    total += n;
    parts += (parts.empty() ? "" : ", ") + std::to_string(n) + " " + kind;
  }
  if (total == 0) return "no station warnings";
  return std::to_string(total) + (total == 1 ? " station warning: " : " station warnings: ") + parts +
         " (each station's in stations.csv, column warnings, and summary.json)";
}

}  // namespace compasscal
