#include "compasscal/app/cruise_config.h"

#include <glob.h>
#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "compasscal/io/bounded_file.h"
#include "compasscal/io/magnetic_field.h"
#include "compasscal/io/yaml_fields.h"

namespace compasscal {

const std::vector<EnumName<LadcpFormat>>& enumNames(LadcpFormat) {
  static const std::vector<EnumName<LadcpFormat>> t = {{LadcpFormat::kNetcdf, "netcdf"},
                                                       {LadcpFormat::kPd0, "pd0"}};
  return t;
}

const std::vector<EnumName<SadcpFormat>>& enumNames(SadcpFormat) {
  static const std::vector<EnumName<SadcpFormat>> t = {{SadcpFormat::kCodasNetcdf, "codas_netcdf"},
                                                       {SadcpFormat::kCodasMat, "codas_mat"}};
  return t;
}

const std::vector<EnumName<NavigationSource>>& enumNames(NavigationSource) {
  static const std::vector<EnumName<NavigationSource>> t = {
      {NavigationSource::kSadcp, "sadcp"},
      {NavigationSource::kCtd, "ctd"},
      {NavigationSource::kCtdHeader, "ctd_header"},
      {NavigationSource::kCsv, "csv"}};
  return t;
}

int CruiseConfig::segmentCount() const {
  return segments.empty() ? 1 : static_cast<int>(segments.size());
}

const std::string& CruiseConfig::segmentName(int index) const {
  static const std::string all = "all";
  return segments.empty() ? all : segments.at(index).name;
}

bool CruiseConfig::hardIronWalkEnabled() const {
  return hard_iron_walk.walk_auto || hard_iron_walk.walk_nT_per_sqrt_day > 0;
}

bool ConstantSettings::IsValid(std::string* error) const {
  if (scan_step_deg >= 0.01 && scan_step_deg <= 45) return true;
  if (error) *error = "scan_step_deg must be in [0.01, 45] deg";
  return false;
}

namespace {

/// The first settings struct of the config that is not valid: false with
/// "Name: reason" in *error.
bool settingsValid(const CruiseConfig& c, std::string* error) {
  std::string why;
  auto each = [&](bool ok, const char* name) {
    if (!ok && error) *error = std::string(name) + ": " + why;
    return ok;
  };
  // (a fit switched off is not checked: walk_nT_per_sqrt_day 0 is how the
  // hard-iron walk is switched off)
  return each(c.raw.IsValid(&why), "RawStationOptions") &&
         each(c.reduction.IsValid(&why), "ReductionSettings") &&
         each(c.grid.IsValid(&why), "GridSettings") &&
         each(c.constant.IsValid(&why), "ConstantSettings") &&
         each(!c.joint_enabled || c.joint.IsValid(&why), "JointFitSettings") &&
         each(!c.hard_iron_enabled || c.hard_iron.IsValid(&why), "HardIronFitSettings") &&
         each(!c.hard_iron_enabled || !c.hardIronWalkEnabled() || c.hard_iron_walk.IsValid(&why),
              "HardIronWalkSettings") &&
         each(!c.card.enabled || c.card.IsValid(&why), "DeviationCardSettings") &&
         each(!c.compare.enabled || c.compare.IsValid(&why), "ComparisonSettings");
}

}  // namespace

bool CruiseConfig::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!enumValid(ladcp_format, "ladcp_format", error) ||
      !enumValid(sadcp_format, "sadcp_format", error) ||
      !enumValid(navigation, "navigation", error) ||
      !enumValid(cast_correlation, "cast_correlation", error))
    return false;
  for (CastWindow w : fit_casts)
    if (w != CastWindow::kDown && w != CastWindow::kUp && w != CastWindow::kMean)
      return fail("fit_casts: each must be down, up or mean");
  for (const SegmentSpec& g : segments)
    if (g.first_station > g.last_station)
      return fail("segment '" + g.name + "': first station after its last");
  return settingsValid(*this, error);
}

int CruiseConfig::segmentOf(int station) const {
  if (segments.empty()) return 0;
  for (std::size_t i = 0; i < segments.size(); ++i)
    if (station >= segments[i].first_station && station <= segments[i].last_station)
      return static_cast<int>(i);
  return -1;
}

