// compasscal: a run's output folder read back (see output_tables.h).
#include "compasscal/report/output_tables.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <stdexcept>

#include "compasscal/core/conventions.h"
#include "compasscal/core/csv_text.h"
#include "compasscal/core/printable_text.h"
#include "compasscal/io/bounded_file.h"

namespace compasscal {

namespace {

bool fileExists(const std::string& path) { return std::ifstream(path).good(); }

std::string scalarText(const YAML::Node& n) {
  if (n.IsNull()) return "null";
  if (n.IsScalar()) return n.as<std::string>();
  if (n.IsSequence()) {
    std::string s = "[";
    for (std::size_t i = 0; i < n.size(); ++i) s += (i ? ", " : "") + scalarText(n[i]);
    return s + "]";
  }
  return "{...}";
}

// settings lines: nested maps flattened to "a.b.c", short lists inline
void flatten(const YAML::Node& n, const std::string& prefix,
             std::vector<std::pair<std::string, std::string>>* out) {
  if (n.IsMap()) {
    for (const auto& kv : n) {
      const std::string key = kv.first.as<std::string>();
      if (key == "q_by_segment" || key == "walk_by_segment" || key == "segments" ||
          key == "walk_drift")
        continue;  // shown as figures / tables of their own
      flatten(kv.second, prefix.empty() ? key : prefix + "." + key, out);
    }
    return;
  }
  if (n.IsSequence() && n.size() > 0 && n[0].IsMap()) return;
  out->emplace_back(prefix, scalarText(n));
}

double toNumber(const YAML::Node& n) {
  if (!n || n.IsNull() || !n.IsScalar()) return NAN;
  const std::string s = n.as<std::string>();
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' ? x : NAN;
}

std::string textOf(const YAML::Node& n) {
  return n && n.IsScalar() ? n.as<std::string>() : std::string();
}

/// One fit's steps per segment (a stepsJson array of run_outputs.cpp).
void stepEvidence(const YAML::Node& seq, const char* fit, const char* key, const std::string& unit,
                  std::vector<RunSummary::StepEvidence>* out) {
  if (!seq || !seq.IsSequence()) return;
  for (const auto& g : seq) {
    RunSummary::StepEvidence e;
    e.fit = fit;
    e.unit = unit;
    e.segment = textOf(g["segment"]);
    e.stations = static_cast<int>(toNumber(g["stations"]));
    e.chosen = toNumber(g[key]);
    if (g["candidates"] && g["candidates"].IsSequence())
      for (const auto& c : g["candidates"]) {
        e.step.push_back(toNumber(c[key]));
        e.m2_log_evidence.push_back(toNumber(c["m2_log_evidence"]));
        e.weight.push_back(toNumber(c["weight"]));
      }
    out->push_back(std::move(e));
  }
}

void modelChoice(const YAML::Node& j, RunSummary* s) {
  if (!j || !j.IsMap()) return;
  s->model_choice_done = j["done"] && j["done"].IsScalar() && j["done"].as<std::string>() == "true";
  s->model_choice_note = textOf(j["note"]);
  s->model_choice_folds = static_cast<int>(toNumber(j["folds"]));
  if (!j["segments"] || !j["segments"].IsSequence()) return;
  for (const auto& g : j["segments"]) {
    RunSummary::SegmentChoice c;
    c.segment = textOf(g["segment"]);
    c.recommended = textOf(g["recommended"]);
    c.set_aside = textOf(g["set_aside"]);
    c.set_aside_model = textOf(g["set_aside_model"]);
    if (g["scores"] && g["scores"].IsSequence())
      for (const auto& m : g["scores"])
        c.scores.push_back({textOf(m["model"]), textOf(m["note"]), toNumber(m["cv"]),
                            toNumber(m["delta"]), toNumber(m["delta_se"]),
                            static_cast<int>(toNumber(m["stations"]))});
    s->model_choice.push_back(std::move(c));
  }
}

}  // namespace

int CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

const std::string& CsvTable::text(std::size_t row, const std::string& name) const {
  static const std::string kEmpty;
  const int c = column(name);
  return c < 0 || row >= rows.size() ? kEmpty : rows[row][static_cast<std::size_t>(c)];
}

double CsvTable::number(std::size_t row, const std::string& name) const {
  const std::string& s = text(row, name);
  if (s.empty()) return NAN;
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' ? x : NAN;
}

std::vector<double> CsvTable::numbers(const std::string& name) const {
  std::vector<double> v(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) v[i] = number(i, name);
  return v;
}

namespace {

/// The most an output folder's table or summary.json is read, bytes (a
/// 10 000-station run's stations.csv is about 11 MB).
constexpr std::size_t kMaxOutputFileBytes = std::size_t{1} << 30;

/// The whole file, bounded (io/bounded_file.h); errors name it.
std::string outputFileText(const std::string& path) {
  try {
    return readBoundedFile(path, kMaxOutputFileBytes, "a 10 000-station run's stations.csv is about 11 MB");
  } catch (const BoundedReadError& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

}  // namespace

CsvTable readCsvTable(const std::string& path) {
  std::istringstream in(outputFileText(path));
  CsvTable t;
  t.source = path;
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ": empty (no header line)");
  t.columns = splitCsvLine(line);
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line == "\r") continue;
    auto cells = splitCsvLine(line);
    if (cells.size() != t.columns.size())
      throw std::runtime_error(path + ": line " + std::to_string(n) + " has " +
                               std::to_string(cells.size()) + " cells, the header " +
                               std::to_string(t.columns.size()));
    t.rows.push_back(std::move(cells));
  }
  return t;
}

