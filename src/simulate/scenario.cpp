#include "compasscal/simulate/scenario.h"

#include <yaml-cpp/yaml.h>

#include <cmath>

#include "compasscal/core/conventions.h"
#include "compasscal/io/yaml_fields.h"

namespace compasscal {

int Scenario::totalStations() const {
  int n = 0;
  for (const auto& c : compasses) n += c.stations;
  return n;
}

namespace {
/// Bounds of what the simulator makes (docs/design.md §13): stations of a
/// cruise, ensembles of a cast.
constexpr int kMaxSimulatedStations = 10000;
constexpr double kMaxSimulatedEnsembles = 200000;

void range(const YamlMap& m, const std::string& key, double* lo, double* hi) {
  const auto v = m.numbers(key, 2, {*lo, *hi});
  *lo = v[0];
  *hi = v[1];
}
void nonNegative(const YamlMap& m, const std::string& key, double v) {
  if (!(v >= 0)) m.fail(key, "must be >= 0");
}
/// *v from key (kept when absent), which must lie within [lo, hi] (unit
/// for the message): every length, count and step that sizes the
/// simulator's arrays or loops has a physical bound (docs/design.md §13).
void readWithin(const YamlMap& m, const std::string& key, double* v, double lo, double hi,
                const char* unit) {
  *v = m.number(key, *v);
  if (!(*v >= lo && *v <= hi))
    m.fail(key, "must lie within [" + numberText(lo) + ", " + numberText(hi) + "] " + unit);
}

/// *v from key (kept when absent), which must be >= 0.
void readNonNegative(const YamlMap& m, const std::string& key, double* v) {
  *v = m.number(key, *v);
  nonNegative(m, key, *v);
}

/// track: a list of [lat, lon] (deg), or the default line.
void readTrack(const YamlMap& top, Scenario* s) {
  if (!top.has("track")) {
    s->track = {{40.0, -40.0}, {50.0, -30.0}};
    return;
  }
  const YAML::Node& t = top.node("track");
  if (!t.IsSequence() || t.size() < 1) top.fail("track", "expected a list of [lat, lon]");
  for (const auto& p : t) {
    if (!p.IsSequence() || p.size() != 2) top.fail("track", "each point is [lat, lon]");
    const double la = p[0].as<double>(), lo = p[1].as<double>();
    if (la < -90 || la > 90) top.fail("track", "latitude outside [-90, 90]");
    s->track.emplace_back(la, lo);
  }
}

void readMagnetic(YamlMap mag, const std::string& base, Scenario* s) {
  s->magnetic_model = mag.text("model", s->magnetic_model);
  if (mag.has("path")) s->magnetic_path = resolvePath(base, mag.text("path", ""));
  s->fixed_H_nT = mag.number("horizontal_field_nT", 0);
  nonNegative(mag, "horizontal_field_nT", s->fixed_H_nT);
  s->fixed_declination_deg = mag.number("declination_deg", 0);
  mag.finish();
}

/// The compass's error: a spurious field (nT) or a walk of (a, b) (deg).
void readCompassError(const YamlMap& c, CompassSpec* spec) {
  const bool field = c.has("spurious_field_nT");
  const bool walk = c.has("ab_deg");
  if (field == walk) c.fail("spurious_field_nT", "give exactly one of spurious_field_nT or ab_deg");
  spec->from_field = field;
  if (field) {
    YamlMap f = c.map("spurious_field_nT");
    range(f, "forward", &spec->bf_start_nT, &spec->bf_end_nT);
    range(f, "starboard", &spec->br_start_nT, &spec->br_end_nT);
    spec->field_walk_nT_per_sqrt_day = f.number("walk_nT_per_sqrt_day", 0);
    nonNegative(f, "walk_nT_per_sqrt_day", spec->field_walk_nT_per_sqrt_day);
    f.finish();
  } else {
    YamlMap w = c.map("ab_deg");
    range(w, "a", &spec->a_start_deg, &spec->a_end_deg);
    range(w, "b", &spec->b_start_deg, &spec->b_end_deg);
    spec->walk_sd_deg = w.number("walk_sd_deg", 0);
    nonNegative(w, "walk_sd_deg", spec->walk_sd_deg);
    w.finish();
  }
}

/// soft_iron (or up_soft_iron, key): row-major [S_ff, S_fs, S_sf, S_ss],
/// linear over the segment, into *start and *end.
void readSoftIron(const YamlMap& c, const char* key, std::array<double, 4>* start,
                  std::array<double, 4>* end) {
  YamlMap si = c.map(key);
  const std::vector<double> a = si.numbers("start", 4, {0, 0, 0, 0});
  const std::vector<double> b = si.has("end") ? si.numbers("end", 4, a) : a;
  for (int i = 0; i < 4; ++i) {
    (*start)[i] = a[i];
    (*end)[i] = b[i];
  }
  for (const auto* m : {start, end}) {
    const double det = (1 + (*m)[0]) * (1 + (*m)[3]) - (*m)[1] * (*m)[2];
    if (!(det > 0.25) || std::fabs((*m)[0]) >= 0.5 || std::fabs((*m)[1]) >= 0.5 ||
        std::fabs((*m)[2]) >= 0.5 || std::fabs((*m)[3]) >= 0.5)
      si.fail("start", "soft-iron entries must lie within (-0.5, 0.5) (det(I + S) > 0.25)");
  }
  si.finish();
}

CompassSpec readCompass(YamlMap c) {
  CompassSpec spec;
  spec.name = c.requiredText("name");
  spec.stations = c.integer("stations", 0);
  if (spec.stations <= 0 || spec.stations > kMaxSimulatedStations)
    c.fail("stations", "must be a whole number from 1 to 10000");
  readCompassError(c, &spec);
  if (c.has("soft_iron")) {
    if (!spec.from_field) c.fail("soft_iron", "needs spurious_field_nT (soft iron acts on the field)");
    readSoftIron(c, "soft_iron", &spec.soft_iron_start, &spec.soft_iron_end);
  }
  spec.mounting_deg = c.number("mounting_deg", 0);
  if (!(std::fabs(spec.mounting_deg) <= 180)) c.fail("mounting_deg", "must lie within [-180, 180] deg");
  if (c.has("up_spurious_field_nT")) {
    YamlMap f = c.map("up_spurious_field_nT");
    spec.up_from_field = true;
    range(f, "forward", &spec.up_bf_start_nT, &spec.up_bf_end_nT);
    range(f, "starboard", &spec.up_br_start_nT, &spec.up_br_end_nT);
    f.finish();
  }
  if (c.has("up_soft_iron")) {
    if (!spec.up_from_field)
      c.fail("up_soft_iron", "needs up_spurious_field_nT (soft iron acts on the field)");
    readSoftIron(c, "up_soft_iron", &spec.up_soft_iron_start, &spec.up_soft_iron_end);
  }
  c.finish();
  return spec;
}

/// cast: the casts' depths, winch, ensembles, bins, noise and package.
void readCast(YamlMap c, Scenario* s) {
  range(c, "depth_m", &s->depth_min_m, &s->depth_max_m);
  if (!(s->depth_min_m >= 50 && s->depth_max_m >= s->depth_min_m && s->depth_max_m <= 11000))
    c.fail("depth_m", "expected [min, max] with 50 <= min <= max <= 11000 m");
  readWithin(c, "winch_rate_m_s", &s->winch_rate_ms, 0.05, 5, "m/s");
  readWithin(c, "ensemble_s", &s->ensemble_s, 0.1, 60, "s");
  s->bins = c.integer("bins", s->bins);
  if (s->bins < 4 || s->bins > 255) c.fail("bins", "must be from 4 to 255 (a PD0 file's cells)");
  readWithin(c, "bin_m", &s->bin_m, 0.1, 64, "m");
  readWithin(c, "first_bin_m", &s->first_bin_m, 0.1, 100, "m");
  // (down and up at the winch rate, one ensemble each ensemble_s)
  const double ensembles = 2 * s->depth_max_m / s->winch_rate_ms / s->ensemble_s;
  if (ensembles > kMaxSimulatedEnsembles)
    c.fail("depth_m", "the deepest cast, down and up at winch_rate_m_s with one ensemble every "
                      "ensemble_s, has " + numberText(std::round(ensembles)) +
                      " ensembles; at most 200000");
  readWithin(c, "noise_m_s", &s->ping_noise_ms, 0, 1, "m/s");
  s->dropout = c.number("dropout", s->dropout);
  if (!(s->dropout >= 0 && s->dropout < 0.9)) c.fail("dropout", "must be in [0, 0.9)");
  readWithin(c, "package_lag_m", &s->package_lag_m, 0, 1000, "m");
  readWithin(c, "pendulum_m", &s->pendulum_m, 0, 100, "m");
  readWithin(c, "pendulum_period_s", &s->pendulum_period_s, 0.5, 600, "s");
  s->up_looker = c.boolean("up_looker", s->up_looker);
  s->up_heading_offset_deg = c.number("up_heading_offset_deg", s->up_heading_offset_deg);
  if (!(std::fabs(s->up_heading_offset_deg) <= 360))
    c.fail("up_heading_offset_deg", "must be in [-360, 360] deg");
  s->ctd_clock_offset_s = c.number("ctd_clock_offset_s", s->ctd_clock_offset_s);
  if (!(std::fabs(s->ctd_clock_offset_s) <= 3600))
    c.fail("ctd_clock_offset_s", "must be in [-3600, 3600] s");
  c.finish();
}

/// package: how the package turns (spin, kite).
void readPackage(YamlMap p, Scenario* s) {
  s->spin_probability_slow = p.number("spin_probability_slow", s->spin_probability_slow);
  s->spin_probability_fast = p.number("spin_probability_fast", s->spin_probability_fast);
  for (const char* k : {"spin_probability_slow", "spin_probability_fast"}) {
    const double v = p.number(k, 0.5);
    if (v < 0 || v > 1) p.fail(k, "must be a probability in [0, 1]");
  }
  s->fast_drift_ms = p.number("fast_drift_m_s", s->fast_drift_ms);
  range(p, "turn_period_min", &s->turn_period_min_min, &s->turn_period_max_min);
  if (!(s->turn_period_min_min >= 0.05 && s->turn_period_max_min >= s->turn_period_min_min &&
        s->turn_period_max_min <= 1000))
    p.fail("turn_period_min", "expected [min, max] minutes with 0.05 <= min <= max <= 1000");
  readNonNegative(p, "kite_wobble_deg", &s->kite_wobble_deg);
  s->fresh_wire_stations = p.integer("fresh_wire_stations", 0);
  if (s->fresh_wire_stations < 0 || s->fresh_wire_stations > kMaxSimulatedStations)
    p.fail("fresh_wire_stations", "must be a whole number from 0 to 10000");
  p.finish();
}

/// drift: the ship's drift during each cast.
void readDrift(YamlMap d, Scenario* s) {
  readNonNegative(d, "mean_m_s", &s->drift_mean_ms);
  readNonNegative(d, "sd_m_s", &s->drift_sd_ms);
  double gmin = s->group_min, gmax = s->group_max;
  range(d, "group_stations", &gmin, &gmax);
  // checked before the casts to int (a value beyond int's range is undefined there)
  if (!(gmin >= 1 && gmax >= gmin && gmax <= kMaxSimulatedStations))
    d.fail("group_stations", "expected [min, max] with 1 <= min <= max <= 10000");
  s->group_min = static_cast<int>(gmin);
  s->group_max = static_cast<int>(gmax);
  s->drift_direction_sd_deg = d.number("direction_sd_deg", s->drift_direction_sd_deg);
  s->ship_oscillation_ms = d.number("oscillation_m_s", s->ship_oscillation_ms);
  readNonNegative(d, "turn_deg_per_hour", &s->drift_turn_deg_per_hour);
  d.finish();
}

void readOcean(YamlMap o, Scenario* s) {
  s->barotropic_sd_ms = o.number("barotropic_sd_m_s", s->barotropic_sd_ms);
  s->surface_sd_ms = o.number("surface_sd_m_s", s->surface_sd_ms);
  readWithin(o, "surface_decay_m", &s->surface_decay_m, 1, 10000, "m");
  s->tide_ms = o.number("tide_m_s", s->tide_ms);
  o.finish();
}

void readSadcp(YamlMap a, Scenario* s) {
  readWithin(a, "interval_s", &s->sadcp_interval_s, 1, 3600, "s");
  range(a, "depth_m", &s->sadcp_top_m, &s->sadcp_bottom_m);
  if (!(s->sadcp_top_m > 0 && s->sadcp_bottom_m > s->sadcp_top_m && s->sadcp_bottom_m <= 2000))
    a.fail("depth_m", "expected [top, bottom] with 0 < top < bottom <= 2000 m");
  readWithin(a, "cell_m", &s->sadcp_cell_m, 0.5, 100, "m");
  readNonNegative(a, "noise_m_s", &s->sadcp_noise_ms);
  s->sadcp_misalignment_deg = a.number("misalignment_deg", s->sadcp_misalignment_deg);
  if (!(std::fabs(s->sadcp_misalignment_deg) <= 10))
    a.fail("misalignment_deg", "expected a residual misalignment within +-10 deg");
  a.finish();
}

}  // namespace

Scenario scenarioFromYaml(const YAML::Node& node, const std::string& file,
                          const std::string& base) {
  Scenario s;
  s.file = file;
  YamlMap top(node, file, "");
  s.name = top.text("scenario", s.name);
  s.seed = static_cast<std::uint64_t>(top.integer("seed", 1));
  try {
    s.start_time = parseIsoTime(top.text("start_time", "1997-10-20T00:00:00Z"));
  } catch (const std::exception& e) {
    top.fail("start_time", e.what());
  }
  readWithin(top, "station_interval_h", &s.station_interval_h, 0.01, 1000, "h");
  readTrack(top, &s);
  readMagnetic(top.map("magnetic"), base, &s);
  for (const YAML::Node* cn : top.list("compasses"))
    s.compasses.push_back(
        readCompass(YamlMap(*cn, file, "compasses[" + std::to_string(s.compasses.size()) + "]")));
  if (s.compasses.empty()) top.fail("compasses", "at least one compass is required");
  if (s.totalStations() > kMaxSimulatedStations)
    top.fail("compasses", "the compasses' stations add up to " + std::to_string(s.totalStations()) +
                              "; at most 10000");
  readCast(top.map("cast"), &s);
  readPackage(top.map("package"), &s);
  readDrift(top.map("drift"), &s);
  readOcean(top.map("ocean"), &s);
  readSadcp(top.map("sadcp"), &s);
  top.finish();
  return s;
}

Scenario readScenario(const std::string& path) {
  return scenarioFromYaml(loadYamlFile(path), path, folderOf(path));
}

}  // namespace compasscal
