// compasscal: `compasscal apply` (see apply_correction.h).
#include "compasscal/app/apply_correction.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "compasscal/app/station_warnings.h"
#include "compasscal/io/folder_lock.h"
#include "compasscal/io/atomic_file.h"
#include "compasscal/core/conventions.h"
#include "compasscal/core/enum_names.h"
#include "compasscal/core/printable_text.h"
#include "compasscal/io/pd0_heading_patch.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/report/column_table.h"
#include "compasscal/report/tool_exports.h"
#include "compasscal/io/yaml_fields.h"

namespace compasscal {

namespace fs = std::filesystem;

namespace {

/// The first words of the two files apply writes beside the corrected PD0
/// files (DIR/cruise.yaml, DIR/corrections.csv): what marks a folder, or a
/// config, as apply's output (refuseCorrectedInput).
constexpr const char* kAppliedConfigMarker = "# Written by `compasscal apply`";
constexpr const char* kCorrectionsCsvMarker =
    "# correction per station in the conventions of the tools";

std::string absolute(const std::string& p) {
  return p.empty() ? p : fs::weakly_canonical(fs::absolute(p)).string();
}

/// Magnetic measured heading of an ensemble (deg): recorded minus EB, as
/// the reader's casts carry it (pd0_cast.h, remove_heading_bias).
double magneticHeading(const Pd0File& f, std::size_t k) {
  return wrap360(f.ensembles[k].heading_deg - f.config.heading_bias_deg);
}

/// The processed head: new recorded headings theta + C(theta).
std::vector<double> correctedMain(const Pd0File& f, const HeadingModel& m) {
  std::vector<double> h(f.ensembles.size(), NAN);
  for (std::size_t k = 0; k < h.size(); ++k) {
    if (!f.ensembles[k].attitude_ok) continue;
    const double c = m.correction(magneticHeading(f, k));
    if (std::isfinite(c)) h[k] = f.ensembles[k].heading_deg + c;
  }
  return h;
}

/// The other head: the processed head's corrected magnetic heading at the
/// nearest time (within 2 s) plus the mounting azimuth (other minus
/// processed head, deg): the one the run referred the up head with
/// (stations.csv up_minus_down_heading_deg, LDEO_IX's compass comparison,
/// a mean over 10-degree heading bins); NaN: the circular mean over the
/// pairs found here.  head_lag_s: the other head's clock offset (s) the
/// run applied, t_main = t_other + head_lag_s.
std::vector<double> correctedOther(const Pd0File& main, const std::vector<double>& main_new,
                                   const Pd0File& other, double mount_deg, double head_lag_s,
                                   std::size_t* unpaired) {
  const std::size_t n = other.ensembles.size();
  std::vector<std::size_t> partner(n, main.ensembles.size());
  std::size_t k = 0;
  double sx = 0, sy = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const double t = other.ensembles[j].time + head_lag_s;  // on the main head's clock
    while (k + 1 < main.ensembles.size() &&
           std::fabs(main.ensembles[k + 1].time - t) <= std::fabs(main.ensembles[k].time - t))
      ++k;
    if (main.ensembles.empty() || !std::isfinite(t) || !other.ensembles[j].attitude_ok ||
        std::fabs(main.ensembles[k].time - t) > 2.0 || !std::isfinite(main_new[k]))
      continue;
    partner[j] = k;
    const double d = (magneticHeading(other, j) - magneticHeading(main, k)) * kDegToRad;
    sx += std::cos(d);
    sy += std::sin(d);
  }
  if (!std::isfinite(mount_deg)) mount_deg = std::atan2(sy, sx) * kRadToDeg;
  std::vector<double> h(n, NAN);
  *unpaired = 0;
  for (std::size_t j = 0; j < n; ++j) {
    if (partner[j] >= main.ensembles.size()) {
      ++*unpaired;
      continue;
    }
    const std::size_t p = partner[j];
    const double main_mag_new = main_new[p] - main.config.heading_bias_deg;
    h[j] = main_mag_new + mount_deg + other.config.heading_bias_deg;
  }
  return h;
}

/// The other head's clock offset the run applied to its times
/// (stations.csv head_lag_s, s, t_main = t_other + lag): the pairing of the
/// two heads' ensembles must use it as the run's comparison did; 0 where
/// the station has none or the run's stations.csv predates the column.
double headLag(const RunOutputFolder& run, std::size_t row) {
  if (!run.stations.has("head_lag_s")) return 0.0;
  const double lag = run.stations.number(row, "head_lag_s");
  return std::isfinite(lag) ? lag : 0.0;
}

/// What corrected the other head's file: its own field or sinusoid, or
/// (not fitted on its own) the main head's corrected heading plus the
/// measured mounting azimuth, "referred to the down head"; model_name where
/// the station has no correction.
std::string otherHeadLabel(bool own_field, bool own_fit, bool fitted, bool up_main,
                           const std::string& model_name) {
  if (own_field) return "up_hard_iron";
  if (own_fit) return "up_joint";
  if (fitted) return std::string("referred to the ") + (up_main ? "up" : "down") + " head";
  return model_name;
}

AppliedFile patchFile(int station, const std::string& head, const std::string& in,
                      const std::string& out, const std::string& model,
                      std::vector<std::uint8_t>* bytes, const Pd0File& f,
                      const std::vector<double>& new_heading) {
  AppliedFile a;
  a.station = station;
  a.head = head;
  a.input = in;
  a.output = out;
  a.model = model;
  a.ensembles = f.ensembles.size();
  const Pd0HeadingPatchReport r = patchPd0Headings(bytes, f, new_heading);
  a.patched = r.ensembles_patched;
  a.velocity_pairs_turned = r.velocity_pairs_turned;
  a.bottom_track_turned = r.bottom_track_turned;
  double s = 0;
  for (std::size_t k = 0; k < new_heading.size(); ++k)
    if (std::isfinite(new_heading[k]))
      s += std::fabs(wrap180(new_heading[k] - f.ensembles[k].heading_deg));
  a.mean_abs_correction_deg = a.patched ? s / a.patched : 0;
  writeFileAtomically(out, *bytes);
  return a;
}

/// The folder must be none of the inputs' folders (nor the config's).
void checkOutFolder(const CruiseConfig& c, const std::string& out) {
  if (out.empty()) throw ConfigError("apply: --out is required");
  fs::path o = fs::weakly_canonical(fs::absolute(out));
  if (o.filename().empty()) o = o.parent_path();  // "DIR/"
  std::set<fs::path> inputs;
  if (!c.file.empty()) inputs.insert(fs::weakly_canonical(fs::absolute(c.file)).parent_path());
  for (const RawStationSpec& s : c.raw_stations)
    for (const std::string* p : {&s.down, &s.up, &s.ctd})
      if (!p->empty()) inputs.insert(fs::weakly_canonical(fs::absolute(*p)).parent_path());
  for (const fs::path& p : inputs)
    if (o == p || fs::weakly_canonical(o / "ladcp") == p)
      throw ConfigError("apply: --out " + out + " is the folder of input files (" + p.string() +
                        "); choose a new folder, the originals are never overwritten");
}

/// The cruise's YAML with the corrected files, absolute paths to the rest.
void writeAppliedConfig(const CruiseConfig& c, const std::vector<RawStationSpec>& specs,
                        const std::string& out_folder, const std::string& path) {
  YAML::Node root = c.file.empty() ? YAML::Node(YAML::NodeType::Map) : loadYamlFile(c.file);
  root["cruise"] = c.cruise + "_corrected";
  YAML::Node in = root["inputs"];
  YAML::Node ladcp(YAML::NodeType::Map);
  ladcp["format"] = "pd0";
  ladcp["head"] = std::string(enumName(c.raw.head));
  if (c.raw.head == LadcpHead::kBoth) ladcp["up_compass"] = std::string(enumName(c.raw.up_compass));
  YAML::Node list(YAML::NodeType::Sequence);
  const std::string base = absolute(out_folder);
  for (const RawStationSpec& s : specs) {
    YAML::Node e(YAML::NodeType::Map);
    e.SetStyle(YAML::EmitterStyle::Flow);
    e["station"] = s.station;
    if (!s.down.empty()) e["down"] = fs::relative(absolute(s.down), base).string();
    if (!s.up.empty()) e["up"] = fs::relative(absolute(s.up), base).string();
    e["ctd"] = absolute(s.ctd);
    list.push_back(e);
  }
  ladcp["stations"] = list;
  in["ladcp"] = ladcp;
  // (sadcp: none, a scalar, stays as it is)
  if (in["sadcp"] && in["sadcp"].IsMap() && in["sadcp"]["file"])
    in["sadcp"]["file"] = absolute(c.sadcp_file);
  if (in["navigation_file"]) in["navigation_file"] = absolute(c.navigation_file);
  // the simulated truth describes the original compass, not the corrected files
  if (in["truth"]) in.remove("truth");
  if (root["magnetic"] && root["magnetic"]["model_path"])
    root["magnetic"]["model_path"] = absolute(c.magnetic_path);
  root["output"]["folder"] = "out";
  AtomicTextFile f(path);
  f.out() << kAppliedConfigMarker << ": the cruise " << c.cruise
          << " with its PD0 files corrected\n# (ladcp/), every other input unchanged (absolute "
             "paths).  Run: compasscal run "
          << path << "\n"
          << YAML::Dump(root) << "\n";
  f.commit();
}

/// One row of corrections.csv: a station's correction in the tools' terms.
struct CorrectionRow {
  std::string station, segment, model;
  bool constant = false;  ///< a constant model (LDEO_IX's hdg_offset applies)
  FourierTerms terms;
  ToolExports tools;
};

/// corrections.csv's columns, declared once (report/column_table.h): text
/// fields quoted where they hold a comma, no "-0.000".
std::vector<Column<CorrectionRow>> correctionColumns() {
  using R = CorrectionRow;
  auto deg = [](const char* name, const char* what, double FourierTerms::*m) {
    return realColumn<R>(name, "degree", what, 3, [m](const R& r) { return r.terms.*m; });
  };
  return {
      textColumn<R>("station", "station number", [](const R& r) { return r.station; }),
      textColumn<R>("segment", "compass segment", [](const R& r) { return r.segment; }),
      textColumn<R>("model", "correction model", [](const R& r) { return r.model; }),
      deg("c_deg", "mean of C", &FourierTerms::c0_deg),
      deg("a_deg", "cos(theta) term of C", &FourierTerms::a_deg),
      deg("b_deg", "sin(theta) term of C", &FourierTerms::b_deg),
      deg("a2_deg", "cos(2 theta) term of C", &FourierTerms::a2_deg),
      deg("b2_deg", "sin(2 theta) term of C", &FourierTerms::b2_deg),
      realColumn<R>("ldeo_hdg_offset_deg", "degree", "LDEO_IX p.hdg_offset (constant models only)", 3,
                    [](const R& r) { return r.constant ? r.tools.ldeo_hdg_offset_deg : NAN; }),
      textColumn<R>("ladcpproc_c", "LADCPproc -c offset,cos,sin (bias = -C)",
                    [](const R& r) {
                      auto n = [](double x) { return formatNumberCell(ColumnKind::kReal, 3, x); };
                      return "-c " + n(r.tools.ladcpproc_offset_deg) + "," +
                             n(r.tools.ladcpproc_cos_deg) + "," + n(r.tools.ladcpproc_sin_deg);
                    }),
  };
}

/// A station's closed-form constant beyond +-kMaxPlausibleConstantDeg under
/// the heading-independent model: no heading offset to apply (the run's
/// implausible_constant warning; exports.csv leaves it out too).
bool implausibleConstant(const CsvTable& t, std::size_t row, CorrectionModel m) {
  return m == CorrectionModel::kConstant &&
         std::fabs(t.number(row, "const_deg")) > kMaxPlausibleConstantDeg;
}


void writeCorrectionsCsv(const RunOutputFolder& run, const std::vector<CorrectionModel>& models,
                         const std::string& path) {
  AtomicTextFile f(path);
  auto& o = f.out();
  o << kCorrectionsCsvMarker << " (see README, exports.csv):\n"
       "# C = c + a cos(theta) + b sin(theta) [+ a2 cos(2 theta) + b2 sin(2 theta)], theta the\n"
       "# measured magnetic heading; c, a, b, a2, b2 the model's mean and first two harmonics\n"
       "# (exact for the constant, sinusoid and five-term models; hard iron and the deviation\n"
       "# card have higher harmonics, which the corrected PD0 files carry and these columns\n"
       "# do not).  LDEO_IX p.hdg_offset = c (empty for a heading-dependent model, which\n"
       "# LDEO_IX takes as the run's ldeo_deviation_table.m); LADCPproc -c offset,cos,sin\n"
       "# with bias = -C (no second harmonic: a2, b2 are not in it).  The main (down) head's\n"
       "# correction: a dual-head run's up head, corrected by its own model, is in the run's\n"
       "# exports.csv (*_up_head rows) and deviation_table.csv.  LADCPproc applies -c only to\n"
       "# earth-coordinate PD0 files: for beam-coordinate files use the corrected copies\n";
  const CsvTable& t = run.stations;
  std::vector<CorrectionRow> rows;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    HeadingModel h;
    if (implausibleConstant(t, i, models[i]) || !stationCorrection(t, i, models[i], &h)) continue;
    const FourierTerms k = fourierTerms(h);
    rows.push_back({t.text(i, "station"), t.text(i, "segment"), correctionModelName(models[i]),
                    h.kind == HeadingModelKind::kConstant, k,
                    toolExports(k.c0_deg, k.a_deg, k.b_deg)});
  }
  writeCsv(o, correctionColumns(), rows);
  f.commit();
}