namespace {

/// inputs.sadcp given as the word none: no shipboard ADCP.
bool sadcpNone(const YamlMap& in) {
  return in.has("sadcp") && in.isScalar("sadcp") && in.text("sadcp", "") == "none";
}

/// An option's value by its name (enum_names.h); the fallback when absent.
template <class E>
E option(const YamlMap& m, const std::string& key, E fallback) {
  if (!m.has(key)) return fallback;
  const std::string name = m.text(key, "");
  E value = fallback;
  if (!parseEnum(name, &value))
    m.fail(key, "expected " + enumChoices<E>() + ", got '" + name + "'");
  return value;
}

bool fileExists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}
/// "file not found: P", "is a named pipe (FIFO), not a regular file: P", ...
/// for an input that is not a regular file (io/bounded_file.h).
std::string fileProblem(const std::string& p) { return notARegularFile(p) + ": " + p; }
bool folderExists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

/// Do two paths name the same file (device and inode)?
bool sameFile(const std::string& a, const std::string& b) {
  struct stat sa, sb;
  return ::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0 && sa.st_dev == sb.st_dev &&
         sa.st_ino == sb.st_ino;
}
std::string formatNumber(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", x);
  return b;
}

// Bounds of the config's counts and lengths (README "Limits"), so that no
// value can make a run allocate or loop without bound.
constexpr double kMaxPatternStations = 100000;   ///< stations in one pattern
constexpr double kMinDepthCellM = 0.5, kMaxDepthCellM = 100;
constexpr double kMaxReferenceBin = 255;         ///< PD0 has at most 255 cells
constexpr double kMinScanStepDeg = 0.01;         ///< 36 000 steps per turn
constexpr double kMaxLayerDepthM = 12000;        ///< deeper than any ocean
constexpr double kMaxLagS = 3600;
constexpr int kMaxIterations = 100000;

/// [first, last] station numbers: whole numbers 0..kMaxStationNumber,
/// first <= last; what names the list in the message.
std::pair<int, int> stationRange(const YamlMap& m, const std::string& key, const char* what) {
  const auto st = m.numbers(key, 2, {});
  if (st.empty()) m.fail(key, std::string("required [first, last] ") + what);
  for (double x : st)
    if (!(x >= 0 && x <= kMaxStationNumber && x == std::floor(x)))
      m.fail(key, "station numbers are whole numbers from 0 to 999999999, got " +
                      formatNumber(x));
  if (st[1] < st[0])
    m.fail(key, std::string("empty ") + what + ": last station " + formatNumber(st[1]) +
                    " is before first " + formatNumber(st[0]));
  return {static_cast<int>(st[0]), static_cast<int>(st[1])};
}

bool hasStationPlaceholder(const std::string& pattern) {
  for (const char* tok : {"{station:03d}", "{station:02d}", "{station}"})
    if (pattern.find(tok) != std::string::npos) return true;
  return false;
}

std::vector<std::string> expandGlob(const std::string& pattern) {
  glob_t g;
  std::vector<std::string> out;
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
    for (std::size_t i = 0; i < g.gl_pathc; ++i)
      // a folder is no cast; any other match that is no regular file (a
      // FIFO) is refused by its reader, naming it: a skipped station
      if (!folderExists(g.gl_pathv[i])) out.push_back(g.gl_pathv[i]);
  ::globfree(&g);
  std::sort(out.begin(), out.end());
  return out;
}

/// model.card (the deviation cards) and model.compare (the model choice).
void readCardSettings(const YamlMap& m, CruiseConfig* c) {
  YamlMap k = m.map("card");
  DeviationCardSettings& d = c->card;
  d.enabled = k.boolean("enabled", d.enabled);
  d.loss = option(k, "loss", c->hard_iron.loss);
  d.loss_scale_cm_s = k.number("loss_scale_cm_s", c->hard_iron.loss_scale_cm_s);
  if (!(d.loss_scale_cm_s > 0)) k.fail("loss_scale_cm_s", "must be > 0");
  d.walk = k.boolean("walk", d.walk);
  d.walk_hard_iron_nT = c->hard_iron_walk.walk_nT_per_sqrt_day > 0
                            ? c->hard_iron_walk.walk_nT_per_sqrt_day
                            : d.walk_hard_iron_nT;
  d.walk_first_harmonic_deg = c->joint.auto_q ? d.walk_first_harmonic_deg : c->joint.q_deg;
  struct Walk {
    const char* key;
    double* value;
  };
  for (const Walk& w : {Walk{"walk_const_deg", &d.walk_const_deg},
                        Walk{"walk_hard_iron_nT", &d.walk_hard_iron_nT},
                        Walk{"walk_soft_iron", &d.walk_soft_iron},
                        Walk{"walk_first_harmonic_deg", &d.walk_first_harmonic_deg},
                        Walk{"walk_second_harmonic_deg", &d.walk_second_harmonic_deg}}) {
    *w.value = k.number(w.key, *w.value);
    if (!(*w.value > 0)) k.fail(w.key, "must be > 0 (per sqrt(day), or per station)");
  }
  d.drift_steps_per_day = k.number("drift_steps_per_day", d.drift_steps_per_day);
  if (!(d.drift_steps_per_day >= 0)) k.fail("drift_steps_per_day", "must be >= 0 (0: no drift)");
  k.finish();
  YamlMap q = m.map("compare");
  c->compare.enabled = q.boolean("enabled", c->compare.enabled);
  c->compare.folds = q.integer("folds", c->compare.folds);
  if (c->compare.folds < 2) q.fail("folds", "must be >= 2");
  c->compare.rule = option(q, "rule", c->compare.rule);
  c->compare.loss_scale_cm_s = c->joint.loss_scale_cm_s;
  q.finish();
}