bool stepIdentified(const RunSummary::StepEvidence& e) {
  if (e.step.size() < 2 || e.stations < 2) return false;
  double lo = INFINITY, hi = -INFINITY;
  for (double v : e.m2_log_evidence)
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  return hi - lo > 1e-6;
}

RunSummary readRunSummary(const std::string& path) {
  const std::string text = outputFileText(path);
  YAML::Node j;
  try {
    j = YAML::Load(text);  // JSON is YAML
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": not readable as JSON: " + e.what());
  }
  RunSummary s;
  auto str = [&](const char* k) { return j[k] && j[k].IsScalar() ? j[k].as<std::string>() : ""; };
  s.software = str("software");
  s.cruise = str("cruise");
  s.config = str("config");
  s.declination = str("declination");
  if (j["counts"]) {
    s.stations = static_cast<int>(toNumber(j["counts"]["stations"]));
    s.used = static_cast<int>(toNumber(j["counts"]["used"]));
    s.skipped = static_cast<int>(toNumber(j["counts"]["skipped"]));
  }
  if (j["skipped"] && j["skipped"].IsSequence())
    for (const auto& k : j["skipped"])
      s.skipped_stations.push_back({static_cast<int>(toNumber(k["station"])),
                                    k["source"] ? k["source"].as<std::string>() : "",
                                    k["reason"] ? k["reason"].as<std::string>() : ""});
  if (j["warnings"] && j["warnings"].IsSequence())
    for (const auto& w : j["warnings"]) s.warnings.push_back(w.as<std::string>());
  if (j["station_warnings"] && j["station_warnings"].IsSequence())
    for (const auto& w : j["station_warnings"])
      s.station_warnings.push_back({static_cast<int>(toNumber(w["station"])),
                                    w["warning"] ? w["warning"].as<std::string>() : ""});
  for (const char* key : {"inputs", "settings", "joint", "joint_constant", "hard_iron"})
    if (j[key]) flatten(j[key], key, &s.settings);
  if (j["settings"]) {
    s.down_minutes = toNumber(j["settings"]["down_minutes"]);
    s.up_minutes = toNumber(j["settings"]["up_minutes"]);
  }
  // the walks' time step: per sqrt(day), or per station (model.joint.step)
  const bool per_station = j["joint"] && textOf(j["joint"]["step"]) == "per station";
  const std::string deg = per_station ? "deg per station" : "deg per sqrt(day)";
  if (j["joint"])
    stepEvidence(j["joint"]["q_by_segment"], "sinusoid", "q_deg", deg, &s.step_evidence);
  if (j["joint_constant"])
    stepEvidence(j["joint_constant"]["q_by_segment"], "constant", "q_deg", deg, &s.step_evidence);
  modelChoice(j["model_choice"], &s);
  if (j["hard_iron"]) {
    const bool hi_station = textOf(j["hard_iron"]["walk_time_step"]) == "station";
    stepEvidence(j["hard_iron"]["walk_by_segment"], "hard_iron", "walk_nT",
                 hi_station ? "nT per station" : "nT per sqrt(day)", &s.step_evidence);
    s.hard_iron_done = j["hard_iron"]["done"] && j["hard_iron"]["done"].as<bool>();
    const YAML::Node segs = j["hard_iron"]["segments"];
    if (segs && segs.IsSequence())
      for (const auto& g : segs)
        s.hard_iron_segments.push_back({g["segment"] ? g["segment"].as<std::string>() : "",
                                        toNumber(g["bf_nT"]), toNumber(g["br_nT"])});
  }
  return s;
}

