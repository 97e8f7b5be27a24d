#include "compasscal/app/station_source.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <stdexcept>

#include "compasscal/app/station_warnings.h"
#include "compasscal/core/geodesy.h"
#include "compasscal/io/codas_netcdf.h"
#include "compasscal/core/parallel_for.h"
#include "compasscal/io/gps_csv.h"
#include "compasscal/io/ladcp_netcdf.h"
#include "compasscal/io/magnetic_field.h"
#include "compasscal/io/sadcp_mat.h"
#include "compasscal/simulate/simulator.h"

namespace compasscal {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void skip(StationResult* st, const std::string& reason) {
  st->skipped = true;
  st->skip_reason = reason;
}

/// What the station's files said of whole ensembles left out (a
/// configuration change, bad checksums, tilted ensembles, a stuck CTD), as
/// a clause for the reason of a station whose reduction failed ("" if
/// nothing): the cause a user looks for first.
std::string ensemblesLeftOut(const std::vector<std::string>& warnings) {
  std::string said;
  for (const std::string& w : warnings)
    if (dropsEnsembles(warningKind(w))) said += (said.empty() ? "" : "; ") + w;
  return said.empty() ? "" : " (its files had ensembles left out: " + said + ")";
}

/// A reduced station some of whose virtual casts the fits use
/// (virtual_casts.fit) are unusable on the LADCP side (a cast cut short on
/// the way up: the up and the mean window do not reach the SADCP layer): a
/// warning that names each with its reason and the casts it is fitted on;
/// skipped if none is left.
void noteUnusableWindows(StationResult* st, const std::vector<CastWindow>& fit_casts) {
  std::string lost, kept;
  for (CastWindow w : fit_casts) {
    const int i = static_cast<int>(w);
    if (st->reduction.ladcp_ok[i]) {
      kept += std::string(kept.empty() ? "" : ", ") + windowName(w);
    } else {
      lost += std::string(lost.empty() ? "" : "; ") + windowName(w) + " virtual cast unusable: " +
              st->reduction.cast_reason[i];
    }
  }
  if (lost.empty()) return;
  if (kept.empty()) {
    skip(st,
         "no virtual cast in virtual_casts.fit usable: " + lost + ensemblesLeftOut(st->warnings));
    return;
  }
  st->warnings.push_back(lost + "; fitted on the " + kept + " cast" +
                         (kept.find(',') == std::string::npos ? "" : "s") + " only");
}

/// A fitted virtual cast whose SADCP profiles cover on average less than
/// kNarrowedShare of virtual_casts.sadcp_layer_m (a short-range SADCP, bad
/// deep cells): a warning naming the share and the depths, since both sides
/// are then compared over the SADCP's depths only (docs/design.md §3).
void noteNarrowedComparison(StationResult* st, const std::vector<CastWindow>& fit_casts,
                            const ReductionSettings& s) {
  constexpr double kNarrowedShare = 0.9;
  for (CastWindow w : fit_casts) {
    const int i = static_cast<int>(w);
    const VirtualCast& vc = st->reduction.cast[i];
    if (!st->reduction.cast_ok[i] || !(vc.sadcp_layer_share < kNarrowedShare)) continue;
    char text[300];
    std::snprintf(text, sizeof text,
                  "the SADCP profiles of the %s window cover on average %.0f%% of the %.0f-%.0f m "
                  "layer (together %.0f-%.0f m): LADCP and SADCP compared over the SADCP's "
                  "depths only",
                  windowName(w), 100 * vc.sadcp_layer_share, s.layer_top_m, s.layer_bottom_m,
                  vc.sadcp_top_m, vc.sadcp_bottom_m);
    st->warnings.push_back(text);
  }
}

/// The station's compass segment (skipped when it is in none).
void assignSegment(StationResult* st, const CruiseConfig& c) {
  st->segment_index = c.segmentOf(st->number);
  if (st->segment_index >= 0) st->segment = c.segmentName(st->segment_index);
  if (st->segment_index < 0 && !st->skipped) {
    st->skipped = true;
    st->skip_reason = "station " + std::to_string(st->number) + " is in no compass segment";
  }
}

/// The simulator's cruise, in memory.
class SimulatedSource : public StationSource {
 public:
  SimulatedSource(const CruiseConfig& config, const ProgressCallback& progress)
      : config_(config) {
    const int n = config.scenario.totalStations();
    sim_ = simulateCruise(config.scenario, [&](int done, int) {
      if (progress) progress({"simulate", done, n});
    });
    if (!(config.scenario.fixed_H_nT > 0))
      field_ = std::make_unique<MagneticField>(config.scenario.magnetic_model,
                                               config.scenario.magnetic_path);
  }
  std::size_t size() const override { return sim_.stations.size(); }
  bool concurrentReads() const override { return true; }
  void read(std::size_t i, LoadedStation* s) override {
    s->result.number = sim_.stations[i].number;
    s->result.source = "simulated";
    s->result.declination_deg = sim_.truth[i].declination_deg;
    s->input.cast = std::move(sim_.stations[i].cast);
  }
  void orient(LoadedStation* s) const override {
    const LadcpCast& c = s->input.cast;
    double lat, lon;
    if (config_.scenario.fixed_H_nT > 0) {
      s->result.H_nT = config_.scenario.fixed_H_nT;
    } else if (!c.time.empty() &&
               sim_.navigation.positionAt(c.time.front(), config_.reduction.nav_max_gap_s, &lat, &lon)) {
      std::lock_guard<std::mutex> lock(field_mutex_);
      s->result.H_nT = field_->at(c.time.front(), lat, lon).horizontal_nT;
    }
  }
  const SadcpProfiles& sadcp() const override {
    return config_.use_sadcp ? sim_.sadcp : no_sadcp_;  // sadcp: none (docs/design.md §14)
  }
  const Navigation& navigation() const override { return sim_.navigation; }
  std::vector<TruthRow> truth() const override { return sim_.truth; }