/// Does the file begin with `marker`?  False where it cannot be read.
bool beginsWith(const fs::path& file, const char* marker) {
  std::ifstream in(file, std::ios::binary);
  std::string head(std::strlen(marker), '\0');
  return in && in.read(&head[0], static_cast<std::streamsize>(head.size())) && head == marker;
}

/// Refuse a config that is itself apply's output: its PD0 files are already
/// corrected, and correcting them again would apply the correction twice.
/// The marks apply writes: the config's first line (its comment), and
/// DIR/corrections.csv beside DIR/cruise.yaml and beside DIR/ladcp/ (the
/// PD0 files' folder), whichever of them a user kept.
void refuseCorrectedInput(const CruiseConfig& c) {
  std::vector<std::pair<fs::path, const char*>> marks;
  if (!c.file.empty()) {
    marks.emplace_back(c.file, kAppliedConfigMarker);
    marks.emplace_back(fs::absolute(c.file).parent_path() / "corrections.csv", kCorrectionsCsvMarker);
  }
  for (const RawStationSpec& s : c.raw_stations)
    for (const std::string* p : {&s.down, &s.up})
      if (!p->empty())
        marks.emplace_back(fs::absolute(*p).parent_path().parent_path() / "corrections.csv",
                           kCorrectionsCsvMarker);
  for (const auto& [file, marker] : marks)
    if (beginsWith(file, marker))
      throw ConfigError("apply: " + (c.file.empty() ? std::string("the config") : c.file) +
                        " is the output of `compasscal apply` (" + file.string() +
                        " begins with \"" + marker +
                        "\"): its PD0 files are corrected already, and applying a correction "
                        "again would correct them twice; apply the run's correction to the "
                        "original cruise's config. Nothing written");
}

