// compasscal: where a run's stations come from — the simulator in memory,
// our netCDF layout, or the raw PD0 + CTD files — loaded and reduced once
// each, in parallel over stations.  What the corrected profiles need later
// (the cast, its second head, its own navigation) is kept with the station,
// so that no file is read twice.
#pragma once

#include <cmath>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "compasscal/app/cruise_run.h"

namespace compasscal {

/// What a station brought in that the later stages still need.
struct StationInput {
  LadcpCast cast;                    ///< the processed head
  bool has_second = false;           ///< head both: the up head, referred to
  LadcpCast second;                  ///< the down head's compass
  bool has_own_navigation = false;   ///< navigation: ctd
  Navigation navigation;             ///< the station's own (from its CTD file)
  std::string ctd_file;              ///< raw route: the CTD file
  double ctd_header_lat = NAN;       ///< its header's NMEA latitude, deg N (NaN: none)
  double ctd_header_lon = NAN;       ///< its header's NMEA longitude, deg E (NaN: none)
};

/// A station as its source yields it: its result so far (number, source,
/// declination, H, reduction, segment, raw-file diagnostics; skipped with a
/// reason where it cannot be used) and its input (emptied when skipped).
struct LoadedStation {
  StationResult result;
  StationInput input;
  bool unreadable = false;   ///< its files could not be read (skip_reason says why)
  double read_s = 0;         ///< wall time reading it, s
  double reduce_s = 0;       ///< wall time reducing it, s
};

/// Where the stations come from: one per input route.
class StationSource {
 public:
  virtual ~StationSource() = default;
  /// Stations, in config order.
  virtual std::size_t size() const = 0;
  /// May read() run for different stations at once?  (netCDF-C is not
  /// thread-safe: the netCDF layout reads one at a time.)
  virtual bool concurrentReads() const = 0;
  /// Read station i (0 <= i < size(), once each) into *s: number, source,
  /// raw-file diagnostics and input.  Throws std::runtime_error naming the
  /// file when it cannot be read.
  virtual void read(std::size_t i, LoadedStation* s) = 0;
  /// Declination and H at the cast start into s->result (or skip it with a
  /// reason).  Thread-safe.
  virtual void orient(LoadedStation* s) const = 0;
  virtual const SadcpProfiles& sadcp() const = 0;
  /// The cruise's navigation (SADCP, GPS file, or the simulated ship's).
  virtual const Navigation& navigation() const = 0;
  /// Cruise-wide warnings of the shared inputs (navigation fixes left out).
  virtual std::vector<std::string> warnings() const { return {}; }
  /// The simulator's truth (simulated cruises; empty otherwise).
  virtual std::vector<TruthRow> truth() const { return {}; }
};

/// The source of a config's stations: reads the shared inputs (SADCP,
/// navigation, magnetic model) or simulates the cruise.  Throws
/// std::runtime_error naming the file for unreadable shared inputs, and
/// std::invalid_argument for an invalid config (requireValidStageSettings).
std::unique_ptr<StationSource> openStationSource(const CruiseConfig& config,
                                                 const ProgressCallback& progress);

/// The stations of a run, loaded and reduced, in config order.
struct LoadedCruise {
  std::vector<LoadedStation> stations;
  double read_s = 0;                  ///< station reads, summed over threads, s
  double reduce_s = 0;                ///< reductions, summed over threads, s
  double wall_s = 0;                  ///< wall time of the loading and reducing, s
};

/// The whole config checked (CruiseConfig::IsValid: its options and every
/// settings struct's IsValid); throws std::invalid_argument naming the
/// settings and the reason.  openStationSource and loadStations call it.
void requireValidStageSettings(const CruiseConfig& config);

/// Load and reduce every station of `source` on `threads` threads (0: the
/// hardware's); the result does not depend on the number of threads.
/// Checks the stage settings first (requireValidStageSettings).
/// keep_inputs false: inputs are dropped once reduced (no profiles wanted).
LoadedCruise loadStations(StationSource* source, const CruiseConfig& config, int threads,
                          bool keep_inputs, const ProgressCallback& progress);

}  // namespace compasscal