/// head down (up) with up (down) files given: those files give the compass
/// comparison and the heads' statistics only, not shear (a note, since a
/// down-only run of a dual-head cruise is a fair choice).
void noteUnprocessedHead(CruiseConfig* c) {
  if (c->raw.head == LadcpHead::kBoth) return;
  const bool down = c->raw.head == LadcpHead::kDown;
  int n = 0;
  for (const RawStationSpec& r : c->raw_stations) n += !(down ? r.up : r.down).empty();
  if (n == 0) return;
  const std::string other = down ? "up" : "down";
  c->notes.push_back("inputs.ladcp.head is " + std::string(enumName(c->raw.head)) + ": the " +
                     other + " files given (" + std::to_string(n) + " stations) serve the " +
                     "compass comparison and the heads' statistics only, not the shear; head: "
                     "both uses both heads");
}

/// inputs.ladcp with format pd0: the head and the files of each station.
void parseRawStations(const YamlMap& l, const std::string& file, const std::string& folder,
                      CruiseConfig* out) {
  CruiseConfig& c = *out;
  c.raw.head = option(l, "head", LadcpHead::kDown);
  if (l.has("up_compass") && c.raw.head != LadcpHead::kBoth)
    l.fail("up_compass", "only with head: both");
  c.raw.up_compass = option(l, "up_compass", c.raw.up_compass);
  auto checkFile = [&](const std::string& key, const std::string& p) {
    if (!p.empty() && !fileExists(p)) l.fail(key, fileProblem(p));
  };
  if (l.has("stations") && !l.node("stations").IsSequence()) {
    l.fail("stations", "expected a list of {station, down, up, ctd}");
  }
  if (l.has("pattern")) {
    // pattern: {down: "raw/STA_{station:03d}_01m.000", up: ..., ctd: ...}
    YamlMap pm = l.map("pattern");
    const std::string pd = pm.text("down", ""), pu = pm.text("up", ""),
                      pc = pm.requiredText("ctd");
    const auto range = stationRange(pm, "stations", "station numbers");
    if (range.second - double(range.first) + 1 > kMaxPatternStations)
      pm.fail("stations", "more than 100000 stations in one pattern");
    if (range.second > range.first)
      for (const auto& [key, pat] : {std::pair<const char*, std::string>{"down", pd},
                                     {"up", pu}, {"ctd", pc}})
        if (!pat.empty() && !hasStationPlaceholder(pat))
          pm.fail(key, "'" + pat + "' has no {station}, {station:02d} or {station:03d}: "
                       "every station would read the same file");
    if (!pd.empty() && pd == pu) pm.fail("up", "the same file pattern as down");
    if (c.raw.head != LadcpHead::kUp && pd.empty())
      pm.fail("down", std::string("inputs.ladcp.head is ") + enumName(c.raw.head) +
                          ": give the down-looking head's file pattern");
    if (c.raw.head != LadcpHead::kDown && pu.empty())
      pm.fail("up", std::string("inputs.ladcp.head is ") + enumName(c.raw.head) +
                        ": give the up-looking head's file pattern (or head: down)");
    pm.finish();
    auto fill = [](const std::string& pat, int n) {
      std::string out = pat;
      for (const char* tok : {"{station:03d}", "{station:02d}", "{station}"}) {
        const auto p = out.find(tok);
        if (p == std::string::npos) continue;
        char buf[16];
        const std::string t = tok;
        std::snprintf(buf, sizeof buf, t == "{station:03d}" ? "%03d"
                                       : t == "{station:02d}" ? "%02d" : "%d", n);
        out.replace(p, t.size(), buf);
      }
      return out;
    };
    for (int n = range.first; n <= range.second; ++n) {
      RawStationSpec r;
      r.station = n;
      if (!pd.empty()) r.down = resolvePath(folder, fill(pd, n));
      if (!pu.empty()) r.up = resolvePath(folder, fill(pu, n));
      r.ctd = resolvePath(folder, fill(pc, n));
      c.raw_stations.push_back(r);  // missing files: that station is skipped
    }
  } else {
    int k = 0;
    std::string lacking;  // the entries without a file of a processed head
    for (const YAML::Node* sn : l.list("stations")) {
      YamlMap sm(*sn, file, "inputs.ladcp.stations[" + std::to_string(k++) + "]");
      RawStationSpec r;
      const double number = sm.number("station", 0);
      if (!(number > 0 && number <= kMaxStationNumber && number == std::floor(number)))
        sm.fail("station", "required station number, a whole number from 1 to 999999999");
      r.station = static_cast<int>(number);
      for (const auto& o : c.raw_stations)
        if (o.station == r.station)
          sm.fail("station", "station " + std::to_string(r.station) + " is listed twice");
      if (sm.has("down")) r.down = resolvePath(folder, sm.text("down", ""));
      if (sm.has("up")) r.up = resolvePath(folder, sm.text("up", ""));
      r.ctd = resolvePath(folder, sm.requiredText("ctd"));
      if (r.down.empty() && r.up.empty()) sm.fail("down", "give the down and/or up PD0 file");
      const bool lacks_down = c.raw.head != LadcpHead::kUp && r.down.empty();
      if (lacks_down || (c.raw.head != LadcpHead::kDown && r.up.empty()))
        lacking += (lacking.empty() ? "" : ", ") + std::string("stations[") +
                   std::to_string(k - 1) + "] (station " + std::to_string(r.station) + ": no " +
                   (lacks_down ? "down" : "up") + ")";
      sm.finish();
      if (!r.down.empty() && (r.down == r.up || sameFile(r.down, r.up)))
        sm.fail("up", "the same file as down (" + r.down + ")");
      checkFile("stations", r.down);
      checkFile("stations", r.up);
      checkFile("stations", r.ctd);
      c.raw_stations.push_back(r);
    }
    if (!lacking.empty())
      l.fail("stations", std::string("inputs.ladcp.head is ") + enumName(c.raw.head) +
                             " but these entries lack a file for it: " + lacking);
  }
  if (c.raw_stations.empty()) l.fail("stations", "no stations listed (stations or pattern)");
  noteUnprocessedHead(&c);
  c.ladcp_pattern = l.has("pattern") ? "pattern" : "stations";
}