namespace {

/// Every row's station a whole number from 0 to 999999999, as a config's,
/// or -1 (an unreadable file's, its number unknown) (a file edited or cut
/// by hand: a station 1e20 made a figure's axis one PLplot cannot tick,
/// and its conversion to int undefined).
void requireStationNumbers(const CsvTable& t) {
  if (!t.has("station")) return;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const double n = t.number(i, "station");
    if (!(n >= -1 && n <= kMaxStationNumber && n == std::floor(n)))
      throw std::runtime_error(t.source + ": row " + std::to_string(i + 1) + ": station " +
                               quotedText(t.text(i, "station")) +
                               " is not a station number (a whole number from 0 to 999999999, or -1 "
                               "for an unreadable file's)");
  }
}

}  // namespace

RunOutputFolder readRunOutputFolder(const std::string& folder) {
  RunOutputFolder r;
  r.folder = folder;
  r.stations = readCsvTable(folder + "/stations.csv");
  r.table1 = readCsvTable(folder + "/table1.csv");
  r.summary = readRunSummary(folder + "/summary.json");
  for (const char* col : {"station", "segment", "skipped"})
    if (!r.stations.has(col))
      throw std::runtime_error(folder + "/stations.csv: no column '" + col + "'");
  requireStationNumbers(r.stations);
  if (fileExists(folder + "/headings.csv")) {
    r.headings = readCsvTable(folder + "/headings.csv");
    requireStationNumbers(r.headings);
    r.has_headings = true;
  }
  if (fileExists(folder + "/compass_comparison.csv")) {
    r.comparison = readCsvTable(folder + "/compass_comparison.csv");
    requireStationNumbers(r.comparison);
    r.has_comparison = !r.comparison.rows.empty();
  }
  return r;
}

