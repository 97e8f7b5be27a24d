// compasscal: a run's output folder read back (see output_tables.h).
#include "compasscal/report/output_tables.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace compasscal {

namespace {

std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cells.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cells.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.emplace_back();
    } else if (c != '\r') {
      cells.back() += c;
    }
  }
  return cells;
}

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
      if (key == "q_curve" || key == "walk_curve" || key == "segments" || key == "walk_drift")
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

void curve(const YAML::Node& seq, const char* x_key, std::vector<double>* x,
           std::vector<double>* y) {
  if (!seq || !seq.IsSequence()) return;
  for (const auto& p : seq) {
    x->push_back(toNumber(p[x_key]));
    y->push_back(toNumber(p["gcv"]));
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

CsvTable readCsvTable(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot be read");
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

RunSummary readRunSummary(const std::string& path) {
  YAML::Node j;
  try {
    j = YAML::LoadFile(path);  // JSON is YAML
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
  if (j["joint"]) {
    curve(j["joint"]["q_curve"], "q_deg", &s.joint_q_deg, &s.joint_gcv);
    s.joint_q_chosen_deg = toNumber(j["joint"]["q_deg"]);
  }
  if (j["hard_iron"]) {
    curve(j["hard_iron"]["walk_curve"], "walk_nT", &s.walk_nT, &s.walk_gcv);
    s.walk_chosen_nT = toNumber(j["hard_iron"]["walk_nT_per_sqrt_day"]);
    s.hard_iron_done = j["hard_iron"]["done"] && j["hard_iron"]["done"].as<bool>();
    const YAML::Node segs = j["hard_iron"]["segments"];
    if (segs && segs.IsSequence())
      for (const auto& g : segs)
        s.hard_iron_segments.push_back({g["segment"] ? g["segment"].as<std::string>() : "",
                                        toNumber(g["bf_nT"]), toNumber(g["br_nT"])});
  }
  return s;
}

RunOutputFolder readRunOutputFolder(const std::string& folder) {
  RunOutputFolder r;
  r.folder = folder;
  r.stations = readCsvTable(folder + "/stations.csv");
  r.table1 = readCsvTable(folder + "/table1.csv");
  r.summary = readRunSummary(folder + "/summary.json");
  for (const char* col : {"station", "segment", "skipped"})
    if (!r.stations.has(col))
      throw std::runtime_error(folder + "/stations.csv: no column '" + col + "'");
  if (fileExists(folder + "/headings.csv")) {
    r.headings = readCsvTable(folder + "/headings.csv");
    r.has_headings = true;
  }
  if (fileExists(folder + "/compass_comparison.csv")) {
    r.comparison = readCsvTable(folder + "/compass_comparison.csv");
    r.has_comparison = !r.comparison.rows.empty();
  }
  return r;
}

const char* correctionModelName(CorrectionModel m) {
  switch (m) {
    case CorrectionModel::kConstant: return "heading_independent";
    case CorrectionModel::kGrid: return "heading_dependent_grid";
    case CorrectionModel::kJoint: return "heading_dependent_joint";
    case CorrectionModel::kHardIron: return "hard_iron";
  }
  return "?";
}

bool parseCorrectionModel(const std::string& name, CorrectionModel* m) {
  struct A { const char* name; CorrectionModel m; };
  static const A kNames[] = {{"heading_independent", CorrectionModel::kConstant},
                             {"const", CorrectionModel::kConstant},
                             {"constant", CorrectionModel::kConstant},  // best_model's names
                             {"sinusoid", CorrectionModel::kJoint},
                             {"heading_dependent_grid", CorrectionModel::kGrid},
                             {"grid", CorrectionModel::kGrid},
                             {"heading_dependent_joint", CorrectionModel::kJoint},
                             {"joint", CorrectionModel::kJoint},
                             {"hard_iron", CorrectionModel::kHardIron}};
  for (const A& a : kNames)
    if (name == a.name) {
      *m = a.m;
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

bool stationCorrection(const CsvTable& t, std::size_t row, CorrectionModel m,
                       HeadingModel* model) {
  if (!t.text(row, "skipped").empty()) return false;
  HeadingModel h;
  switch (m) {
    case CorrectionModel::kConstant:
      h = HeadingModel::constant(t.number(row, "const_deg"));
      if (!std::isfinite(h.constant_deg)) return false;
      break;
    case CorrectionModel::kGrid:
    case CorrectionModel::kJoint: {
      const std::string p = m == CorrectionModel::kGrid ? "grid" : "joint";
      h = HeadingModel::sinusoid(t.number(row, p + "_a_deg"), t.number(row, p + "_b_deg"));
      if (!std::isfinite(h.a_deg) || !std::isfinite(h.b_deg)) return false;
      break;
    }
    case CorrectionModel::kHardIron:
      h = HeadingModel::hardIron(t.number(row, "hard_iron_bf_nT"), t.number(row, "hard_iron_br_nT"),
                                 t.number(row, "H_nT"));
      if (!std::isfinite(h.bf_nT) || !std::isfinite(h.br_nT) || !(h.H_nT > 0) || !h.valid())
        return false;
      break;
  }
  *model = h;
  return true;
}

}  // namespace compasscal