/// The run must be of this cruise: refused where it is of apply's corrected
/// copy of it (cruise NAME_corrected: its correction is what was left after
/// apply, not the correction of the original files); another name is a
/// warning (a renamed config), the cast times decide (checkCastTime).
void checkRunCruise(const CruiseConfig& c, const RunOutputFolder& run,
                    std::vector<std::string>* warnings) {
  const std::string& r = run.summary.cruise;
  if (r.empty() || r == c.cruise) return;
  if (r == c.cruise + "_corrected")
    throw ConfigError("apply: " + run.folder + " is a run of the corrected copy (cruise " + r +
                      ") of " + c.cruise +
                      ": its correction is what apply left, not the correction of these files. "
                      "Nothing written");
  warnings->push_back(run.folder + " is a run of the cruise " + r + ", the config's is " +
                      c.cruise + " (the stations' cast times agree within a day)");
}

/// The most a station's cast start in stations.csv may lie from its PD0
/// file's first ensemble (s): a cast lasts hours; beyond a day the fit is of
/// another cast (another cruise's run, or another year under the same
/// station numbers).
constexpr double kMaxCastTimeOffsetS = 86400;

/// Refuse station `row` where the run's cast start (stations.csv time) and
/// the PD0 file's first ensemble time lie more than kMaxCastTimeOffsetS
/// (plus the station's |ctd_lag_s|) apart.  A station without a time (skipped before its reduction) or a file
/// without a valid ensemble time is not checked.
void checkCastTime(const CsvTable& t, std::size_t row, const Pd0File& f, const std::string& path) {
  const std::string& cell = t.text(row, "time");
  double first = NAN;
  for (const Pd0Ensemble& e : f.ensembles)
    if (std::isfinite(e.time)) {
      first = e.time;
      break;
    }
  if (cell.empty() || !std::isfinite(first)) return;
  double cast = NAN;
  try {
    cast = parseIsoTime(cell);
  } catch (const std::invalid_argument&) {
    throw std::runtime_error(t.source + ": station " + t.text(row, "station") + " (line " +
                             std::to_string(row + 2) + "), column time: '" +
                             printableExcerpt(cell, 40) + "' is not a time (hand-edited?). Nothing written");
  }
  // a run that moved the LADCP onto the CTD's UTC clock (clock_off_utc)
  // gives the cast start on that clock: the lag is allowed for
  double lag = t.has("ctd_lag_s") ? t.number(row, "ctd_lag_s") : 0.0;
  if (!std::isfinite(lag)) lag = 0;
  if (std::fabs(cast - first) <= kMaxCastTimeOffsetS + std::fabs(lag)) return;
  throw std::runtime_error("apply: station " + t.text(row, "station") + ": the cast in " +
                           t.source + " starts at " + isoTime(cast) + " but " + path +
                           " begins at " + isoTime(first) + " (" +
                           numberText(std::round(std::fabs(cast - first) / 3600.0)) +
                           " h apart, more than a day): the run is of another cast or cruise. "
                           "Nothing written");
}