/// The config's `inputs` section.
void parseInputs(const YamlMap& top, const std::string& file, const std::string& folder,
                 CruiseConfig* out) {
  CruiseConfig& c = *out;
  YamlMap in = top.map("inputs");
  if (in.has("simulate")) {
    c.simulate = true;
    if (in.isScalar("simulate")) {
      const std::string sp = resolvePath(folder, in.text("simulate", ""));
      if (!fileExists(sp)) in.fail("simulate", "scenario " + fileProblem(sp));
      c.scenario = readScenario(sp);
    } else {
      c.scenario = scenarioFromYaml(in.node("simulate"), file, folder);
    }
    if (in.has("ladcp") || (in.has("sadcp") && !sadcpNone(in)))
      in.fail("simulate", "give either simulate or ladcp/sadcp files, not both "
                          "(sadcp: none drops the simulated SADCP)");
    if (in.has("sadcp")) c.use_sadcp = false;
  } else {
    YamlMap l = in.map("ladcp");
    c.ladcp_format = option(l, "format", c.ladcp_format);
    if (c.ladcp_format == LadcpFormat::kNetcdf) {
      c.ladcp_pattern = l.requiredText("files");
      c.ladcp_files = expandGlob(resolvePath(folder, c.ladcp_pattern));
      if (c.ladcp_files.empty())
        l.fail("files", "no file matches '" + resolvePath(folder, c.ladcp_pattern) + "'");
    } else {
      parseRawStations(l, file, folder, &c);
    }
    l.finish();
    YamlMap ct = in.map("ctd");
    if (ct.isScalar("lag_s") && ct.text("lag_s", "") == "auto") {
      c.raw.lag_auto = true;
    } else if (ct.has("lag_s")) {
      c.raw.lag_auto = false;
      c.raw.lag_s = ct.number("lag_s", 0);
      if (!(std::fabs(c.raw.lag_s) <= RawStationOptions::kMaxGivenLagS))
        ct.fail("lag_s", "must be auto or within +-86400 s (a day: a clock set to another time "
                         "zone is at most 14 h off)");
    }
    c.raw.max_lag_s = ct.number("max_lag_s", c.raw.max_lag_s);
    if (!(c.raw.max_lag_s > 0 && c.raw.max_lag_s <= kMaxLagS))
      ct.fail("max_lag_s", "must be in (0, 3600] s");
    c.raw.ctd_time = option(ct, "time_reference", CnvTimeReference::kAuto);
    ct.finish();
    if (!in.has("sadcp") || sadcpNone(in)) {
      c.use_sadcp = false;  // LADCP-only evidence (docs/design.md §14)
    } else {
    YamlMap s = in.map("sadcp");
    c.sadcp_format = option(s, "format", c.sadcp_format);
    c.sadcp_file = resolvePath(folder, s.requiredText("file"));
    if (!fileExists(c.sadcp_file)) s.fail("file", fileProblem(c.sadcp_file));
    for (const std::string& f : c.ladcp_files)
      if (sameFile(f, c.sadcp_file))
        throw ConfigError(file + ": key 'inputs.ladcp.files': '" + c.ladcp_pattern +
                          "' matches the SADCP file " + c.sadcp_file +
                          ": narrow the pattern to the LADCP casts");
    c.sadcp_year = s.integer("year", 0);
    if (c.sadcp_year != 0 && (c.sadcp_year < 1900 || c.sadcp_year > 2200))
      s.fail("year", "expected a year 1900..2200");
    s.finish();
    }
  }
  c.navigation = option(in, "navigation", c.navigation);
  if (c.navigation == NavigationSource::kCsv) {
    c.navigation_file = resolvePath(folder, in.requiredText("navigation_file"));
    if (!fileExists(c.navigation_file))
      in.fail("navigation_file", fileProblem(c.navigation_file));
  } else if ((c.navigation == NavigationSource::kCtd ||
              c.navigation == NavigationSource::kCtdHeader) &&
             !c.simulate && c.ladcp_format != LadcpFormat::kPd0) {
    in.fail("navigation", std::string("navigation ") + enumName(c.navigation) +
                              " needs raw inputs (inputs.ladcp.format pd0 with CTD files)");
  } else if (c.navigation == NavigationSource::kSadcp && !c.simulate && !c.use_sadcp) {
    in.fail("navigation", "navigation sadcp (the default) needs inputs.sadcp; without a "
                          "shipboard ADCP give navigation ctd, ctd_header or csv");
  }
  if (in.has("truth")) {
    c.truth_file = resolvePath(folder, in.text("truth", ""));
    if (!fileExists(c.truth_file)) in.fail("truth", fileProblem(c.truth_file));
  }
  in.finish();
}

