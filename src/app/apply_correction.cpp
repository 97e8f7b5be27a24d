// compasscal: `compasscal apply` (see apply_correction.h).
#include "compasscal/app/apply_correction.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "compasscal/io/folder_lock.h"
#include "compasscal/io/atomic_file.h"
#include "compasscal/core/conventions.h"
#include "compasscal/core/enum_names.h"
#include "compasscal/io/pd0_heading_patch.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/report/column_table.h"
#include "compasscal/report/tool_exports.h"
#include "compasscal/io/yaml_fields.h"

namespace compasscal {

namespace fs = std::filesystem;

namespace {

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
  f.out() << "# Written by `compasscal apply`: the cruise " << c.cruise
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

void writeCorrectionsCsv(const RunOutputFolder& run, const std::vector<CorrectionModel>& models,
                         const std::string& path) {
  AtomicTextFile f(path);
  auto& o = f.out();
  o << "# correction per station in the conventions of the tools (see README, exports.csv):\n"
       "# C = c + a cos(theta) + b sin(theta) [+ a2 cos(2 theta) + b2 sin(2 theta)], theta the\n"
       "# measured magnetic heading; c, a, b, a2, b2 the model's mean and first two harmonics\n"
       "# (exact for the constant, sinusoid and five-term models; hard iron and the deviation\n"
       "# card have higher harmonics, which the corrected PD0 files carry and these columns\n"
       "# do not).  LDEO_IX p.hdg_offset = c (empty for a heading-dependent model, which\n"
       "# LDEO_IX takes as the run's ldeo_deviation_table.m); LADCPproc -c offset,cos,sin\n"
       "# with bias = -C (no second harmonic: a2, b2 are not in it).  The main (down) head's\n"
       "# correction: a dual-head run's up head, corrected by its own model, is in the run's\n"
       "# exports.csv (*_up_head rows) and deviation_table.csv\n";
  const CsvTable& t = run.stations;
  std::vector<CorrectionRow> rows;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    HeadingModel h;
    if (!stationCorrection(t, i, models[i], &h)) continue;
    const FourierTerms k = fourierTerms(h);
    rows.push_back({t.text(i, "station"), t.text(i, "segment"), correctionModelName(models[i]),
                    h.kind == HeadingModelKind::kConstant, k,
                    toolExports(k.c0_deg, k.a_deg, k.b_deg)});
  }
  writeCsv(o, correctionColumns(), rows);
  f.commit();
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
  checkOutFolder(c, opt.out_folder);  // (--out given, not an input's folder)
  const FolderLock lock(opt.out_folder);  // one apply (or run) writing there at a time
  const RunOutputFolder run = readRunOutputFolder(opt.from_folder);
  ApplyReport rep;
  const CorrectionModel cruise_model = opt.model_given ? opt.model : recommendedModel(run);
  rep.model = correctionModelName(cruise_model);
  // per station: its own best_model where the run gives one and no --model
  std::vector<CorrectionModel> models(run.stations.rows.size(), cruise_model);
  std::map<int, std::size_t> row_of;
  for (std::size_t i = 0; i < run.stations.rows.size(); ++i) {
    row_of[static_cast<int>(run.stations.number(i, "station"))] = i;
    if (!opt.model_given) models[i] = stationRecommendedModel(run, i, cruise_model);
  }
  makeFolders(opt.out_folder + "/ladcp");
  std::set<std::string> names;
  std::vector<RawStationSpec> specs;
  const bool up_main = c.raw.head == LadcpHead::kUp;
  for (const RawStationSpec& s : c.raw_stations) {
    RawStationSpec o = s;
    const std::string& main_in = up_main ? s.up : s.down;
    const std::string& other_in = up_main ? s.down : s.up;
    auto outName = [&](const std::string& in) {
      const std::string name = fs::path(in).filename().string();
      if (!names.insert(name).second)
        throw ConfigError("apply: two inputs named " + name + ": cannot be copied into one folder");
      return opt.out_folder + "/ladcp/" + name;
    };
    const std::string main_out = outName(main_in);
    const std::string other_out = other_in.empty() ? "" : outName(other_in);
    (up_main ? o.up : o.down) = main_out;
    if (!other_in.empty()) (up_main ? o.down : o.up) = other_out;
    specs.push_back(o);

    HeadingModel model;
    const auto row = row_of.find(s.station);
    bool outside_domain = false;
    const bool fitted = row != row_of.end() &&
                        stationCorrection(run.stations, row->second, models[row->second], &model,
                                          &outside_domain);
    std::vector<std::uint8_t> main_bytes = readPd0Bytes(main_in);
    const Pd0File main_f = decodePd0(main_bytes.data(), main_bytes.size(), main_in);
    std::vector<double> main_new(main_f.ensembles.size(), NAN);
    std::string model_name = "none";
    if (fitted) {
      main_new = correctedMain(main_f, model);
      model_name = correctionModelName(models[row->second]);
    } else if (row == row_of.end()) {
      rep.warnings.push_back("station " + std::to_string(s.station) + ": not in " +
                             opt.from_folder +
                             "/stations.csv (skipped or absent): files copied unchanged");
    } else {  // the model gave this station no correction
      // the joint sinusoid's and the hard-iron field's notes say why it is
      // missing (the others' are per segment)
      const CorrectionModel m = models[row->second];
      const std::string note = m == CorrectionModel::kJoint ? run.stations.text(row->second, "joint_note")
                               : m == CorrectionModel::kHardIron
                                   ? run.stations.text(row->second, "hard_iron_note")
                                   : std::string();
      const std::string why =
          outside_domain ? "its values there lie outside the model's domain (a hard-iron field at "
                           "least as strong as H, or a card that cannot give every reading)"
                         : "not fitted or not identifiable at this station" +
                               (note.empty() ? std::string("") : ": " + note);
      rep.warnings.push_back("station " + std::to_string(s.station) + ": no " +
                             correctionModelName(models[row->second]) + " correction there in " +
                             opt.from_folder + "/stations.csv (" + why +
                             "): files copied unchanged");
    }
    rep.files.push_back(patchFile(s.station, up_main ? "up" : "down", main_in, main_out,
                                  model_name, &main_bytes, main_f, main_new));
    if (other_in.empty()) continue;
    std::vector<std::uint8_t> other_bytes = readPd0Bytes(other_in);
    const Pd0File other_f = decodePd0(other_bytes.data(), other_bytes.size(), other_in);
    std::size_t unpaired = 0;
    std::vector<double> other_new(other_f.ensembles.size(), NAN);
    // up minus down as the run measured it; other minus processed head
    double mount = row != row_of.end()
                       ? run.stations.number(row->second, "up_minus_down_heading_deg")
                       : NAN;
    if (up_main) mount = -mount;
    // the up head's own compass, fitted separately (docs/design.md §14):
    // its own sinusoid at its own headings, no referral; with --model
    // hard_iron its own field where the run fitted one
    HeadingModel own;
    const bool own_compass = !up_main && c.raw.up_compass == UpCompass::kOwn && row != row_of.end();
    auto column = [&](const char* name) { return run.stations.number(row->second, name); };
    const bool own_field =
        own_compass && model_name == "hard_iron" && std::isfinite(column("up_hard_iron_bf_nT")) &&
        std::isfinite(column("up_hard_iron_br_nT")) && column("H_nT") > 0 &&
        HeadingModel::hardIron(column("up_hard_iron_bf_nT"), column("up_hard_iron_br_nT"),
                               column("H_nT"))
            .valid();
    const bool own_fit = own_field || (own_compass && std::isfinite(column("up_joint_a_deg")) &&
                                       std::isfinite(column("up_joint_b_deg")));
    if (own_fit) {
      own = own_field ? HeadingModel::hardIron(column("up_hard_iron_bf_nT"),
                                               column("up_hard_iron_br_nT"), column("H_nT"))
                      : HeadingModel::sinusoid(column("up_joint_a_deg"), column("up_joint_b_deg"));
      other_new = correctedMain(other_f, own);
    } else if (fitted) {
      other_new = correctedOther(main_f, main_new, other_f, mount,
                                 row != row_of.end() ? headLag(run, row->second) : 0.0, &unpaired);
    }
    if (unpaired)
      rep.warnings.push_back(other_in + ": " + std::to_string(unpaired) +
                             " ensembles without a partner of the other head within 2 s: left "
                             "as recorded");
    rep.files.push_back(patchFile(s.station, up_main ? "down" : "up", other_in, other_out,
                                  otherHeadLabel(own_field, own_fit, fitted, up_main, model_name),
                                  &other_bytes, other_f, other_new));
  }
  rep.cruise_yaml = opt.out_folder + "/cruise.yaml";
  writeAppliedConfig(c, specs, opt.out_folder, rep.cruise_yaml);
  rep.corrections_csv = opt.out_folder + "/corrections.csv";
  writeCorrectionsCsv(run, models, rep.corrections_csv);
  return rep;
}

}  // namespace compasscal