/// A stations.csv cell apply reads: empty (no such fit) or a finite number,
/// within +-360 for an angle (deg).  Anything else is a hand edit or damage,
/// refused naming the file, the station, the line, the column and the value.
void checkNumberCell(const CsvTable& t, std::size_t row, const std::string& column) {
  const std::string& s = t.text(row, column);
  if (s.empty()) return;
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  const bool deg = column.size() > 4 && column.compare(column.size() - 4, 4, "_deg") == 0;
  std::string problem;
  if (end == s.c_str() || *end != '\0') problem = "is not a number (an empty cell means no fit)";
  else if (!std::isfinite(x)) problem = "is not a finite number";
  else if (deg && !(std::fabs(x) <= 360)) problem = "lies outside +-360 deg";
  if (problem.empty()) return;
  throw std::runtime_error(t.source + ": station " + printableExcerpt(t.text(row, "station"), 40) +
                           " (line " + std::to_string(row + 2) + "), column " + column + ": '" +
                           printableExcerpt(s, 40) + "' " + problem +
                           " (hand-edited?): apply refuses it. Nothing written");
}

/// The run's stations.csv as apply reads it: each row's model and the row
/// of each station number, every cell apply reads checked first.
struct RunRows {
  std::vector<CorrectionModel> models;
  std::map<int, std::size_t> row_of;
};