 private:
  const CruiseConfig& config_;
  SimulatedCruise sim_;
  SadcpProfiles no_sadcp_;
  std::unique_ptr<MagneticField> field_;
  mutable std::mutex field_mutex_;
};

/// What the file routes share: the SADCP record, the cruise navigation and
/// the magnetic model for the declination at each cast start.
class FileSource : public StationSource {
 public:
  explicit FileSource(const CruiseConfig& config) : config_(config) {
    if (config.use_sadcp)  // else none: the LADCP-only evidence (docs/design.md §14)
      sadcp_ = config.sadcp_format == SadcpFormat::kCodasMat
                   ? readSadcpMat(config.sadcp_file, SadcpMatOptions{config.sadcp_year, "adp"})
                   : readCodasNetcdf(config.sadcp_file);
    if (config.navigation == NavigationSource::kCsv) {
      navigation_ = readGpsCsv(config.navigation_file);
      screenNavigation(&navigation_, config.reduction.nav_max_gap_s);  // (docs/design.md §13)
    } else if (config.navigation == NavigationSource::kSadcp) {  // ctd*: per station, from its CTD file
      navigation_ = navigationFromSadcp(sadcp_, config.reduction.nav_max_gap_s);  // screened
      if (navigation_.fixes.empty()) {
        const std::string left_out = navigationScreenText(navigation_);
        throw std::runtime_error(config.sadcp_file + ": no valid positions for navigation" +
                                 (left_out.empty() ? "" : " (" + left_out + ")"));
      }
    }
    const std::string left_out = navigationScreenText(navigation_);
    if (!left_out.empty()) warnings_.push_back(left_out);
    if (config.declination_from_model)
      field_ = std::make_unique<MagneticField>(config.magnetic_model, config.magnetic_path);
  }
  void orient(LoadedStation* s) const override {
    StationResult& st = s->result;
    const LadcpCast& cast = s->input.cast;
    st.declination_deg = config_.declination_deg;
    if (cast.ensembles() == 0) return;
    const Navigation& nav = s->input.has_own_navigation ? s->input.navigation : navigation_;
    if (!field_) return crossCheckHeaderPosition(s, nav);
    double lat, lon;
    const double t_start = cast.time.front();
    if (!nav.positionAt(t_start, config_.reduction.nav_max_gap_s, &lat, &lon)) {
      skip(&st, "no position at the cast start (declination unknown): " +
                    nav.whyNoPosition(t_start, config_.reduction.nav_max_gap_s));
      return;
    }
    try {
      std::lock_guard<std::mutex> lock(field_mutex_);
      const MagneticElements me = field_->at(t_start, lat, lon);
      st.declination_deg = me.declination_deg;
      st.H_nT = me.horizontal_nT;
    } catch (const std::exception& e) {
      skip(&st, e.what());
      return;
    }
    crossCheckHeaderPosition(s, nav);
  }
  std::vector<std::string> warnings() const override { return warnings_; }
  const SadcpProfiles& sadcp() const override { return sadcp_; }
  const Navigation& navigation() const override { return navigation_; }

