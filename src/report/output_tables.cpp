// compasscal: a run's output folder read back (see output_tables.h).
#include "compasscal/report/output_tables.h"

#include <nlohmann/json.hpp>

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

/// Something is at `path` (opening a FIFO to find out would wait for a
/// writer; readBoundedFile then reads or refuses it without waiting for ever).
bool fileExists(const std::string& path) { return notARegularFile(path) != "file not found"; }

using Json = nlohmann::ordered_json;  // keys in the file's order (the settings table's)

/// j[key], or null where j is not an object or has no such key.
const Json& field(const Json& j, const char* key) {
  static const Json kNull;
  if (!j.is_object()) return kNull;
  const auto it = j.find(key);
  return it == j.end() ? kNull : *it;
}

/// A scalar as it reads in the file: a string's text, a number or boolean
/// as written (nlohmann's shortest round trip, as summary.json was
/// written); "" for null, an array or an object.
std::string textOf(const Json& n) {
  if (n.is_string()) return n.get<std::string>();
  if (n.is_number() || n.is_boolean()) return n.dump();
  return "";
}

std::string scalarText(const Json& n) {
  if (n.is_null()) return "null";
  if (n.is_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < n.size(); ++i) s += (i ? ", " : "") + scalarText(n[i]);
    return s + "]";
  }
  if (n.is_object()) return "{...}";
  return textOf(n);
}

// settings lines: nested maps flattened to "a.b.c", short lists inline
void flatten(const Json& n, const std::string& prefix,
             std::vector<std::pair<std::string, std::string>>* out) {
  if (n.is_object()) {
    for (const auto& kv : n.items()) {
      const std::string& key = kv.key();
      if (key == "q_by_segment" || key == "walk_by_segment" || key == "segments" ||
          key == "walk_drift")
        continue;  // shown as figures / tables of their own
      flatten(kv.value(), prefix.empty() ? key : prefix + "." + key, out);
    }
    return;
  }
  if (n.is_array() && !n.empty() && n[0].is_object()) return;
  out->emplace_back(prefix, scalarText(n));
}

/// A number (a string holding one as well); NaN for null and the rest.
double toNumber(const Json& n) {
  if (n.is_number()) return n.get<double>();
  if (!n.is_string()) return NAN;
  const std::string s = n.get<std::string>();
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' ? x : NAN;
}

bool isTrue(const Json& n) { return n.is_boolean() && n.get<bool>(); }

/// A whole number, `otherwise` where n holds none in int's range.
int toInt(const Json& n, int otherwise) {
  const double x = toNumber(n);
  return x >= -2147483647.0 && x <= 2147483647.0 ? static_cast<int>(x) : otherwise;
}

/// n's elements where n is an array, none otherwise (a range-for over a
/// JSON scalar would visit the scalar itself).
const Json& elementsOf(const Json& n) {
  static const Json kNone = Json::array();
  return n.is_array() ? n : kNone;
}

/// One fit's steps per segment (a stepsJson array of run_outputs.cpp).
void stepEvidence(const Json& seq, const char* fit, const char* key, const std::string& unit,
                  std::vector<RunSummary::StepEvidence>* out) {
  if (!seq.is_array()) return;
  for (const auto& g : seq) {
    RunSummary::StepEvidence e;
    e.fit = fit;
    e.unit = unit;
    e.segment = textOf(field(g, "segment"));
    e.stations = toInt(field(g, "stations"), 0);
    e.chosen = toNumber(field(g, key));
    for (const auto& c : elementsOf(field(g, "candidates"))) {
      e.step.push_back(toNumber(field(c, key)));
      e.m2_log_evidence.push_back(toNumber(field(c, "m2_log_evidence")));
      e.weight.push_back(toNumber(field(c, "weight")));
    }
    out->push_back(std::move(e));
  }
}

