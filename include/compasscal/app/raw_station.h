// compasscal: one station from the field's raw files — RDI PD0 LADCP (one or
// two heads) and a Sea-Bird .cnv CTD time series — to a LadcpCast whose
// package depth comes from the CTD, aligned in time by the vertical velocity.
// This is reader wiring: it produces plain structs, the reduction stays
// format-free.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "compasscal/io/ctd_cnv.h"
#include "compasscal/core/navigation.h"
#include "compasscal/core/enum_names.h"
#include "compasscal/core/ladcp_cast.h"
#include "compasscal/reduce/compass_pairs.h"

namespace compasscal {

/// The files of one station.
struct RawStationSpec {
  int station = 0;
  std::string down;  ///< PD0 of the down-looking head ("" if none)
  std::string up;    ///< PD0 of the up-looking head ("" if none)
  std::string ctd;   ///< Sea-Bird .cnv time series of the cast
};

/// Which head of the LADCP is processed: the down- or up-looking one, or
/// both (shear from both heads; see UpCompass).
/// Config inputs.ladcp.head: "down", "up", "both".
enum class LadcpHead { kDown, kUp, kBoth };
const std::vector<EnumName<LadcpHead>>& enumNames(LadcpHead);

/// With both heads: whose compass the up head's data keep.  Config
/// inputs.ladcp.up_compass: "own" (default: heading and velocities as
/// recorded, each head its own heading model, docs/design.md §14), "down"
/// (referred to the down compass: one heading model for both heads).
enum class UpCompass { kOwn, kDown };
const std::vector<EnumName<UpCompass>>& enumNames(UpCompass);

/// A LADCP-CTD lag beyond this (s, 10 min) is a clock set to another time,
/// not the drift of two clocks set alike: where the CTD's times are NMEA
/// UTC, the LADCP's ensembles are matched to the SADCP and navigation on
/// the CTD's clock (station warning clock_off_utc).
constexpr double kMaxUtcLagS = 600;

struct RawStationOptions {
  LadcpHead head = LadcpHead::kDown;
  UpCompass up_compass = UpCompass::kOwn;  ///< head both only
  bool lag_auto = true;             ///< estimate the LADCP-CTD clock lag
  double lag_s = 0;                 ///< t_ctd = t_ladcp + lag_s when not auto, |.| <= kMaxGivenLagS
  /// A given lag's bound, s: a day (a clock set to another time zone is at
  /// most 14 h off).
  static constexpr double kMaxGivenLagS = 86400;
  double max_lag_s = 60;            ///< lag search range, s (> 0)
  CnvTimeReference ctd_time = CnvTimeReference::kAuto;
  double max_depth_gap_s = 5;       ///< CTD gaps bridged when interpolating, s
  int min_correlation = 64;         ///< beam correlation below this (counts): bad
  double min_package_depth_m = 5;   ///< shallower ensembles are excluded, m
  /// Ensembles tilted more than this (deg, in (0, 90]; tilt = acos(cos pitch
  /// cos roll)) have their velocities set bad: beyond 20 deg an RDI
  /// Workhorse's bin mapping and compass are out of their specification.
  double max_tilt_deg = 20;

  /// Every value in its range: false, with the reason in *error, if not.
  bool IsValid(std::string* error) const;
};

/// Heading statistics of one head during a cast.
struct HeadStatistics {
  std::string head;
  int ensembles = 0;
  double net_turns = 0;         ///< net rotation of the measured heading, turns
  double total_turns = 0;       ///< sum of |heading changes| / 360
  double coverage = 0;          ///< fraction of 10° heading bins sampled
};

/// LDEO_IX's compass comparison: up minus down heading (deg) in 10° bins of
/// the down head's heading, from ensembles paired in time.
struct CompassComparison {
  std::vector<double> bin_center_deg;
  std::vector<int> count;
  std::vector<double> up_minus_down_deg;  ///< circular mean per bin
  double mean_deg = 0;                    ///< circular mean over all pairs
  double harmonic_amp_deg = 0;            ///< amplitude of its first harmonic
                                          ///< in the down heading
};

/// A loaded station.
struct RawStation {
  int station = 0;
  LadcpCast cast;                 ///< the processed head, depth from the CTD
  bool has_second = false;        ///< head "both": the up head, referred to
  LadcpCast second;               ///< the down compass, depth from the CTD:
                                  ///< velocities turned to the down heading +
                                  ///< the mounting azimuth, `heading` the down
                                  ///< head's (the argument of its error C)
  std::vector<HeadStatistics> heads;
  bool has_comparison = false;
  CompassComparison comparison;
  /// The comparison as evidence for the per-head fit (both heads loaded):
  /// pairs at one instant, binned by the down heading.
  std::vector<CompassPairBin> pair_bins;
  /// The other head's clock against the main head's, t_main = t_other +
  /// head_lag_s (s; NaN where not estimated): applied to the other head's
  /// times where |head_lag_s| exceeds the ensemble interval (head_lag_applied;
  /// otherwise the estimate is kept here, not applied).
  double head_lag_s = NAN;
  double head_lag_correlation = NAN;
  bool head_lag_applied = false;
  double lag_s = 0;               ///< t_ctd = t_ladcp + lag_s
  double lag_correlation = 0;     ///< NaN when the lag was given
  double ctd_lat = 0, ctd_lon = 0;///< CTD header position (NaN if absent)
  CtdCast ctd;                    ///< the CTD record (time, pressure, ...)
  std::vector<std::string> warnings;  ///< decoder and alignment warnings
};

/// Load a station.  Throws std::runtime_error naming the file on unreadable
/// input, a missing head, or a CTD that does not overlap the cast.
RawStation loadRawStation(const RawStationSpec& spec, const RawStationOptions& options);

/// The same into *station; when it throws, *station keeps what was loaded
/// so far, its warnings among it (a skipped station keeps them).
void loadRawStation(const RawStationSpec& spec, const RawStationOptions& options,
                    RawStation* station);

/// Navigation from a CTD file's per-scan latitude/longitude columns (empty
/// when it has none), screened (screenNavigation: 0 N 0 E, NaN, glitches
/// left out and counted in `screened`; "scan" rows count from 0; max_gap_s,
/// s, as reduction.navigation_max_gap_s).
Navigation navigationFromCtd(const CtdCast& ctd, double max_gap_s = kDefaultNavMaxGapS);

/// Navigation from a CTD file's header position (NMEA latitude/longitude)
/// over its whole record: the ship taken as on station (no drift).  Empty
/// when the header has no position or the record no time.
Navigation navigationFromCtdHeader(const CtdCast& ctd);

/// Heading statistics of a cast (pure function of its headings).
HeadStatistics headStatistics(const LadcpCast& cast);

/// Compare two heads' compasses (ensembles paired by nearest time within 2 s).
CompassComparison compareCompasses(const LadcpCast& down, const LadcpCast& up);

}  // namespace compasscal