 protected:
  const CruiseConfig& config_;

 private:
  /// The CTD header's NMEA position (raw route) against the navigation's at
  /// the cast start: farther than kHeaderApartKm is a station warning naming
  /// both, the distance and the declination at each (lat/lon swapped,
  /// another cruise's file, a clock error; docs/design.md §13).
  void crossCheckHeaderPosition(LoadedStation* s, const Navigation& nav) const {
    constexpr double kHeaderApartKm = 20;  // a ship does not move that far around a cast start
    const StationInput& in = s->input;
    const double t_start = in.cast.time.front();
    double lat, lon;
    if (!std::isfinite(in.ctd_header_lat) || !std::isfinite(in.ctd_header_lon) ||
        config_.navigation == NavigationSource::kCtdHeader ||
        !nav.positionAt(t_start, config_.reduction.nav_max_gap_s, &lat, &lon))
      return;
    const double km =
        std::abs(geodesicDisplacement(lat, lon, in.ctd_header_lat, in.ctd_header_lon)) / 1000;
    if (!(km > kHeaderApartKm)) return;
    std::string decl;
    if (field_) {
      try {
        std::lock_guard<std::mutex> lock(field_mutex_);
        const double d = field_->at(t_start, in.ctd_header_lat, in.ctd_header_lon).declination_deg;
        char b[120];
        std::snprintf(b, sizeof b, "; declination there %.1f deg, at the navigation's %.1f deg", d,
                      s->result.declination_deg);
        decl = b;
      } catch (const std::exception&) {
      }
    }
    char text[400];
    std::snprintf(text, sizeof text,
                  "%s: header position %s is %.0f km from the navigation's %s (%s) at the "
                  "cast start %s%s: lat/lon swapped, another cruise's file or a clock error? "
                  "The navigation's is used",
                  in.ctd_file.c_str(), positionText(in.ctd_header_lat, in.ctd_header_lon).c_str(),
                  km, positionText(lat, lon).c_str(), nav.source.c_str(),
                  isoTime(t_start).c_str(), decl.c_str());
    s->result.warnings.push_back(text);
  }