/// The config's `magnetic` section.
void parseMagnetic(const YamlMap& top, const std::string& folder, CruiseConfig* out) {
  CruiseConfig& c = *out;
  YamlMap m = top.map("magnetic");
  if (m.has("declination_deg")) {
    c.declination_from_model = false;
    c.declination_deg = m.number("declination_deg", 0);
    if (c.declination_deg < -180 || c.declination_deg > 180)
      m.fail("declination_deg", "must be in [-180, 180]");
  }
  if (m.has("declination_deg") && (m.has("model") || m.has("model_path")))
    m.fail("declination_deg",
           "give either magnetic.model (and model_path) or magnetic.declination_deg, not both");
  c.magnetic_model = m.text("model", c.magnetic_model);
  if (m.has("model_path")) {
    c.magnetic_path = resolvePath(folder, m.text("model_path", ""));
    if (!folderExists(c.magnetic_path))
      m.fail("model_path", "folder not found: " + c.magnetic_path);
  }
  m.finish();
}

/// The config's `virtual_casts` section.
void parseVirtualCasts(const YamlMap& top, CruiseConfig* out) {
  CruiseConfig& c = *out;
  YamlMap v = top.map("virtual_casts");
  ReductionSettings& r = c.reduction;
  r.down_window_s = 60.0 * v.number("down_minutes", r.down_window_s / 60.0);
  if (!(r.down_window_s > 0)) v.fail("down_minutes", "must be > 0");
  r.up_window_s = 60.0 * v.number("up_minutes", r.up_window_s / 60.0);
  if (!(r.up_window_s > 0)) v.fail("up_minutes", "must be > 0");
  const auto layer = v.numbers("sadcp_layer_m", 2, {r.layer_top_m, r.layer_bottom_m});
  if (!(layer[0] >= 0 && layer[1] > layer[0] && layer[1] <= kMaxLayerDepthM))
    v.fail("sadcp_layer_m", "expected [top, bottom] with 0 <= top < bottom <= 12000 m");
  r.layer_top_m = layer[0];
  r.layer_bottom_m = layer[1];
  r.sadcp_sigma_floor = v.number("sadcp_sigma_floor_m_s", r.sadcp_sigma_floor);
  if (!(r.sadcp_sigma_floor > 0)) v.fail("sadcp_sigma_floor_m_s", "must be > 0");
  r.sadcp_time_slack_s = v.number("sadcp_time_slack_s", r.sadcp_time_slack_s);
  if (!(r.sadcp_time_slack_s >= 0)) v.fail("sadcp_time_slack_s", "must be >= 0");
  r.sadcp_max_distance_km = v.number("sadcp_max_distance_km", r.sadcp_max_distance_km);
  if (!(r.sadcp_max_distance_km > 0)) v.fail("sadcp_max_distance_km", "must be > 0");
  r.barotropic = option(v, "barotropic", r.barotropic);
  c.fit_casts.clear();
  for (const auto& name : v.texts("fit", {"down", "up", "mean"})) {
    try {
      c.fit_casts.push_back(windowFromName(name));
    } catch (const std::exception& e) {
      v.fail("fit", e.what());
    }
    if (std::count(c.fit_casts.begin(), c.fit_casts.end(), c.fit_casts.back()) > 1)
      v.fail("fit", "'" + name + "' is listed twice (each virtual cast enters the fits once)");
  }
  if (c.fit_casts.empty()) v.fail("fit", "at least one virtual cast is needed");
  c.cast_correlation = option(v, "correlation", c.cast_correlation);
  v.finish();
}