void modelChoice(const Json& j, RunSummary* s) {
  if (!j.is_object()) return;
  s->model_choice_done = isTrue(field(j, "done"));
  s->model_choice_note = textOf(field(j, "note"));
  s->model_choice_folds = toInt(field(j, "folds"), 0);
  s->model_choice_scored_on = textOf(field(j, "scored_on"));
  for (const auto& g : elementsOf(field(j, "segments"))) {
    RunSummary::SegmentChoice c;
    c.segment = textOf(field(g, "segment"));
    c.recommended = textOf(field(g, "recommended"));
    c.set_aside = textOf(field(g, "set_aside"));
    c.set_aside_model = textOf(field(g, "set_aside_model"));
    for (const auto& m : elementsOf(field(g, "scores")))
      c.scores.push_back({textOf(field(m, "model")), textOf(field(m, "note")),
                          toNumber(field(m, "cv")), toNumber(field(m, "delta")),
                          toNumber(field(m, "delta_se")),
                          toInt(field(m, "stations"), 0)});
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
  return parseRunSummary(outputFileText(path), path);
}

RunSummary parseRunSummary(const std::string& text, const std::string& path) {
  Json j;
  try {
    // summary.json nests 6 levels deep; a file nested without end (edited
    // by hand, or not ours) would take the parser's and our readers'
    // recursion through the stack
    constexpr int kMaxDepth = 64;
    j = Json::parse(text, [](int depth, Json::parse_event_t, Json&) {
      if (depth > kMaxDepth)
        throw std::runtime_error("nested deeper than " + std::to_string(kMaxDepth) +
                                 " levels (summary.json nests 6)");
      return true;
    });
  } catch (const std::exception& e) {
    // (the parser's message quotes the bytes it stopped at, as they are)
    throw std::runtime_error(path + ": not readable as JSON: " + printableExcerpt(e.what(), 300));
  }
  if (!j.is_object()) throw std::runtime_error(path + ": not a JSON object");
  RunSummary s;
  auto str = [&](const char* k) { return textOf(field(j, k)); };
  s.software = str("software");
  s.cruise = str("cruise");
  s.config = str("config");
  s.declination = str("declination");
  const Json& counts = field(j, "counts");
  if (counts.is_object()) {
    s.stations = toInt(field(counts, "stations"), 0);
    s.used = toInt(field(counts, "used"), 0);
    s.skipped = toInt(field(counts, "skipped"), 0);
  }
  for (const auto& k : elementsOf(field(j, "skipped")))
    s.skipped_stations.push_back({toInt(field(k, "station"), -1),
                                  textOf(field(k, "source")), textOf(field(k, "reason"))});
  for (const auto& w : elementsOf(field(j, "warnings"))) s.warnings.push_back(textOf(w));
  for (const auto& w : elementsOf(field(j, "station_warnings")))
    s.station_warnings.push_back({toInt(field(w, "station"), -1),
                                  textOf(field(w, "warning"))});
  for (const char* key : {"inputs", "settings", "joint", "joint_constant", "hard_iron"})
    if (!field(j, key).is_null()) flatten(field(j, key), key, &s.settings);
  const Json& settings = field(j, "settings");
  s.down_minutes = toNumber(field(settings, "down_minutes"));
  s.up_minutes = toNumber(field(settings, "up_minutes"));
  // the walks' time step: per sqrt(day), or per station (model.joint.step)
  const Json& joint = field(j, "joint");
  const bool per_station = textOf(field(joint, "step")) == "per station";
  const std::string deg = per_station ? "deg per station" : "deg per sqrt(day)";
  stepEvidence(field(joint, "q_by_segment"), "sinusoid", "q_deg", deg, &s.step_evidence);
  stepEvidence(field(field(j, "joint_constant"), "q_by_segment"), "constant", "q_deg", deg,
               &s.step_evidence);
  modelChoice(field(j, "model_choice"), &s);
  const Json& hi = field(j, "hard_iron");
  if (hi.is_object()) {
    const bool hi_station = textOf(field(hi, "walk_time_step")) == "station";
    stepEvidence(field(hi, "walk_by_segment"), "hard_iron", "walk_nT",
                 hi_station ? "nT per station" : "nT per sqrt(day)", &s.step_evidence);
    s.hard_iron_done = isTrue(field(hi, "done"));
    for (const auto& g : elementsOf(field(hi, "segments")))
      s.hard_iron_segments.push_back(
          {textOf(field(g, "segment")), toNumber(field(g, "bf_nT")), toNumber(field(g, "br_nT")),
           textOf(field(g, "note"))});
  }
  for (const char* head : {"", "up"})
    for (const auto& g : elementsOf(field(field(j, "oscillation_harmonics"),
                                          *head ? "up_head_segments" : "segments")))
      s.second_harmonic.push_back(
          {textOf(field(g, "segment")), head, toInt(field(g, "stations"), 0),
           toNumber(field(g, "a2_deg")), toNumber(field(g, "b2_deg")),
           toNumber(field(g, "a2_sd_deg")), toNumber(field(g, "b2_sd_deg")),
           toNumber(field(g, "chi2")), isTrue(field(g, "regressed"))});
  for (const auto& g : elementsOf(field(field(j, "dual_head"), "mounting_deg")))
    s.mounting.push_back({textOf(field(g, "segment")), isTrue(field(g, "fitted")),
                          toNumber(field(g, "deg")), toNumber(field(g, "sd_deg"))});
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

std::vector<std::string> correctionModelColumns(CorrectionModel m) {
  switch (m) {
    case CorrectionModel::kConstant: return {"const_deg"};
    case CorrectionModel::kJointConstant: return {"joint_const_deg"};
    case CorrectionModel::kGrid: return {"grid_a_deg", "grid_b_deg"};
    case CorrectionModel::kJoint: return {"joint_a_deg", "joint_b_deg"};
    case CorrectionModel::kHardIron: return {"hard_iron_bf_nT", "hard_iron_br_nT", "H_nT"};
    case CorrectionModel::kDeviationCard:
      return {"card_const_deg", "card_bf_nT", "card_br_nT", "card_soft_diag", "card_soft_off", "H_nT"};
    case CorrectionModel::kFiveTerm:
      return {"five_term_const_deg", "five_term_a_deg", "five_term_b_deg", "five_term_a2_deg",
              "five_term_b2_deg"};
  }
  return {};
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