  SadcpProfiles sadcp_;
  Navigation navigation_;
  std::vector<std::string> warnings_;
  std::unique_ptr<MagneticField> field_;
  mutable std::mutex field_mutex_;
};

/// Our netCDF layout: one file per station.
class NetcdfLayoutSource : public FileSource {
 public:
  using FileSource::FileSource;
  std::size_t size() const override { return config_.ladcp_files.size(); }
  bool concurrentReads() const override { return false; }
  void read(std::size_t i, LoadedStation* s) override {
    s->result.source = config_.ladcp_files[i];
    s->result.number = -1;  // until the file says
    LadcpStationFile file = readLadcpNetcdf(s->result.source);
    s->result.number = file.station;
    s->input.cast = std::move(file.cast);
  }
};

/// The raw files: PD0 per head and a CTD time series per station.
class RawSource : public FileSource {
 public:
  using FileSource::FileSource;
  std::size_t size() const override { return config_.raw_stations.size(); }
  bool concurrentReads() const override { return true; }
  void read(std::size_t i, LoadedStation* s) override {
    const RawStationSpec& spec = config_.raw_stations[i];
    StationResult& st = s->result;
    st.number = spec.station;
    st.source = config_.raw.head == LadcpHead::kUp ? spec.up : spec.down;
    RawStation raw;
    try {
      loadRawStation(spec, config_.raw, &raw);
    } catch (...) {
      st.warnings = std::move(raw.warnings);  // a skipped station keeps them
      throw;
    }
    st.raw_loaded = true;
    st.recorded_coordinates = raw.cast.recorded_coordinates;
    st.lag_s = raw.lag_s;
    st.lag_correlation = raw.lag_correlation;
    st.head_lag_s = raw.head_lag_applied ? raw.head_lag_s : 0.0;
    st.heads = std::move(raw.heads);
    st.has_comparison = raw.has_comparison;
    st.comparison = std::move(raw.comparison);
    st.pair_bins = std::move(raw.pair_bins);
    st.warnings = std::move(raw.warnings);
    s->input.ctd_file = spec.ctd;
    s->input.ctd_header_lat = raw.ctd.lat;
    s->input.ctd_header_lon = raw.ctd.lon;
    if (config_.navigation == NavigationSource::kCtd) {
      s->input.has_own_navigation = true;
      s->input.navigation = navigationFromCtd(raw.ctd, config_.reduction.nav_max_gap_s);  // screened (docs/design.md §13)
      const std::string left_out = navigationScreenText(s->input.navigation);
      if (s->input.navigation.fixes.empty())
        throw std::runtime_error(spec.ctd + ": navigation ctd, but the file has no "
                                 "latitude/longitude columns with valid values (navigation "
                                 "ctd_header takes its header's position, csv a GPS file)" +
                                 (left_out.empty() ? "" : ": " + left_out));
      if (!left_out.empty()) st.warnings.push_back(left_out);
    } else if (config_.navigation == NavigationSource::kCtdHeader) {
      s->input.has_own_navigation = true;
      s->input.navigation = navigationFromCtdHeader(raw.ctd);
      if (s->input.navigation.fixes.empty())
        throw std::runtime_error(spec.ctd + ": navigation ctd_header, but the file's header has "
                                 "no NMEA latitude/longitude");
      st.warnings.push_back(spec.ctd + ": navigation from the header position only: the ship is "
                            "taken as on station (its drift is not in the absolute velocities)");
    }
    s->input.cast = std::move(raw.cast);
    s->input.has_second = raw.has_second;
    if (raw.has_second) s->input.second = std::move(raw.second);
  }
};

/// Read, orient and reduce one station; never throws for a station's own
/// files (it comes back skipped with the reason).
LoadedStation loadOne(StationSource* source, std::size_t i, const CruiseConfig& config,
                      std::mutex* read_mutex) {
  LoadedStation s;
  StationResult& st = s.result;
  const auto t0 = Clock::now();
  try {
    std::unique_lock<std::mutex> lock(*read_mutex, std::defer_lock);
    if (!source->concurrentReads()) lock.lock();
    source->read(i, &s);
  } catch (const std::exception& e) {
    skip(&st, e.what() + ensemblesLeftOut(st.warnings));
    s.unreadable = true;
    s.input = StationInput();
    s.read_s = since(t0);
    return s;
  }
  s.read_s = since(t0);
  const auto t1 = Clock::now();
  source->orient(&s);
  if (!st.skipped) {
    const StationInput& in = s.input;
    st.reduction = reduceStation(in.cast, st.declination_deg,
                                 in.has_own_navigation ? in.navigation : source->navigation(),
                                 source->sadcp(), config.reduction,
                                 in.has_second ? &in.second : nullptr);
    if (!st.reduction.ok) skip(&st, st.reduction.reason + ensemblesLeftOut(st.warnings));
    else noteUnusableWindows(&st, config.fit_casts);
    if (!st.skipped) noteNarrowedComparison(&st, config.fit_casts, config.reduction);
  }
  assignSegment(&st, config);
  s.reduce_s = since(t1);
  return s;
}

}  // namespace

std::unique_ptr<StationSource> openStationSource(const CruiseConfig& config,
                                                 const ProgressCallback& progress) {
  requireValidStageSettings(config);  // before any file is opened
  if (config.simulate) return std::make_unique<SimulatedSource>(config, progress);
  if (config.ladcp_format == LadcpFormat::kPd0) return std::make_unique<RawSource>(config);
  return std::make_unique<NetcdfLayoutSource>(config);
}

void requireValidStageSettings(const CruiseConfig& config) {
  std::string why;
  if (!config.IsValid(&why)) throw std::invalid_argument("CruiseConfig: " + why);
}

LoadedCruise loadStations(StationSource* source, const CruiseConfig& config, int threads,
                          bool keep_inputs, const ProgressCallback& progress) {
  requireValidStageSettings(config);
  const auto t0 = Clock::now();
  LoadedCruise L;
  const std::size_t n = source->size();
  L.stations.resize(n);
  std::mutex read_mutex, progress_mutex;
  int done = 0;
  const std::string stage = config.simulate ? "reduce" : "read+reduce";
  parallelFor(n, threads, [&](std::size_t i) {
    L.stations[i] = loadOne(source, i, config, &read_mutex);
    if (!keep_inputs || L.stations[i].result.skipped) L.stations[i].input = StationInput();
    std::lock_guard<std::mutex> lock(progress_mutex);
    ++done;
    if (progress) progress({stage, done, static_cast<int>(n)});
  });
  for (const LoadedStation& s : L.stations) {
    L.read_s += s.read_s;
    L.reduce_s += s.reduce_s;
  }
  L.wall_s = since(t0);
  return L;
}

}  // namespace compasscal