/// The config's `reduction` section.
void parseReduction(const YamlMap& top, CruiseConfig* out) {
  CruiseConfig& c = *out;
  YamlMap r = top.map("reduction");
  ReductionSettings& s = c.reduction;
  s.depth_cell_m = r.number("depth_cell_m", s.depth_cell_m);
  if (!(s.depth_cell_m >= kMinDepthCellM && s.depth_cell_m <= kMaxDepthCellM))
    r.fail("depth_cell_m", "must be in [0.5, 100] m");
  const auto ref = r.numbers("reference_bins", 2,
                             {double(s.reference_bin_first), double(s.reference_bin_last)});
  if (!(ref[0] >= 1 && ref[1] >= ref[0] && ref[1] <= kMaxReferenceBin &&
        ref[0] == std::floor(ref[0]) && ref[1] == std::floor(ref[1])))
    r.fail("reference_bins",
           "expected [first, last] 1-based bins, whole numbers with 1 <= first <= last <= 255");
  s.reference_bin_first = static_cast<int>(ref[0]);
  s.reference_bin_last = static_cast<int>(ref[1]);
  s.nav_max_gap_s = r.number("navigation_max_gap_s", s.nav_max_gap_s);
  if (!(s.nav_max_gap_s > 0)) r.fail("navigation_max_gap_s", "must be > 0");
  s.min_ensembles = r.integer("min_ensembles", s.min_ensembles);
  if (s.min_ensembles < 2) r.fail("min_ensembles", "must be >= 2");
  s.oscillation_harmonics = option(r, "oscillation_harmonics", s.oscillation_harmonics);
  r.finish();
}

/// The config's `segments` section.
void parseSegments(const YamlMap& top, const std::string& file, CruiseConfig* out) {
  CruiseConfig& c = *out;
  int k = 0;
  for (const YAML::Node* sn : top.list("segments")) {
    YamlMap s(*sn, file, "segments[" + std::to_string(k++) + "]");
    SegmentSpec seg;
    seg.name = s.requiredText("name");
    const auto st = stationRange(s, "stations", "segment");
    seg.first_station = st.first;
    seg.last_station = st.second;
    s.finish();
    for (const auto& o : c.segments)
      if (seg.first_station <= o.last_station && o.first_station <= seg.last_station)
        s.fail("stations", "segment '" + seg.name + "' overlaps segment '" + o.name + "'");
      else if (o.name == seg.name)
        s.fail("name", "segment name '" + seg.name + "' is used twice");
    c.segments.push_back(seg);
  }
}