/// The cells of the other head apply reads (a dual-head station).
const std::vector<std::string>& otherHeadColumns() {
  static const std::vector<std::string> c = {
      "up_joint_a_deg",  "up_joint_b_deg", "up_hard_iron_bf_nT",        "up_hard_iron_br_nT",
      "H_nT",            "mounting_deg",   "up_minus_down_heading_deg", "mounting_sd_deg",
      "head_lag_s"};
  return c;
}

RunRows runRows(const RunOutputFolder& run, const ApplyOptions& opt, CorrectionModel cruise_model,
                bool dual) {
  const CsvTable& t = run.stations;
  RunRows r;
  r.models.assign(t.rows.size(), cruise_model);
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const double n = t.number(i, "station");
    if (!(std::fabs(n) < 2e9) || n != std::round(n))
      throw std::runtime_error(t.source + ": line " + std::to_string(i + 2) + ", column station: '" +
                               printableExcerpt(t.text(i, "station"), 40) +
                               "' is not a station number. Nothing written");
    r.row_of[static_cast<int>(n)] = i;
    const std::string& best = t.text(i, "best_model");
    CorrectionModel m;
    if (!opt.model_given && !best.empty() && !parseCorrectionModel(best, &m))
      throw std::runtime_error(t.source + ": station " + t.text(i, "station") + " (line " +
                               std::to_string(i + 2) + "), column best_model: '" +
                               printableExcerpt(best, 40) + "' is no model; the models are: " +
                               correctionModelChoices() + ". Nothing written");
    if (!opt.model_given) r.models[i] = stationRecommendedModel(run, i, cruise_model);
    for (const std::string& col : correctionModelColumns(r.models[i])) checkNumberCell(t, i, col);
    if (dual)
      for (const std::string& col : otherHeadColumns()) checkNumberCell(t, i, col);
  }
  return r;
}