namespace {

struct ModelName {
  CorrectionModel model;
  const char* name;   ///< canonical (table1.csv, stations.csv, --model)
  const char* alias;  ///< also accepted ("" for none)
  const char* alias2;
  const char* what;
};
const ModelName kModelNames[] = {
    {CorrectionModel::kConstant, "heading_independent", "const", "",
     "offset per station, closed form (Table 1)"},
    {CorrectionModel::kGrid, "heading_dependent_grid", "grid", "",
     "sinusoid of the grid search (Table 1)"},
    {CorrectionModel::kJoint, "heading_dependent_joint", "joint", "sinusoid",
     "sinusoid of the joint fit"},
    {CorrectionModel::kHardIron, "hard_iron", "", "", "exact hard iron against H"},
    {CorrectionModel::kJointConstant, "constant", "joint_constant", "",
     "offset of the joint fit (the model choice's constant)"},
    {CorrectionModel::kDeviationCard, "deviation_card", "card", "",
     "constant + hard and soft iron against H"},
    {CorrectionModel::kFiveTerm, "five_term", "", "",
     "c + a cos + b sin + a2 cos 2 + b2 sin 2"},
};

bool allFinite(std::initializer_list<double> v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace

const std::vector<CorrectionModel>& correctionModels() {
  static const std::vector<CorrectionModel> all = [] {
    std::vector<CorrectionModel> v;
    for (const ModelName& n : kModelNames) v.push_back(n.model);
    return v;
  }();
  return all;
}

const char* correctionModelName(CorrectionModel m) {
  for (const ModelName& n : kModelNames)
    if (n.model == m) return n.name;
  return "?";
}

const char* correctionModelDescription(CorrectionModel m) {
  for (const ModelName& n : kModelNames)
    if (n.model == m) return n.what;
  return "?";
}

std::string correctionModelAliases(CorrectionModel m) {
  for (const ModelName& n : kModelNames)
    if (n.model == m) {
      std::string a = n.alias;
      if (*n.alias2) a += std::string(a.empty() ? "" : ", ") + n.alias2;
      return a;
    }
  return "";
}

std::string correctionModelChoices() {
  std::string s;
  for (CorrectionModel m : correctionModels()) {
    s += s.empty() ? "" : "; ";
    s += correctionModelName(m);
    const std::string aliases = correctionModelAliases(m);
    if (!aliases.empty()) s += " (" + aliases + ")";
    s += std::string(": ") + correctionModelDescription(m);
  }
  return s;
}

bool parseCorrectionModel(const std::string& name, CorrectionModel* m) {
  for (const ModelName& n : kModelNames)
    if (!name.empty() && (name == n.name || name == n.alias || name == n.alias2)) {
      *m = n.model;
      return true;
    }
  return false;
}

CorrectionModel recommendedModel(const RunOutputFolder& run) {
  const CsvTable& t = run.stations;
  if (t.has("best_model")) {
    std::map<std::string, int> votes;
    for (std::size_t i = 0; i < t.rows.size(); ++i)
      if (t.text(i, "skipped").empty() && !t.text(i, "best_model").empty())
        ++votes[t.text(i, "best_model")];
    const std::pair<const std::string, int>* best = nullptr;
    for (const auto& kv : votes)
      if (!best || kv.second > best->second) best = &kv;
    CorrectionModel m;
    if (best && parseCorrectionModel(best->first, &m)) return m;
  }
  bool hard_iron = false, joint = false;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    hard_iron |= std::isfinite(t.number(i, "hard_iron_bf_nT"));
    joint |= std::isfinite(t.number(i, "joint_a_deg"));
  }
  if (hard_iron) return CorrectionModel::kHardIron;
  if (joint) return CorrectionModel::kJoint;
  return CorrectionModel::kGrid;
}

CorrectionModel stationRecommendedModel(const RunOutputFolder& run, std::size_t row,
                                        CorrectionModel cruise_model) {
  CorrectionModel m;
  if (parseCorrectionModel(run.stations.text(row, "best_model"), &m)) return m;
  return cruise_model;
}

bool stationCorrection(const CsvTable& t, std::size_t row, CorrectionModel m,
                       HeadingModel* model, bool* outside_domain) {
  if (outside_domain) *outside_domain = false;
  if (!t.text(row, "skipped").empty()) return false;
  auto c = [&](const std::string& name) { return t.number(row, name); };  // NaN when absent
  HeadingModel h;
  switch (m) {
    case CorrectionModel::kConstant:
    case CorrectionModel::kJointConstant: {
      const double v = c(m == CorrectionModel::kConstant ? "const_deg" : "joint_const_deg");
      if (!std::isfinite(v)) return false;
      h = HeadingModel::constant(v);
      break;
    }
    case CorrectionModel::kGrid:
    case CorrectionModel::kJoint: {
      const std::string p = m == CorrectionModel::kGrid ? "grid" : "joint";
      h = HeadingModel::sinusoid(c(p + "_a_deg"), c(p + "_b_deg"));
      if (!allFinite({h.a_deg, h.b_deg})) return false;
      break;
    }
    case CorrectionModel::kHardIron:
      h = HeadingModel::hardIron(c("hard_iron_bf_nT"), c("hard_iron_br_nT"), c("H_nT"));
      if (!allFinite({h.bf_nT, h.br_nT}) || !(h.H_nT > 0)) return false;
      break;
    case CorrectionModel::kDeviationCard:
      h = HeadingModel::deviationCard(c("card_const_deg"), c("card_bf_nT"), c("card_br_nT"),
                                      c("card_soft_diag"), c("card_soft_off"), c("H_nT"));
      if (!allFinite({h.constant_deg, h.bf_nT, h.br_nT, h.soft_diag, h.soft_off}) ||
          !(h.H_nT > 0))
        return false;
      break;
    case CorrectionModel::kFiveTerm:
      h = HeadingModel::fiveTerm(c("five_term_const_deg"), c("five_term_a_deg"),
                                 c("five_term_b_deg"), c("five_term_a2_deg"),
                                 c("five_term_b2_deg"));
      if (!allFinite({h.constant_deg, h.a_deg, h.b_deg, h.a2_deg, h.b2_deg})) return false;
      break;
  }
  if (!h.valid()) {
    if (outside_domain) *outside_domain = true;
    return false;
  }
  *model = h;
  return true;
}

}  // namespace compasscal