/// model.joint.oscillation_sigma_factors: 1 to 12 factors, each in
/// [0.1, 10], on the heading-oscillation evidence's stated sigmas (the
/// evidence chooses among them with the walk's step); by default the
/// settings' ladder with q_deg: auto, [1] with a fixed step.
std::vector<double> sigmaFactors(const YamlMap& j, bool auto_q) {
  const std::vector<double> fallback =
      auto_q ? defaultOscillationSigmaFactors() : std::vector<double>{1.0};
  const std::vector<double> f = j.numbers("oscillation_sigma_factors", -1, fallback);
  if (f.empty() || f.size() > 12)
    j.fail("oscillation_sigma_factors", "give 1 to 12 factors");
  for (double x : f)
    if (!(x >= 0.1 && x <= 10)) j.fail("oscillation_sigma_factors", "each factor must be in [0.1, 10]");
  return f;
}

/// The config's `model` section.
void parseModel(const YamlMap& top, CruiseConfig* out) {
  CruiseConfig& c = *out;
  YamlMap m = top.map("model");
  YamlMap g = m.map("grid");
  c.grid.step_deg = g.number("step_deg", c.grid.step_deg);
  if (!(c.grid.step_deg > 0)) g.fail("step_deg", "must be > 0");
  c.grid.range_deg = g.number("range_deg", c.grid.range_deg);
  if (!(c.grid.range_deg > 0 && c.grid.range_deg <= 170))
    g.fail("range_deg", "must be in (0, 170]");
  if (c.grid.range_deg / c.grid.step_deg > 200)
    g.fail("step_deg", "more than 401 x 401 grid points: use a larger step");
  c.grid.running_mean = g.integer("running_mean", c.grid.running_mean);
  if (c.grid.running_mean < 1) g.fail("running_mean", "must be a whole number >= 1");
  g.finish();
  YamlMap k = m.map("constant");
  c.constant.scan_step_deg = k.number("scan_step_deg", c.constant.scan_step_deg);
  if (!(c.constant.scan_step_deg >= kMinScanStepDeg && c.constant.scan_step_deg <= 45))
    k.fail("scan_step_deg", "must be in [0.01, 45] deg");
  k.finish();
  YamlMap j = m.map("joint");
  JointFitSettings& js = c.joint;
  c.joint_enabled = j.boolean("enabled", true);
  js.loss = option(j, "loss", js.loss);
  js.loss_scale_cm_s = j.number("loss_scale_cm_s", js.loss_scale_cm_s);
  if (!(js.loss_scale_cm_s > 0)) j.fail("loss_scale_cm_s", "must be > 0");
  if (j.isScalar("q_deg") && j.text("q_deg", "") == "auto") {
    js.auto_q = true;
  } else if (j.has("q_deg")) {
    js.auto_q = false;  // a fixed step
    js.q_deg = j.number("q_deg", js.q_deg);
    if (!(js.q_deg > 0)) j.fail("q_deg", "must be > 0 or auto");
  }
  js.step = option(j, "step", js.step);
  js.zero_prior_deg = j.number("zero_prior_deg", js.zero_prior_deg);
  if (!(js.zero_prior_deg > 0)) j.fail("zero_prior_deg", "must be > 0");
  js.start = option(j, "start", js.start);
  js.max_iterations = j.integer("max_iterations", js.max_iterations);
  if (js.max_iterations < 1 || js.max_iterations > kMaxIterations)
    j.fail("max_iterations", "must be in 1..100000");
  js.function_tolerance = j.number("function_tolerance", js.function_tolerance);
  if (!(js.function_tolerance > 0 && js.function_tolerance < 1))
    j.fail("function_tolerance", "must be in (0, 1)");
  js.scale_by_noise = j.boolean("scale_by_noise", js.scale_by_noise);
  js.heading_oscillation = j.boolean("heading_oscillation", js.heading_oscillation);
  js.oscillation_sigma_factors = sigmaFactors(j, js.auto_q);
  if (!js.auto_q && js.oscillation_sigma_factors != std::vector<double>{1.0})
    j.fail("oscillation_sigma_factors",
           "needs q_deg: auto (the factors are chosen with the step by its evidence)");
  js.oscillation_scatter_floor = j.boolean("oscillation_scatter_floor", js.oscillation_scatter_floor);
  js.drift_prior = j.number("drift_deg_per_day", js.drift_prior);
  if (!(js.drift_prior >= 0)) j.fail("drift_deg_per_day", "must be >= 0 (0: a walk without drift)");
  js.covariance = option(j, "covariance", js.covariance);
  j.finish();
  YamlMap h = m.map("hard_iron");
  c.hard_iron_enabled = h.boolean("enabled", true);
  HardIronWalkSettings& hw = c.hard_iron_walk;
  c.hard_iron.loss = hw.loss = option(h, "loss", c.hard_iron.loss);
  c.hard_iron.loss_scale_cm_s = h.number("loss_scale_cm_s", c.hard_iron.loss_scale_cm_s);
  if (!(c.hard_iron.loss_scale_cm_s > 0)) h.fail("loss_scale_cm_s", "must be > 0");
  hw.loss_scale_cm_s = c.hard_iron.loss_scale_cm_s;
  if (h.isScalar("walk_nT_per_sqrt_day") && h.text("walk_nT_per_sqrt_day", "") == "auto") {
    hw.walk_auto = true;
  } else if (h.has("walk_nT_per_sqrt_day")) {
    hw.walk_auto = false;  // a fixed walk
    hw.walk_nT_per_sqrt_day = h.number("walk_nT_per_sqrt_day", hw.walk_nT_per_sqrt_day);
    if (!(hw.walk_nT_per_sqrt_day >= 0))
      h.fail("walk_nT_per_sqrt_day", "must be >= 0 (0: one field per segment) or auto");
  }
  hw.drift_nT_per_day = h.number("drift_nT_per_day", hw.drift_nT_per_day);
  if (!(hw.drift_nT_per_day >= 0))
    h.fail("drift_nT_per_day", "must be >= 0 (0: a walk without drift)");
  // the walk's step and solver follow the joint fit's
  hw.step = js.step;
  hw.max_iterations = js.max_iterations;
  hw.function_tolerance = js.function_tolerance;
  hw.scale_by_noise = js.scale_by_noise;
  hw.covariance = js.covariance;
  hw.heading_oscillation = js.heading_oscillation;
  hw.oscillation_sigma_factors = js.oscillation_sigma_factors;
  hw.oscillation_scatter_floor = js.oscillation_scatter_floor;
  h.finish();
  readCardSettings(m, &c);
  m.finish();
}