/// The other head's mounting azimuth (up minus down, deg) and what it is:
/// the dual-head fit's (stations.csv mounting_deg +- mounting_sd_deg: the
/// mounting itself, docs/design.md §14) where the run fitted one; else the
/// mean up - down heading of the ensemble pairs (up_minus_down_heading_deg:
/// the mounting plus the two compasses' errors averaged over the headings
/// the package dwelt at, what a run with up_compass: down referred the up
/// head with); NaN where neither (the pairs' mean is taken here).
struct Mounting {
  double deg = NAN;
  std::string what;
};

Mounting mountingOf(const RunOutputFolder& run, std::size_t row) {
  const CsvTable& t = run.stations;
  const double fit = t.number(row, "mounting_deg"), sd = t.number(row, "mounting_sd_deg");
  char b[96];
  if (std::isfinite(fit)) {
    if (std::isfinite(sd))
      std::snprintf(b, sizeof b, "mounting %.2f +- %.2f deg, the dual-head fit's", fit, sd);
    else
      std::snprintf(b, sizeof b, "mounting %.2f deg, the dual-head fit's (no sigma)", fit);
    return {fit, b};
  }
  const double pairs = t.number(row, "up_minus_down_heading_deg");
  if (!std::isfinite(pairs)) return {NAN, "mounting: the mean up - down heading of the pairs here"};
  std::snprintf(b, sizeof b, "mounting %.2f deg, the mean up - down heading of the pairs", pairs);
  return {pairs, b};
}

/// Why station `row` has no correction under its model (the warning's
/// parenthesis): outside the model's domain, or not fitted (the joint
/// sinusoid's and the hard-iron field's notes say why; the others' are per
/// segment).
std::string noCorrectionReason(const CsvTable& t, std::size_t row, CorrectionModel m,
                               bool outside_domain) {
  if (outside_domain)
    return "its values there lie outside the model's domain (a hard-iron field at least as "
           "strong as H, or a card that cannot give every reading)";
  const std::string note = m == CorrectionModel::kJoint      ? t.text(row, "joint_note")
                           : m == CorrectionModel::kHardIron ? t.text(row, "hard_iron_note")
                                                             : std::string();
  return "not fitted or not identifiable at this station" + (note.empty() ? std::string("") : ": " + note);
}

/// What applyStation needs of the whole apply.
struct ApplyContext {
  const CruiseConfig& config;
  const ApplyOptions& options;
  const RunOutputFolder& run;
  const RunRows& rows;
  bool up_main;  ///< inputs.ladcp.head up: the up head is the processed one
};