/// The config's `output` section.
void parseOutput(const YamlMap& top, const std::string& folder, CruiseConfig* out) {
  CruiseConfig& c = *out;
  YamlMap o = top.map("output");
  c.output_folder = resolvePath(folder, o.text("folder", "out/" + c.cruise));
  o.finish();
}

CruiseConfig parse(const YAML::Node& root, const std::string& file,
                   const std::string& folder) {
  CruiseConfig c;
  c.file = file;
  c.folder = folder;
  YamlMap top(root, file, "");
  c.cruise = top.text("cruise", c.cruise);
  // the name becomes a folder name (out/<cruise>, a batch's DIR/<cruise>)
  if (c.cruise.empty() || c.cruise == "." || c.cruise == ".." ||
      c.cruise.find_first_of("/\\") != std::string::npos ||
      std::any_of(c.cruise.begin(), c.cruise.end(),
                  [](char ch) { return static_cast<unsigned char>(ch) < 0x20; }))
    top.fail("cruise", "'" + c.cruise + "' is used as a folder name: no '/', '\\', control "
                       "characters, '.' or '..'");
  parseInputs(top, file, folder, &c);
  parseMagnetic(top, folder, &c);
  parseVirtualCasts(top, &c);
  parseReduction(top, &c);
  parseSegments(top, file, &c);
  parseModel(top, &c);
  parseOutput(top, folder, &c);
  top.finish();
  return c;
}

}  // namespace

CruiseConfig withoutSadcp(CruiseConfig c) {
  c.use_sadcp = false;
  if (!c.simulate && c.navigation == NavigationSource::kSadcp) {
    if (c.ladcp_format != LadcpFormat::kPd0)
      throw ConfigError(c.file + ": inputs.navigation: the navigation came from the SADCP; "
                        "without it give navigation csv");
    c.navigation = NavigationSource::kCtdHeader;
  }
  return c;
}

CruiseConfig readCruiseConfig(const std::string& path) {
  CruiseConfig c = parse(loadYamlFile(path), path, folderOf(path));
  requireMagneticModel(c);
  return c;
}

void requireMagneticModel(const CruiseConfig& c) {
  if (c.simulate || !c.declination_from_model) return;
  try {
    MagneticField probe(c.magnetic_model, c.magnetic_path);
  } catch (const std::exception& e) {
    throw ConfigError(c.file + ": key 'magnetic.model': " + e.what());
  }
}

CruiseConfig cruiseConfigFromText(const std::string& text, const std::string& file,
                                  const std::string& folder) {
  return parse(loadYamlText(text, file), file, folder);
}

}  // namespace compasscal