/// The other head of a dual-head station: its own compass's correction
/// (up_compass own, its own field or sinusoid where the run fitted one), or
/// the processed head's corrected heading plus the mounting azimuth
/// (mountingOf).  Returns its AppliedFile.
AppliedFile applyOtherHead(const ApplyContext& x, int station, const std::string& other_in,
                           const std::string& other_out, const Pd0File& main_f,
                           const std::vector<double>& main_new, bool fitted,
                           const std::string& model_name, std::vector<std::string>* warnings) {
  const auto row = x.rows.row_of.find(station);
  const bool has_row = row != x.rows.row_of.end();
  std::vector<std::uint8_t> other_bytes = readPd0Bytes(other_in);
  const Pd0File other_f = decodePd0(other_bytes.data(), other_bytes.size(), other_in);
  std::size_t unpaired = 0;
  std::vector<double> other_new(other_f.ensembles.size(), NAN);
  // the up head's own compass, fitted separately (docs/design.md §14):
  // its own sinusoid at its own headings, no referral; with --model
  // hard_iron its own field where the run fitted one
  const bool own_compass = !x.up_main && x.config.raw.up_compass == UpCompass::kOwn && has_row;
  auto column = [&](const char* name) { return x.run.stations.number(row->second, name); };
  const bool own_field =
      own_compass && model_name == "hard_iron" && std::isfinite(column("up_hard_iron_bf_nT")) &&
      std::isfinite(column("up_hard_iron_br_nT")) && column("H_nT") > 0 &&
      HeadingModel::hardIron(column("up_hard_iron_bf_nT"), column("up_hard_iron_br_nT"),
                             column("H_nT"))
          .valid();
  const bool own_fit = own_field || (own_compass && std::isfinite(column("up_joint_a_deg")) &&
                                     std::isfinite(column("up_joint_b_deg")));
  std::string mounting_used;
  if (own_fit) {
    const HeadingModel own =
        own_field ? HeadingModel::hardIron(column("up_hard_iron_bf_nT"),
                                           column("up_hard_iron_br_nT"), column("H_nT"))
                  : HeadingModel::sinusoid(column("up_joint_a_deg"), column("up_joint_b_deg"));
    other_new = correctedMain(other_f, own);
  } else if (fitted) {
    // up minus down; other minus processed head
    Mounting mount = mountingOf(x.run, row->second);
    if (x.up_main) mount.deg = -mount.deg;
    mounting_used = mount.what;
    other_new = correctedOther(main_f, main_new, other_f, mount.deg, headLag(x.run, row->second),
                               &unpaired);
  }
  if (unpaired)
    warnings->push_back(other_in + ": " + std::to_string(unpaired) +
                        " ensembles without a partner of the other head within 2 s: left "
                        "as recorded");
  AppliedFile a = patchFile(station, x.up_main ? "down" : "up", other_in, other_out,
                            otherHeadLabel(own_field, own_fit, fitted, x.up_main, model_name),
                            &other_bytes, other_f, other_new);
  a.mounting = mounting_used;
  return a;
}

/// Correct one station's file(s) into `o` (its spec with the output paths).
void applyStation(const ApplyContext& x, const RawStationSpec& s, const RawStationSpec& o,
                  ApplyReport* rep) {
  const std::string& main_in = x.up_main ? s.up : s.down;
  const std::string& other_in = x.up_main ? s.down : s.up;
  HeadingModel model;
  const auto row = x.rows.row_of.find(s.station);
  const bool has_row = row != x.rows.row_of.end();
  bool outside_domain = false;
  const CorrectionModel m = has_row ? x.rows.models[row->second] : CorrectionModel::kConstant;
  const bool implausible = has_row && implausibleConstant(x.run.stations, row->second, m);
  const bool fitted = has_row && !implausible &&
                      stationCorrection(x.run.stations, row->second, m, &model, &outside_domain);
  std::vector<std::uint8_t> main_bytes = readPd0Bytes(main_in);
  const Pd0File main_f = decodePd0(main_bytes.data(), main_bytes.size(), main_in);
  std::vector<double> main_new(main_f.ensembles.size(), NAN);
  std::string model_name = "none";
  const std::string from = x.options.from_folder;
  if (fitted) {
    main_new = correctedMain(main_f, model);
    model_name = correctionModelName(m);
  } else if (!has_row) {
    rep->warnings.push_back("station " + std::to_string(s.station) + ": not in " + from +
                            "/stations.csv (skipped or absent): files copied unchanged");
  } else if (implausible) {
    rep->warnings.push_back("station " + std::to_string(s.station) + ": its closed-form "
                            "constant " + x.run.stations.text(row->second, "const_deg") +
                            " deg lies beyond +-90 deg (implausible_constant): not a heading "
                            "offset to apply; files copied unchanged");
  } else {  // the model gave this station no correction
    rep->warnings.push_back("station " + std::to_string(s.station) + ": no " +
                            correctionModelName(m) + " correction there in " + from +
                            "/stations.csv (" +
                            noCorrectionReason(x.run.stations, row->second, m, outside_domain) +
                            "): files copied unchanged");
  }
  const std::string& main_out = x.up_main ? o.up : o.down;
  rep->files.push_back(patchFile(s.station, x.up_main ? "up" : "down", main_in, main_out,
                                 model_name, &main_bytes, main_f, main_new));
  if (other_in.empty()) return;
  rep->files.push_back(applyOtherHead(x, s.station, other_in, x.up_main ? o.down : o.up, main_f,
                                      main_new, fitted, model_name, &rep->warnings));
}

/// The output spec of every station (its files in out_folder/ladcp/),
/// refusing two inputs of one name.
std::vector<RawStationSpec> outputSpecs(const CruiseConfig& c, const std::string& out_folder) {
  std::set<std::string> names;
  auto outName = [&](const std::string& in) {
    if (in.empty()) return in;
    const std::string name = fs::path(in).filename().string();
    if (!names.insert(name).second)
      throw ConfigError("apply: two inputs named " + name + ": cannot be copied into one folder");
    return out_folder + "/ladcp/" + name;
  };
  std::vector<RawStationSpec> specs;
  const bool up_main = c.raw.head == LadcpHead::kUp;
  for (const RawStationSpec& s : c.raw_stations) {
    RawStationSpec o = s;
    // the processed head's name first, as before
    const std::string main_out = outName(up_main ? s.up : s.down);
    const std::string other_out = outName(up_main ? s.down : s.up);
    (up_main ? o.up : o.down) = main_out;
    (up_main ? o.down : o.up) = other_out;
    specs.push_back(o);
  }
  return specs;
}

/// Every station's cast time against its processed head's file, before
/// anything is written (checkCastTime).
void checkCastTimes(const CruiseConfig& c, const RunRows& rows, const CsvTable& stations) {
  for (const RawStationSpec& s : c.raw_stations) {
    const auto row = rows.row_of.find(s.station);
    if (row == rows.row_of.end()) continue;
    const std::string& in = c.raw.head == LadcpHead::kUp ? s.up : s.down;
    const std::vector<std::uint8_t> bytes = readPd0Bytes(in);
    checkCastTime(stations, row->second, decodePd0(bytes.data(), bytes.size(), in), in);
  }
}

}  // namespace

void ApplyOptions::setModel(const std::string& name) {
  if (name == "recommended") {
    model_given = false;
    return;
  }
  if (!parseCorrectionModel(name, &model))
    throw ConfigError("apply: unknown --model '" + name +
                      "'; the models are: recommended (the default: each segment's model "
                      "choice); " + correctionModelChoices());
  model_given = true;
}

ApplyReport applyCorrection(const CruiseConfig& c, const ApplyOptions& opt) {
  if (c.ladcp_format != LadcpFormat::kPd0 || c.raw_stations.empty())
    throw ConfigError("apply: " + (c.file.empty() ? std::string("the config") : c.file) +
                      " has no raw PD0 inputs (inputs.ladcp.format pd0): nothing to correct");
  if (opt.out_folder.empty()) throw ConfigError("apply: --out is required");
  checkOutFolder(c, opt.out_folder);  // (not an input's folder)
  refuseCorrectedInput(c);
  const FolderLock lock(opt.out_folder);  // one apply (or run) writing there at a time
  const RunOutputFolder run = readRunOutputFolder(opt.from_folder);
  ApplyReport rep;
  checkRunCruise(c, run, &rep.warnings);
  const CorrectionModel cruise_model = opt.model_given ? opt.model : recommendedModel(run);
  rep.model = correctionModelName(cruise_model);
  // per station: its own best_model where the run gives one and no --model
  const bool dual = std::any_of(c.raw_stations.begin(), c.raw_stations.end(),
                                [](const RawStationSpec& s) { return !s.down.empty() && !s.up.empty(); });
  const RunRows rows = runRows(run, opt, cruise_model, dual);
  const std::vector<RawStationSpec> specs = outputSpecs(c, opt.out_folder);
  checkCastTimes(c, rows, run.stations);
  makeFolders(opt.out_folder + "/ladcp");
  const ApplyContext x{c, opt, run, rows, c.raw.head == LadcpHead::kUp};
  for (std::size_t i = 0; i < c.raw_stations.size(); ++i) applyStation(x, c.raw_stations[i], specs[i], &rep);
  rep.cruise_yaml = opt.out_folder + "/cruise.yaml";
  writeAppliedConfig(c, specs, opt.out_folder, rep.cruise_yaml);
  rep.corrections_csv = opt.out_folder + "/corrections.csv";
  writeCorrectionsCsv(run, rows.models, rep.corrections_csv);
  return rep;
}

}  // namespace compasscal
