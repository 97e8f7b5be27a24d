#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "compasscal/app/cruise_run.h"
#include "compasscal/app/model_choice.h"
#include "compasscal/app/station_columns.h"
#include "compasscal/app/station_warnings.h"
#include "compasscal/core/geodesy.h"
#include "compasscal/core/printable_text.h"
#include "compasscal/io/atomic_file.h"
#include "compasscal/io/yaml_fields.h"
#include "compasscal/report/tool_exports.h"

namespace compasscal {

namespace {

void writeStations(const CruiseResult& R, const std::string& path) {
  AtomicTextFile f(path);
  writeCsv(f.out(), stationColumns(R), R.stations);
  f.commit();
}

/// Write a table to path (temporary file + rename).
template <class Row, class Rows>
void writeCsvFile(const std::string& path, const std::vector<Column<Row>>& columns, const Rows& rows) {
  AtomicTextFile f(path);
  writeCsv(f.out(), columns, rows);
  f.commit();
}

/// A row of a per-station table with several rows per station: the station
/// and the index of the row within it.
struct StationItem {
  const StationResult* st;
  std::size_t i;
};

Column<StationItem> stationNumberColumn() {
  return integerColumn<StationItem>("station", "station number",
                                    [](const StationItem& r) { return r.st->number; });
}

/// LDEO_IX's compass comparison of dual-head casts: up minus down heading in
/// 10-degree bins of the down heading, one row per station and bin.
void writeCompassComparison(const CruiseResult& R, const std::string& path) {
  std::vector<StationItem> rows;
  for (const auto& st : R.stations)
    if (st.has_comparison)
      for (std::size_t b = 0; b < st.comparison.bin_center_deg.size(); ++b) rows.push_back({&st, b});
  using C = Column<StationItem>;
  const std::vector<C> columns = {
      stationNumberColumn(),
      realColumn<StationItem>("down_heading_deg", "degree", "centre of the down heading bin", 1,
                              [](const StationItem& r) { return r.st->comparison.bin_center_deg[r.i]; }),
      integerColumn<StationItem>("pairs", "ensemble pairs in the bin",
                                 [](const StationItem& r) { return r.st->comparison.count[r.i]; }),
      realColumn<StationItem>("up_minus_down_deg", "degree", "up minus down heading, circular mean", 3,
                              [](const StationItem& r) { return r.st->comparison.up_minus_down_deg[r.i]; })};
  writeCsvFile(path, columns, rows);
}

/// One model's correction of one station in the tools' conventions.
struct ExportRow {
  const StationResult* st;
  const char* model;
  double c_deg, a_deg, b_deg;
  ToolExports e;
  bool constant = false;  ///< a constant model (LDEO_IX's hdg_offset applies)
};

/// Are the tools' columns of the row given?  Not for an implausible
/// closed-form constant (implausibleConstantWarning: not a heading offset).
bool exportOffsets(const ExportRow& r) {
  return !(r.constant && std::string(r.model) == "heading_independent" &&
           !implausibleConstantWarning(r.st->constant).empty());
}

/// The note column of exports.csv: why the tools' columns are empty, or
/// that in beam (instrument, ship) coordinate PD0 files LADCPproc's -c does
/// nothing (it enters LADCPproc's HEADING_BIAS only in its
/// earth-coordinates branch); "" otherwise.
std::string exportNote(const ExportRow& r) {
  if (!exportOffsets(r))
    return "implausible_constant: not a heading offset to apply (see the station's warnings)";
  const std::string& frame = r.st->recorded_coordinates;
  if (frame.empty() || frame == "earth") return "";
  return "PD0 in " + frame + " coordinates: LADCPproc's -c acts on earth coordinates only " +
         "(here it does nothing); correct the files with compasscal apply";
}

/// The corrections in the tools' conventions.
void writeToolExports(const CruiseResult& R, const std::string& path) {
  std::vector<ExportRow> rows;
  for (const auto& st : R.stations) {
    if (st.skipped) continue;
    // (no constant and no grid where there is no SADCP)
    if (std::isfinite(st.constant.c_deg))
      rows.push_back({&st, "heading_independent", st.constant.c_deg, 0, 0, {}, true});
    if (std::isfinite(st.grid_a_deg))
      rows.push_back({&st, "heading_dependent_grid", 0, st.grid_a_deg, st.grid_b_deg, {}});
    // (none where the joint sinusoid is not identifiable: its note says why)
    if (st.in_joint && std::isfinite(st.joint.a_deg) && std::isfinite(st.joint.b_deg))
      rows.push_back({&st, "heading_dependent_joint", 0, st.joint.a_deg, st.joint.b_deg, {}});
    // a dual-head LADCP's up head has its own model (LDEO_IX treats the heads separately)
    if (st.has_up_joint && std::isfinite(st.up_joint.a_deg) && std::isfinite(st.up_joint.b_deg))
      rows.push_back({&st, "heading_dependent_joint_up_head", 0, st.up_joint.a_deg, st.up_joint.b_deg, {}});
    // the physical fit (each head's of a dual-head run) as its mean and
    // first harmonic: the tools carry a sinusoid; corrected.nc applies the
    // exact shape
    HeadingModel m;
    for (int h = 0; h < (R.dual_hard_iron_done ? 2 : 1); ++h)
      if (h == 0 ? stationHardIronModel(R, st, &m) : stationUpHardIronModel(R, st, &m)) {
        const FourierTerms f = fourierTerms(m);
        rows.push_back({&st, h == 0 ? "hard_iron" : "hard_iron_up_head", f.c0_deg, f.a_deg, f.b_deg, {}});
      }
    // the model choice's recommended model and the cards by name, as their
    // mean and first harmonic (their second harmonic and exact shape:
    // deviation_table.csv, corrected.nc)
    if (st.best.ok && std::isfinite(st.best.a_deg))
      rows.push_back({&st, "recommended", std::isfinite(st.best.const_deg) ? st.best.const_deg : 0.0,
                      st.best.a_deg, st.best.b_deg, {},
                      st.best.heading.kind == HeadingModelKind::kConstant});
    if (st.best.ok && st.best.per_head) {  // a dual-head run: the up head's own (docs/design.md §14)
      const FourierTerms f = fourierTerms(st.best.up_heading);
      rows.push_back({&st, "recommended_up_head", f.c0_deg, f.a_deg, f.b_deg, {}});
    }
    for (CardKind kind : {CardKind::kPhysical, CardKind::kFiveTerm}) {
      const ModelCorrection c = stationCorrection(R, st, cardKindName(kind), /*with_sigmas=*/false);
      if (c.ok && std::isfinite(c.a_deg))
        rows.push_back({&st, cardKindName(kind), c.const_deg, c.a_deg, c.b_deg, {}});
    }
  }
  for (ExportRow& r : rows) r.e = toolExports(r.c_deg, r.a_deg, r.b_deg);
  using Row = ExportRow;
  auto deg = [](const char* name, const char* long_name, double (*get)(const Row&)) {
    return realColumn<Row>(name, "degree", long_name, 3, get);
  };
  const std::vector<Column<Row>> columns = {
      integerColumn<Row>("station", "station number", [](const Row& r) { return r.st->number; }),
      textColumn<Row>("segment", "compass segment", [](const Row& r) { return r.st->segment; }),
      textColumn<Row>("model", "heading model", [](const Row& r) { return std::string(r.model); }),
      deg("c_deg", "constant offset c", [](const Row& r) { return r.c_deg; }),
      deg("a_deg", "cosine coefficient a", [](const Row& r) { return r.a_deg; }),
      deg("b_deg", "sine coefficient b", [](const Row& r) { return r.b_deg; }),
      // (a heading-dependent model's mean alone is no correction: LDEO_IX
      // takes it as ldeo_deviation_table.m, as corrections.csv leaves it)
      deg("ldeo_hdg_offset_deg", "LDEO_IX p.hdg_offset (constant models only)", [](const Row& r) {
        return r.constant && exportOffsets(r) ? r.e.ldeo_hdg_offset_deg : NAN;
      }),
      textColumn<Row>("ladcpproc_c", "ladcpproc -c option", [](const Row& r) {
        const auto n = [](double x) { return formatNumberCell(ColumnKind::kReal, 3, x); };
        if (!exportOffsets(r)) return std::string();
        return "-c " + n(r.e.ladcpproc_offset_deg) + "," + n(r.e.ladcpproc_cos_deg) + "," +
               n(r.e.ladcpproc_sin_deg);
      }),
      deg("codas_angle_0_deg", "CODAS rotation angle, constant", [](const Row& r) { return exportOffsets(r) ? r.e.codas_angle_0_deg : NAN; }),
      deg("codas_angle_cos_H_deg", "CODAS rotation angle, cos(heading) term", [](const Row& r) { return exportOffsets(r) ? r.e.codas_angle_cos_H_deg : NAN; }),
      deg("codas_angle_sin_H_deg", "CODAS rotation angle, sin(heading) term", [](const Row& r) { return exportOffsets(r) ? r.e.codas_angle_sin_H_deg : NAN; }),
      textColumn<Row>("note", "why the tools' columns are empty, or where they do nothing",
                      [](const Row& r) { return exportNote(r); })};
  writeCsvFile(path, columns, rows);
}

/// A heading -> deviation table: the correction C at every 10 deg of
/// measured heading, of the joint sinusoid, the hard-iron model, the two
/// cards and the recommended model (by name; for a dual-head run whose
/// recommended model has a fit per head, the up head's as well).
struct DeviationRow {
  const StationResult* st;
  double heading_deg;
  double joint_deg, hard_iron_deg, card_deg, five_term_deg, recommended_deg, recommended_up_deg;
};

/// C of a model at each measured heading of the table (NaN where none).
struct StationDeviation {
  HeadingModel model;
  bool ok = false;
  double at(double heading_deg) const { return ok ? model.correction(heading_deg) : NAN; }
};

StationDeviation cardDeviation(const CruiseResult& R, const StationResult& st, CardKind kind) {
  const ModelCorrection c = stationCorrection(R, st, cardKindName(kind), /*with_sigmas=*/false);
  return {c.heading, c.ok};
}

std::vector<DeviationRow> deviationRows(const CruiseResult& R) {
  std::vector<DeviationRow> rows;
  for (const auto& st : R.stations) {
    if (!st.in_joint) continue;
    const StationDeviation joint{HeadingModel::sinusoid(st.joint.a_deg, st.joint.b_deg), true};
    StationDeviation hi;
    hi.ok = stationHardIronModel(R, st, &hi.model);
    const StationDeviation card = cardDeviation(R, st, CardKind::kPhysical);
    const StationDeviation five = cardDeviation(R, st, CardKind::kFiveTerm);
    const StationDeviation rec{st.best.heading, st.best.ok};
    const StationDeviation rec_up{st.best.up_heading, st.best.ok && st.best.per_head};
    for (int k = 0; k < 36; ++k) {
      const double th = 10.0 * k;
      rows.push_back({&st, th, joint.at(th), hi.at(th), card.at(th), five.at(th), rec.at(th),
                      rec_up.at(th)});
    }
  }
  return rows;
}

void writeDeviationTable(const CruiseResult& R, const std::string& path) {
  const std::vector<DeviationRow> rows = deviationRows(R);
  using Row = DeviationRow;
  auto correction = [](const char* name, const char* long_name, double Row::*member) {
    return realColumn<Row>(name, "degree", long_name, 3, [member](const Row& r) { return r.*member; });
  };
  std::vector<Column<Row>> columns = {
      integerColumn<Row>("station", "station number", [](const Row& r) { return r.st->number; }),
      textColumn<Row>("segment", "compass segment", [](const Row& r) { return r.st->segment; }),
      integerColumn<Row>("measured_heading_deg", "measured heading (degree)", [](const Row& r) { return r.heading_deg; }),
      correction("joint_correction_deg", "joint sinusoid correction C", &Row::joint_deg),
      correction("hard_iron_correction_deg", "hard-iron correction C", &Row::hard_iron_deg),
      correction("deviation_card_correction_deg", "physical deviation card correction C", &Row::card_deg),
      correction("five_term_correction_deg", "five-term card correction C", &Row::five_term_deg),
      textColumn<Row>("recommended_model", "the model choice's recommended model",
                      [](const Row& r) { return r.st->best.ok ? r.st->best.model : std::string(); }),
      correction("recommended_correction_deg", "recommended model's correction C (the down head's)",
                 &Row::recommended_deg)};
  const bool per_head = std::any_of(R.stations.begin(), R.stations.end(),
                                    [](const StationResult& st) { return st.best.ok && st.best.per_head; });
  if (per_head)  // a dual-head run whose heads are corrected each by its own (docs/design.md §14)
    columns.push_back(correction("recommended_up_head_correction_deg",
                                 "recommended correction C of the up head", &Row::recommended_up_deg));
  writeCsvFile(path, columns, rows);
}

/// One station's LDEO_IX deviation table: the recommended correction C
/// (deg) at the down head's measured heading 0, 5, ..., 360 deg, as the
/// two-row Matlab array `p.down_deviation_table` takes it; "" where the
/// station has no recommended correction.
std::string ldeoTableRows(const StationResult& st) {
  const StationDeviation rec{st.best.heading, st.best.ok};
  std::string headings, corrections;
  for (int k = 0; k <= 72; ++k) {
    const double c = rec.at(5.0 * k);
    if (!std::isfinite(c)) return "";
    char b[32];
    std::snprintf(b, sizeof b, " %d", 5 * k);
    headings += b;
    std::snprintf(b, sizeof b, " %.3f", c);
    corrections += b;
  }
  return "[" + headings.substr(1) + "\n" + std::string(10, ' ') + corrections.substr(1) + "]";
}

/// ldeo_deviation_table.m: a Matlab function giving each station's
/// deviation table for LDEO_IX's misc_fix_compass.m (GEOMAR/LDEO version
/// 10.x, p.down_deviation_table, interpolated at the down-looker's recorded
/// heading and applied with uvrot, clockwise for positive, as
/// w exp(-iC); docs/design.md §9), the recommended model per station.
std::string declinationSource(const CruiseConfig& c);  // (below, with summary.json's)

void writeLdeoDeviationTable(const CruiseResult& R, const std::string& path) {
  AtomicTextFile f(path);
  std::ostream& o = f.out();
  o << "function t = ldeo_deviation_table(stn)\n"
    << "% LDEO_IX deviation tables of cruise " << printableExcerpt(R.config.cruise, 80)
    << ", written by compasscal " COMPASSCAL_VERSION "\n"
    << "% (the recommended model per station, the down head's correction C in deg at\n"
    << "% its measured heading 0:5:360; positive turns the velocities clockwise).\n"
    << "% In cast_params.m:  p.down_deviation_table = ldeo_deviation_table(stn);\n"
    << "% (misc_fix_compass.m, version 0.3 of 2013 and later; a station without a\n"
    << "% correction gives [], which applies none). Do not also put C in p.hdg_offset.\n"
    << "% C is the compass error against magnetic north, the declination not in it\n"
    << "% (each case names the station's, " << printableExcerpt(declinationSource(R.config), 60)
    << "): LDEO_IX applies\n% the declination itself (p.drot, magdev); do not add it to C.\n";
  if (R.config.raw.head == LadcpHead::kBoth)
    o << "% DUAL-HEAD run (head: both): misc_fix_compass rotates only the down-looker's\n"
      << "% bins, and prepinv with its default p.rotup2down = 1 then merges the two\n"
      << "% compasses with the raw headings, so the up-looker never receives C. Correct\n"
      << "% both heads' PD0 files with `compasscal apply` instead and run LDEO_IX on the\n"
      << "% copies (without this table).\n";
  o << "switch stn\n";
  for (const StationResult& st : R.stations) {
    const std::string rows = st.skipped ? "" : ldeoTableRows(st);
    if (rows.empty()) continue;
    char decl[64];
    std::snprintf(decl, sizeof decl, "  %% declination %.2f deg", st.declination_deg);
    o << "  case " << st.number << decl << "\n    t = " << rows << ";\n";
  }
  o << "  otherwise\n    t = [];\nend\nend\n";
  f.commit();
}

/// Heading statistics of every head of every station.
void writeHeads(const CruiseResult& R, const std::string& path) {
  std::vector<StationItem> rows;
  for (const auto& st : R.stations)
    for (std::size_t h = 0; h < st.heads.size(); ++h) rows.push_back({&st, h});
  using Row = StationItem;
  auto head = [](const Row& r) -> const HeadStatistics& { return r.st->heads[r.i]; };
  const std::vector<Column<Row>> columns = {
      stationNumberColumn(),
      textColumn<Row>("head", "head (down or up looking)", [head](const Row& r) { return head(r).head; }),
      integerColumn<Row>("ensembles", "ensembles with a heading", [head](const Row& r) { return head(r).ensembles; }),
      realColumn<Row>("net_turns", "1", "net rotation of the measured heading, turns", 2,
                      [head](const Row& r) { return head(r).net_turns; }),
      realColumn<Row>("total_turns", "1", "total rotation of the measured heading, turns", 2,
                      [head](const Row& r) { return head(r).total_turns; }),
      realColumn<Row>("heading_coverage", "1", "fraction of 10-degree heading bins sampled", 3,
                      [head](const Row& r) { return head(r).coverage; })};
  writeCsvFile(path, columns, rows);
}

/// Which headings each station's package sampled: ensembles used per 10-deg
/// bin of measured heading (the figures' spinning-vs-kiting panel).
void writeHeadingHistogram(const CruiseResult& R, const std::string& path) {
  std::vector<StationItem> rows;
  for (const auto& st : R.stations)
    if (st.reduction.ensembles_used > 0)
      for (std::size_t k = 0; k < 36; ++k) rows.push_back({&st, k});
  using Row = StationItem;
  const std::vector<Column<Row>> columns = {
      stationNumberColumn(),
      integerColumn<Row>("heading_bin_deg", "lower edge of the 10-degree bin of measured heading (degree)",
                         [](const Row& r) { return 10.0 * r.i; }),
      integerColumn<Row>("ensembles", "ensembles used with a measured heading in the bin",
                         [](const Row& r) { return r.st->reduction.heading_histogram[r.i]; })};
  writeCsvFile(path, columns, rows);
}

void writeTable1(const CruiseResult& R, const std::string& path) {
  using Row = Table1Row;
  auto cm = [](const char* name, const char* long_name, double (*get)(const Row&)) {
    return realColumn<Row>(name, "cm s-1", long_name, 3, get);
  };
  const std::vector<Column<Row>> columns = {
      textColumn<Row>("segment", "compass segment", [](const Row& r) { return r.segment; }),
      textColumn<Row>("cast", "virtual cast", [](const Row& r) { return std::string(windowName(r.cast)); }),
      textColumn<Row>("model", "heading model", [](const Row& r) { return std::string(modelName(r.model)); }),
      integerColumn<Row>("n", "stations", [](const Row& r) { return r.n; }),
      cm("mean_u", "mean eastward LADCP - SADCP", [](const Row& r) { return r.mean_u; }),
      cm("mean_v", "mean northward LADCP - SADCP", [](const Row& r) { return r.mean_v; }),
      cm("mean_mag", "mean magnitude of LADCP - SADCP", [](const Row& r) { return r.mean_mag; }),
      cm("rms_u", "rms eastward LADCP - SADCP", [](const Row& r) { return r.rms_u; }),
      cm("rms_v", "rms northward LADCP - SADCP", [](const Row& r) { return r.rms_v; })};
  writeCsvFile(path, columns, R.table1);
}

using Json = nlohmann::ordered_json;

/// A number as summary.json has always carried it: 10 significant digits,
/// null when not finite.
Json jsonNumber(double x) {
  if (!std::isfinite(x)) return nullptr;
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", x);
  return std::strtod(b, nullptr);
}

/// The PD0 files of a raw cruise (down and up heads), for summary.json.
std::size_t rawFileCount(const CruiseConfig& c) {
  std::size_t n = 0;
  for (const RawStationSpec& r : c.raw_stations) n += !r.down.empty() + !r.up.empty();
  return n;
}

/// The raw route's head and CTD settings (inputs.ladcp.head, inputs.ctd).
Json rawInputsJson(const RawStationOptions& o) {
  Json j;
  j["head"] = enumName(o.head);
  if (o.head == LadcpHead::kBoth) j["up_compass"] = enumName(o.up_compass);
  j["ctd_lag_s"] = o.lag_auto ? Json("auto") : jsonNumber(o.lag_s);
  j["ctd_max_lag_s"] = jsonNumber(o.max_lag_s);
  j["ctd_time_reference"] = enumName(o.ctd_time);
  return j;
}

/// The magnetic section: the model and its folder, or the fixed declination.
Json magneticJson(const CruiseConfig& c) {
  Json j;
  if (c.declination_from_model) {
    j["model"] = c.magnetic_model;
    j["model_path"] = c.magnetic_path.empty() ? "GeographicLib's default" : c.magnetic_path;
  } else {
    j["declination_deg"] = jsonNumber(c.declination_deg);
  }
  return j;
}

Json inputsJson(const CruiseResult& R) {
  const CruiseConfig& c = R.config;
  Json j;
  if (c.simulate) {
    j["simulate"] = c.scenario.name;
    j["seed"] = c.scenario.seed;
  } else {
    j["ladcp_format"] = enumName(c.ladcp_format);
    if (c.ladcp_format == LadcpFormat::kNetcdf) {
      j["ladcp"] = c.ladcp_pattern;
      j["ladcp_files"] = c.ladcp_files.size();
    } else {
      j["ladcp_stations"] = c.raw_stations.size();
      j["pd0_files"] = rawFileCount(c);
      j["raw"] = rawInputsJson(c.raw);
    }
    j["sadcp"] = c.use_sadcp ? c.sadcp_file : "none";
  }
  j["navigation"] = enumName(c.navigation);
  if (!c.simulate) j["magnetic"] = magneticJson(c);  // (a simulation's: "declination")
  j["truth"] = R.has_truth ? "yes" : "no";
  return j;
}

/// model.card: the deviation cards' settings as the fits used them (the
/// walk's steps already resolved from model.hard_iron and model.joint).
Json cardSettingsJson(const DeviationCardSettings& d) {
  Json j;
  j["enabled"] = d.enabled;
  j["loss"] = enumName(d.loss);
  j["loss_scale_cm_s"] = jsonNumber(d.loss_scale_cm_s);
  j["walk"] = d.walk;
  j["walk_const_deg"] = jsonNumber(d.walk_const_deg);
  j["walk_hard_iron_nT"] = jsonNumber(d.walk_hard_iron_nT);
  j["walk_soft_iron"] = jsonNumber(d.walk_soft_iron);
  j["walk_first_harmonic_deg"] = jsonNumber(d.walk_first_harmonic_deg);
  j["walk_second_harmonic_deg"] = jsonNumber(d.walk_second_harmonic_deg);
  j["drift_steps_per_day"] = jsonNumber(d.drift_steps_per_day);
  return j;
}

Json settingsJson(const CruiseConfig& c) {
  const ReductionSettings& r = c.reduction;
  Json j;
  j["down_minutes"] = jsonNumber(r.down_window_s / 60);
  j["up_minutes"] = jsonNumber(r.up_window_s / 60);
  j["sadcp_layer_m"] = {jsonNumber(r.layer_top_m), jsonNumber(r.layer_bottom_m)};
  j["sadcp_sigma_floor_m_s"] = jsonNumber(r.sadcp_sigma_floor);
  j["sadcp_time_slack_s"] = jsonNumber(r.sadcp_time_slack_s);
  j["sadcp_max_distance_km"] = jsonNumber(r.sadcp_max_distance_km);
  j["depth_cell_m"] = jsonNumber(r.depth_cell_m);
  j["reference_bins"] = {r.reference_bin_first, r.reference_bin_last};
  j["navigation_max_gap_s"] = jsonNumber(r.nav_max_gap_s);
  j["min_ensembles"] = r.min_ensembles;
  j["oscillation_harmonics"] = enumName(r.oscillation_harmonics);
  j["barotropic"] = enumName(r.barotropic);
  j["fit"] = Json::array();
  for (CastWindow w : c.fit_casts) j["fit"].push_back(windowName(w));
  j["correlation"] = enumName(c.cast_correlation);
  j["grid"] = {{"step_deg", jsonNumber(c.grid.step_deg)},
               {"range_deg", jsonNumber(c.grid.range_deg)},
               {"running_mean", c.grid.running_mean}};
  j["constant_scan_step_deg"] = jsonNumber(c.constant.scan_step_deg);
  j["card"] = cardSettingsJson(c.card);
  return j;
}

Json segmentsJson(const CruiseConfig& c) {
  Json j = Json::array();
  for (const SegmentSpec& s : c.segments)
    j.push_back({{"name", s.name}, {"stations", {s.first_station, s.last_station}}});
  return j;
}

Json skippedJson(const CruiseResult& R) {
  Json j = Json::array();
  for (const auto& st : R.stations)
    if (st.skipped)
      j.push_back({{"station", st.number}, {"source", st.source}, {"reason", st.skip_reason}});
  return j;
}

Json abErrorsJson(const CruiseResult& R) {
  Json j = Json::array();
  for (const AbError& e : R.ab_errors)
    j.push_back({{"segment", e.segment}, {"estimator", e.estimator}, {"n", e.n},
                 {"rms_deg", jsonNumber(e.rms_deg)}});
  return j;
}

/// ", oscillation sigmas x f" where the evidence scaled them (f != 1), and
/// the covariance's factor where their scatter about the fit widened it.
std::string oscillationFactorText(const JointSegmentStep& g) {
  std::string out;
  char t[128];
  if (g.oscillation_sigma_factor != 1) {
    std::snprintf(t, sizeof t, ", oscillation sigmas x %.2g", g.oscillation_sigma_factor);
    out = t;
  }
  if (g.oscillation_covariance_factor != g.oscillation_sigma_factor) {
    std::snprintf(t, sizeof t, " (x %.2g in the covariance: their scatter about the fit, chi2/dof %.2f)",
                  g.oscillation_covariance_factor, g.oscillation_scatter);
    out += out.empty() ? ", oscillation sigmas" + std::string(t) : std::string(t);
  }
  return out;
}

/// A fit's random-walk step per segment, with each candidate's evidence
/// (-2 log p(data | q) up to a constant) and posterior weight.
Json stepsJson(const CruiseConfig& c, const std::vector<JointSegmentStep>& steps,
               const std::vector<double>& candidates, const char* key) {
  Json out = Json::array();
  for (const JointSegmentStep& g : steps) {
    Json e;
    e["segment"] = c.segmentName(g.segment);
    e["stations"] = g.stations;
    e[key] = jsonNumber(g.q);
    e["oscillation_sigma_factor"] = jsonNumber(g.oscillation_sigma_factor);
    // the oscillation rows' chi^2/(m - p_eff) at the solution (null: not
    // computed) and the factor the covariance used
    e["oscillation_scatter"] = jsonNumber(g.oscillation_scatter);
    e["oscillation_covariance_factor"] = jsonNumber(g.oscillation_covariance_factor);
    if (!std::isnan(g.first_order_sigma_deg)) {  // the heading-dependent walks
      // the SADCP comparison's first-order sigma of (a, b), deg (null: none)
      e["first_order_sigma_deg"] = jsonNumber(g.first_order_sigma_deg);
      e["oscillation_evidence"] = g.oscillation;
    }
    e["candidates"] = Json::array();
    for (std::size_t i = 0; i < g.weight.size() && i < candidates.size(); ++i)
      e["candidates"].push_back({{key, jsonNumber(candidates[i])},
                                 {"m2_log_evidence", jsonNumber(g.m2_log_evidence[i])},
                                 {"weight", jsonNumber(g.weight[i])}});
    out.push_back(e);
  }
  return out;
}

Json jointJson(const CruiseConfig& c, const JointFitResult& J, const char* model) {
  const JointFitSettings& js = c.joint;
  Json j;
  j["model"] = model;
  j["loss"] = enumName(js.loss);
  j["loss_scale_cm_s"] = jsonNumber(js.loss_scale_cm_s);
  j["q_deg"] = jsonNumber(J.q_deg);
  j["q_mode"] = js.auto_q ? "auto (evidence per segment, marginalised)" : "fixed";
  j["step"] = js.step == WalkStep::kStation ? "per station" : "per sqrt(day)";
  j["zero_prior_deg"] = jsonNumber(js.zero_prior_deg);
  j["start"] = enumName(js.start);
  j["oscillation_scatter_floor"] = js.oscillation_scatter_floor;
  j["heading_oscillation"] = js.heading_oscillation;
  j["oscillation_sigma_factors"] = Json::array();
  for (double f : js.oscillation_sigma_factors) j["oscillation_sigma_factors"].push_back(jsonNumber(f));
  j["drift_deg_per_day"] = jsonNumber(js.drift_prior);
  j["scale_by_noise"] = js.scale_by_noise;
  j["max_iterations"] = js.max_iterations;
  j["function_tolerance"] = jsonNumber(js.function_tolerance);
  j["noise_scale"] = jsonNumber(J.noise_scale);
  j["effective_parameters"] = jsonNumber(J.effective_parameters);
  j["data_residuals"] = J.data_residuals;
  j["ceres"] = {{"converged", J.converged}, {"termination", J.termination},
                {"iterations", J.iterations}, {"initial_cost", jsonNumber(J.initial_cost)},
                {"final_cost", jsonNumber(J.final_cost)}};
  j["q_by_segment"] = stepsJson(c, J.segment_step, J.q_curve_deg, "q_deg");
  j["covariance_method"] = J.covariance_method;
  j["seconds"] = jsonNumber(J.seconds);
  j["seconds_solve"] = jsonNumber(J.seconds_solve);
  j["seconds_covariance"] = jsonNumber(J.seconds_covariance);
  return j;
}

/// The walk's drift per segment: a steady change of the field, nT per day
/// (with model.joint.step: station the walk and its drift count per station).
Json walkDriftJson(const CruiseResult& R) {
  const CruiseConfig& c = R.config;
  Json j = Json::array();
  for (const HardIronWalkDrift& d : R.hard_iron_walk.drift)
    j.push_back({{"segment", c.segmentName(d.segment)},
                 {"bf_nT_per_day", jsonNumber(d.bf_nT_per_day)},
                 {"br_nT_per_day", jsonNumber(d.br_nT_per_day)},
                 {"bf_sd_nT_per_day", jsonNumber(d.bf_sd_nT_per_day)},
                 {"br_sd_nT_per_day", jsonNumber(d.br_sd_nT_per_day)},
                 {"rho", jsonNumber(d.rho)}});
  return j;
}

Json hardIronJson(const CruiseResult& R) {
  const CruiseConfig& c = R.config;
  Json j;
  // a dual-head run: the down head's fit in the fields of the one-compass
  // fit, the up head's in up_head_segments
  const HardIronFitResult& fit = R.dual_hard_iron_done ? R.dual_hard_iron.head[0] : R.hard_iron;
  j["done"] = R.hasHardIron();
  j["note"] = R.hard_iron_note;
  j["converged"] = fit.converged;
  j["termination"] = fit.termination;
  j["noise_scale"] = jsonNumber(fit.noise_scale);
  j["walk_nT_per_sqrt_day"] = jsonNumber(R.hard_iron_walk.walk_nT_per_sqrt_day);
  j["walk_mode"] = c.hard_iron_walk.walk_auto ? "auto (evidence per segment, marginalised)" : "fixed";
  j["walk_by_segment"] = stepsJson(c, R.hard_iron_walk.segment_step, R.hard_iron_walk.walk_curve_nT, "walk_nT");
  j["drift_prior_nT_per_day"] = jsonNumber(c.hard_iron_walk.drift_nT_per_day);
  j["walk_time_step"] = enumName(c.hard_iron_walk.step);
  j["walk_drift"] = walkDriftJson(R);
  auto segments = [&c](const HardIronFitResult& f) {
    Json list = Json::array();
    for (std::size_t g = 0; g < f.segment.size(); ++g) {
      const HardIronSegmentFit& h = f.segment[g];
      list.push_back({{"segment", c.segmentName(static_cast<int>(g))},
                      {"stations", h.stations}, {"bf_nT", jsonNumber(h.bf_nT)},
                      {"br_nT", jsonNumber(h.br_nT)}, {"bf_sd_nT", jsonNumber(h.sbf_nT)},
                      {"br_sd_nT", jsonNumber(h.sbr_nT)}, {"rho", jsonNumber(h.rho)},
                      {"note", h.note}});
    }
    return list;
  };
  j["segments"] = segments(fit);
  if (R.dual_hard_iron_done) j["up_head_segments"] = segments(R.dual_hard_iron.head[1]);
  return j;
}

/// The virtual casts' correlation the fits used (docs/design.md §3).
Json castCorrelationJson(const CruiseResult& R) {
  const CastCorrelation& c = R.cast_correlation;
  Json j;
  j["mode"] = enumName(R.config.cast_correlation);
  j["estimated"] = c.estimated;
  j["note"] = c.note;
  const CastWindow d = CastWindow::kDown, u = CastWindow::kUp, m = CastWindow::kMean;
  j["correlation"] = {{"down_up", jsonNumber(c.correlation(d, u))},
                      {"down_mean", jsonNumber(c.correlation(d, m))},
                      {"up_mean", jsonNumber(c.correlation(u, m))}};
  j["relative_variance"] = {{"down", jsonNumber(c.relativeVariance(d))},
                            {"up", jsonNumber(c.relativeVariance(u))},
                            {"mean", jsonNumber(c.relativeVariance(m))}};
  j["stations"] = {{"down_up", c.stations[0]}, {"down_mean", c.stations[1]}, {"up_mean", c.stations[2]}};
  return j;
}

/// Per segment, the stations' pooled second harmonic and whether the run
/// took the evidence with it (reduction.oscillation_harmonics auto).
Json secondHarmonicJson(const CruiseResult& R) {
  auto segments = [&R](const std::vector<SecondHarmonicPool>& pools) {
    Json list = Json::array();
    for (std::size_t g = 0; g < pools.size(); ++g) {
      const SecondHarmonicPool& P = pools[g];
      list.push_back({{"segment", R.config.segmentName(static_cast<int>(g))},
                      {"stations", P.stations},
                      {"a2_deg", jsonNumber(P.a2_deg)},
                      {"b2_deg", jsonNumber(P.b2_deg)},
                      {"a2_sd_deg", jsonNumber(P.a2_sd_deg)},
                      {"b2_sd_deg", jsonNumber(P.b2_sd_deg)},
                      {"rho", jsonNumber(P.rho)},
                      {"chi2", jsonNumber(P.chi2)},
                      {"regressed", P.present}});
    }
    return list;
  };
  Json j;
  j["mode"] = enumName(R.config.reduction.oscillation_harmonics);
  j["segments"] = segments(R.second_harmonic);
  // the up head's own compass (heads fitted separately)
  if (!R.up_second_harmonic.empty()) j["up_head_segments"] = segments(R.up_second_harmonic);
  return j;
}

/// Which evidence the run used, and how many stations each source pinned.
Json evidenceJson(const CruiseResult& R) {
  Json j;
  j["use_sadcp"] = R.config.use_sadcp;
  j["heading_oscillation"] = R.config.joint.heading_oscillation;
  j["notes"] = R.evidence_notes;
  j["stations_pinned"] = Json::object();
  for (const auto& kv : R.evidence_counts) j["stations_pinned"][kv.first] = kv.second;
  return j;
}

/// The dual-head fit: mounting azimuth per segment, scales, the up head's coverage.
Json dualHeadJson(const CruiseResult& R) {
  const DualHeadFitResult& D = R.dual_head_fit;
  Json j;
  j["converged"] = D.converged;
  j["termination"] = D.termination;
  j["iterations"] = D.iterations;
  j["sadcp_noise_scale"] = jsonNumber(D.noise_scale);
  j["comparison_scale"] = jsonNumber(D.comparison_scale);
  j["sadcp_residuals"] = D.sadcp_residuals;
  j["comparison_residuals"] = D.comparison_residuals;
  j["mounting_deg"] = Json::array();
  for (const MountingFit& m : D.mounting)
    j["mounting_deg"].push_back({{"segment", R.config.segmentName(m.segment)},
                                 {"fitted", m.fitted},
                                 {"deg", jsonNumber(m.fitted ? m.deg : NAN)},
                                 {"sd_deg", jsonNumber(m.sd_deg)}});
  j["walk_by_segment"] = Json::array();  // the steps the single-model fit's evidence chose
  for (std::size_t g = 0; g < D.segment_q_deg.size(); ++g)
    j["walk_by_segment"].push_back({{"segment", R.config.segmentName(static_cast<int>(g))},
                                    {"q_deg", jsonNumber(D.segment_q_deg[g])},
                                    {"marginalised", static_cast<bool>(D.marginalised[g])}});
  j["up_joint_coverage95"] = jsonNumber(R.up_joint_coverage95);
  j["up_joint_coverage_stations"] = R.up_joint_coverage_stations;
  j["seconds"] = jsonNumber(D.seconds);
  return j;
}

/// summary.json's model_choice: the cards per segment (parameters with
/// sigma, full covariance), the comparison, the recommendation.
Json modelChoiceJson(const CruiseResult& R) {
  const ModelChoice& C = R.choice;
  Json j;
  j["done"] = C.done;
  j["note"] = C.note;
  j["folds"] = R.config.compare.folds;
  j["rule"] = enumName(R.config.compare.rule);
  j["scored_on"] = enumName(C.scored_on);  // sadcp, or oscillation where no station has SADCP
  j["recommended_converged"] = C.recommended_converged;
  j["seconds"] = jsonNumber(C.seconds);
  j["segments"] = Json::array();
  for (std::size_t g = 0; g < C.comparison.size(); ++g) {
    const SegmentComparison& sc = C.comparison[g];
    Json seg;
    seg["segment"] = R.config.segmentName(static_cast<int>(g));
    seg["recommended"] = C.recommended[g];
    seg["lowest"] = sc.lowest >= 0 ? sc.score[sc.lowest].model : std::string();
    // why the rule's choice was set aside, the rule then choosing among the
    // others ("" where it stands), and which model it was
    seg["set_aside"] = g < C.set_aside.size() ? C.set_aside[g] : std::string();
    seg["set_aside_model"] = sc.set_aside >= 0 ? sc.score[sc.set_aside].model : std::string();
    seg["scores"] = Json::array();
    for (const ModelScore& m : sc.score)
      seg["scores"].push_back({{"model", m.model}, {"cv", jsonNumber(m.cv)},
                               {"delta", jsonNumber(m.delta)}, {"delta_se", jsonNumber(m.delta_se)},
                               {"stations", m.stations}, {"note", m.note}});
    for (const DeviationCardFit* f : {&C.card, &C.five_term}) {
      if (f->segment.size() <= g) continue;
      const CardSegmentFit& sf = f->segment[g];
      Json card;
      for (int i = 0; i < 5; ++i)
        card[cardParameterName(f->kind, i)] = {jsonNumber(sf.estimate.p[i]), jsonNumber(sf.estimate.sd(i))};
      card["cov"] = Json::array();
      for (double c : sf.estimate.cov) card["cov"].push_back(jsonNumber(c));
      card["stations"] = sf.stations;
      // the segment's own noise level; the covariance is the envelope of
      // the model-based one at it and the leave-one-station-out jackknife
      card["noise_scale"] = jsonNumber(sf.noise_scale);
      card["note"] = sf.note;
      seg[std::string(cardKindName(f->kind)) + "_segment"] = card;
    }
    j["segments"].push_back(seg);
  }
  j["card_converged"] = C.card.converged;
  j["card_walk_converged"] = C.card.walk.converged;
  j["five_term_converged"] = C.five_term.converged;
  j["five_term_walk_converged"] = C.five_term.walk.converged;
  return j;
}

/// Where the stations' declination came from: a magnetic model, a fixed
/// value, or (a simulated cruise) the scenario's field, whose own model or
/// fixed field the simulator used for every station.
std::string declinationSource(const CruiseConfig& c) {
  auto fixed = [](double deg) { return "fixed " + formatNumberCell(ColumnKind::kReal, 3, deg) + " deg"; };
  if (c.simulate) {
    const Scenario& sc = c.scenario;
    return "simulated: " + (sc.fixed_H_nT > 0 ? fixed(sc.fixed_declination_deg) + ", H " +
                                                    formatNumberCell(ColumnKind::kReal, 1, sc.fixed_H_nT) + " nT"
                                              : "model " + sc.magnetic_model);
  }
  return c.declination_from_model ? "model " + c.magnetic_model : fixed(c.declination_deg);
}

Json summaryJson(const CruiseResult& R) {
  const CruiseConfig& c = R.config;
  Json j;
  j["software"] = "compasscal " COMPASSCAL_VERSION;
  j["cruise"] = c.cruise;
  j["config"] = c.file;
  j["inputs"] = inputsJson(R);
  j["declination"] = declinationSource(c);
  j["settings"] = settingsJson(c);
  j["segments"] = segmentsJson(c);
  j["counts"] = {{"stations", R.stations.size()}, {"used", R.stations.size() - R.skipped()},
                 {"skipped", R.skipped()}};
  j["skipped"] = skippedJson(R);
  j["ab_rms_error_deg"] = abErrorsJson(R);
  j["hard_iron"] = hardIronJson(R);
  if (c.joint_enabled) {
    j["joint"] = jointJson(c, R.joint, "sinusoid");
    j["joint_constant"] = jointJson(c, R.joint_constant, "constant");
    j["cast_correlation"] = castCorrelationJson(R);
    j["oscillation_harmonics"] = secondHarmonicJson(R);
    j["joint_coverage95"] = jsonNumber(R.joint_coverage95);
    j["hard_iron_coverage95"] = jsonNumber(R.hard_iron_coverage95);
    j["recommended_coverage95"] = jsonNumber(R.recommended_coverage95);
    j["evidence"] = evidenceJson(R);
    if (R.dual_head) j["dual_head"] = dualHeadJson(R);
  }
  j["model_choice"] = modelChoiceJson(R);
  j["warnings"] = R.warnings;
  // each station's own warnings (decoder, screening, CTD alignment), for report.html
  j["station_warnings"] = Json::array();
  for (const auto& st : R.stations)
    for (const auto& w : st.warnings)
      j["station_warnings"].push_back({{"station", st.number}, {"warning", w}});
  j["warning_counts"] = warningCounts(R);
  j["timings_s"] = Json::object();
  for (const auto& kv : R.timings_s) j["timings_s"][kv.first] = jsonNumber(kv.second);
  return j;
}


void writeSummary(const CruiseResult& R, const std::string& path) {
  AtomicTextFile f(path);
  // text from the inputs is not always valid UTF-8 (a binary file given by
  // mistake): replaced by U+FFFD rather than failing the run
  f.out() << summaryJson(R).dump(2, ' ', false, Json::error_handler_t::replace) << '\n';
  f.commit();
}

}  // namespace

namespace {

/// Every file a run may write into its output folder.
const char* const kOutputNames[] = {"stations.csv", "table1.csv", "summary.json",
                                    "headings.csv", "heads.csv", "compass_comparison.csv", "exports.csv",
                                    "deviation_table.csv", "ldeo_deviation_table.m", "corrected.nc",
                                    // written after the run by the report (app/cruise_report.h)
                                    "stations.nc", "report.html", "figures"};

void writeOutputFiles(const CruiseResult& R, const std::string& folder) {
  writeStations(R, folder + "/stations.csv");
  writeTable1(R, folder + "/table1.csv");
  writeSummary(R, folder + "/summary.json");
  writeHeadingHistogram(R, folder + "/headings.csv");
  bool raw = false, dual = false;
  for (const auto& st : R.stations) {
    raw |= st.raw_loaded;
    dual |= st.has_comparison;
  }
  if (raw) writeHeads(R, folder + "/heads.csv");
  if (dual) writeCompassComparison(R, folder + "/compass_comparison.csv");
  writeToolExports(R, folder + "/exports.csv");
  writeDeviationTable(R, folder + "/deviation_table.csv");
  // (LDEO_IX's table is the down-looker's: not written where the up head is the main one)
  if (R.config.raw.head != LadcpHead::kUp) writeLdeoDeviationTable(R, folder + "/ldeo_deviation_table.m");
  if (R.config.joint_enabled) writeCorrectedNetcdf(R, folder + "/corrected.nc");
}


/// Is path inside folder (both made absolute and normalised)?
bool isInside(const std::string& path, const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string p = fs::weakly_canonical(fs::absolute(path, ec), ec).string();
  const std::string f = fs::weakly_canonical(fs::absolute(folder, ec), ec).string();
  return !f.empty() && (p == f || p.compare(0, f.size() + 1, f + "/") == 0);
}

}  // namespace

void checkOutputFolder(const CruiseConfig& c, const std::string& folder) {
  namespace fs = std::filesystem;
  std::vector<std::string> inputs = c.ladcp_files;
  for (const RawStationSpec& r : c.raw_stations)
    for (const std::string* f : {&r.down, &r.up, &r.ctd}) inputs.push_back(*f);
  for (const std::string* f : {&c.file, &c.sadcp_file, &c.navigation_file, &c.truth_file})
    inputs.push_back(*f);
  for (const std::string& f : inputs)
    if (!f.empty() && isInside(f, folder))
      throw ConfigError("output folder " + folder + " holds the run's input " + f +
                        ": choose an output folder outside the inputs");
  std::error_code ec;
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec))
    throw ConfigError("output folder " + folder + " is a file");
}

namespace {

/// Names in folder that a run does not write (a user's files beside the
/// outputs): they are carried over into the new set.
std::vector<std::string> foreignEntries(const std::string& folder) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(folder, ec)) {
    const std::string name = e.path().filename().string();
    bool ours = false;
    for (const char* o : kOutputNames) ours |= name == o;
    if (!ours) out.push_back(name);
  }
  return out;
}

/// Rename each name from one folder into another; false (and those moved
/// so far moved back) when one fails.
bool moveEntries(const std::vector<std::string>& names, const std::string& from,
                 const std::string& to) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (std::rename((from + "/" + names[i]).c_str(), (to + "/" + names[i]).c_str()) != 0) {
      for (std::size_t k = 0; k < i; ++k)
        std::rename((to + "/" + names[k]).c_str(), (from + "/" + names[k]).c_str());
      return false;
    }
  return true;
}

}  // namespace

void writeRunOutputs(const CruiseResult& R, const std::string& folder) {
  checkOutputFolder(R.config, folder);
  const std::string staging = makeStagingFolder(folder);
  std::error_code ec;
  try {
    writeOutputFiles(R, staging);
  } catch (...) {
    std::filesystem::remove_all(staging, ec);
    throw;
  }
  const std::vector<std::string> foreign = foreignEntries(folder);
  if (!moveEntries(foreign, folder, staging)) {
    std::filesystem::remove_all(staging, ec);
    throw std::runtime_error("cannot carry the other files of " + folder +
                             " over into the new outputs: old outputs left in place");
  }
  try {
    swapFolderIn(staging, folder);
  } catch (...) {
    moveEntries(foreign, staging, folder);
    std::filesystem::remove_all(staging, ec);
    throw;
  }
}

namespace {

/// printf into a std::string (no truncation).
template <class... Args>
std::string formatted(const char* fmt, Args... args) {
  const int n = std::snprintf(nullptr, 0, fmt, args...);
  std::string out(n > 0 ? n : 0, '\0');
  if (n > 0) std::snprintf(out.data(), out.size() + 1, fmt, args...);
  return out;
}

/// The summary.txt line on the casts' correlation.
std::string castCorrelationText(const CastCorrelation& c) {
  if (!c.estimated) return "Virtual casts treated as independent: " + c.note + "\n";
  const CastWindow d = CastWindow::kDown, u = CastWindow::kUp, m = CastWindow::kMean;
  return formatted("Virtual casts decorrelated: correlation down-up %.2f, down-mean %.2f, up-mean %.2f; "
                   "relative variance %.2f / %.2f / %.2f (%d stations)\n",
                   c.correlation(d, u), c.correlation(d, m), c.correlation(u, m), c.relativeVariance(d),
                   c.relativeVariance(u), c.relativeVariance(m), c.stations[1]);
}

/// Per segment, the heading oscillation's pooled second harmonic and
/// whether its evidence with it regressed was taken ("" unless
/// reduction.oscillation_harmonics is auto).
std::string secondHarmonicText(const CruiseResult& R) {
  if (R.second_harmonic.empty()) return "";
  std::string out = "Second harmonic in the heading oscillation (taken where chi2 >= " +
                    formatted("%.1f", kSecondHarmonicChi2) + "):\n";
  auto lines = [&](const std::vector<SecondHarmonicPool>& pools, const std::string& head) {
    for (std::size_t g = 0; g < pools.size(); ++g) {
      const SecondHarmonicPool& P = pools[g];
      const std::string name = R.config.segmentName(static_cast<int>(g)) + head;
      if (P.stations == 0) {
        out += formatted("  %-20s no station's evidence\n", name.c_str());
        continue;
      }
      out += formatted(
          "  %-20s a2 %6.2f +- %4.2f, b2 %6.2f +- %4.2f deg, chi2 %6.1f, %d station%s: %s\n",
          name.c_str(), P.a2_deg, P.a2_sd_deg, P.b2_deg, P.b2_sd_deg, P.chi2, P.stations,
          P.stations == 1 ? "" : "s", P.present ? "regressed" : "first harmonic only");
    }
  };
  lines(R.second_harmonic, "");
  lines(R.up_second_harmonic, " (up head)");
  return out;
}

/// The station report's constant line: the closed form and its scan, the
/// joint constant; "none" without a SADCP comparison.
std::string stationConstantLine(const StationResult& st) {
  const std::string own = std::isfinite(st.constant.c_deg)
                              ? formatted("%.2f deg (scan %.1f)", st.constant.c_deg,
                                          st.constant_scan.c_deg)
                              : std::string("none (no SADCP comparison)");
  const JointStationFit& j = st.joint_constant;
  const std::string joint = !std::isfinite(j.a_deg)   ? std::string("none")
                            : std::isfinite(j.sa_deg) ? formatted("%.2f +- %.2f deg", j.a_deg, j.sa_deg)
                                                      : formatted("%.2f deg (no sigma)", j.a_deg);
  return "  constant offset: " + own + ", joint " + joint + "\n";
}

/// The station's sinusoid line of the station report: the grid's and the
/// joint fit's (a, b) with sigmas, or why the joint has none; the phase
/// undetermined where the amplitude is within its sigma.
std::string stationSinusoidLine(const StationResult& st) {
  const JointStationFit& j = st.joint;
  std::string line = "  sinusoid: " +
                     (std::isfinite(st.grid_a_deg) && std::isfinite(st.grid_b_deg)
                          ? formatted("grid a = %.0f, b = %.0f deg; ", st.grid_a_deg, st.grid_b_deg)
                          : std::string("grid: none; "));
  std::string note = st.joint_note;  // on one line (the text keeps its commas)
  for (char& ch : note)
    if (ch == '\n' || ch == '\r') ch = ' ';
  if (!std::isfinite(j.a_deg) || !std::isfinite(j.b_deg))
    return line + "joint: " + (note.empty() ? "not fitted" : note) + "\n";
  if (!std::isfinite(j.sa_deg) || !std::isfinite(j.sb_deg))
    return line + formatted("joint a = %.2f, b = %.2f deg (no sigma: %s)\n", j.a_deg, j.b_deg,
                            note.empty() ? "covariance not computable" : note.c_str());
  line += formatted("joint a = %.2f +- %.2f, b = %.2f +- %.2f deg (rho %.2f), amplitude %.2f +- %.2f deg, ",
                    j.a_deg, j.sa_deg, j.b_deg, j.sb_deg, j.rho, j.amp_deg, j.amp_sd_deg);
  if (std::isfinite(j.phase_sd_deg))
    return line + formatted("phase %.1f +- %.1f deg\n", j.phase_deg, j.phase_sd_deg);
  return line + "phase undetermined\n";  // the amplitude within its sigma: any phase fits
}

}  // namespace

std::string formatStationReport(const CruiseResult& R) {
  std::ostringstream o;
  std::string line;
  for (const auto& st : R.stations) {
    line = formatted("Station %d (%s)\n", st.number, st.source.c_str());
    o << line;
    if (st.skipped) {
      o << "  skipped: " << st.skip_reason << "\n\n";
      continue;
    }
    const auto& red = st.reduction;
    line = formatted("  %s - %s, %s, max depth %.0f m, %d ensembles, declination %.2f deg\n",
                     isoTime(red.t_start).c_str(), isoTime(red.t_end).c_str(),
                     positionText(red.lat, red.lon).c_str(), red.max_depth_m, red.ensembles_used,
                     st.declination_deg);
    o << line;
    if (st.raw_loaded) {
      line = formatted("  LADCP-CTD lag %.2f s (t_ctd = t_ladcp + lag; correlation %.3f)\n",
                       st.lag_s, st.lag_correlation);
      o << line;
      for (const auto& h : st.heads) {
        line = formatted("  %s head: %d ensembles, net %.1f turns, total %.1f turns, %.0f%% of 10-deg heading bins\n",
                         h.head.c_str(), h.ensembles, h.net_turns, h.total_turns, 100 * h.coverage);
        o << line;
      }
      if (st.has_comparison) {
        line = formatted("  compass comparison: up - down heading %.1f deg, heading-dependent part +-%.1f deg\n",
                         st.comparison.mean_deg, st.comparison.harmonic_amp_deg);
        o << line;
      }
      for (const auto& w : st.warnings) o << "  warning: " << w << "\n";
    }
    line = formatted("  package turns %.1f, flow past the package %.2f m/s\n",
                     red.package_turns, red.flow_past_package_ms);
    o << line;
    o << "  virtual cast  window              SADCP u, v +- sigma (cm/s)   LADCP u, v     LADCP-SADCP: orig   const   grid   joint (|d|, cm/s)\n";
    for (int w = 0; w < 3; ++w) {
      if (!red.cast_ok[w]) {
        o << "  " << windowName(CastWindow(w)) << ": " << red.cast_reason[w] << "\n";
        continue;
      }
      const VirtualCast& vc = red.cast[w];
      const Complex L = st.misfit[int(FitModel::kOrig)][w] + vc.sadcp;
      auto mag = [&](FitModel m) { return 100 * std::abs(st.misfit[int(m)][w]); };
      const double joint = st.in_joint ? mag(FitModel::kJoint) : NAN;
      char joint_text[16];
      if (std::isfinite(joint)) std::snprintf(joint_text, sizeof joint_text, "%7.1f", joint);
      else std::snprintf(joint_text, sizeof joint_text, "%7s", "--");  // no joint fit there
      line = formatted("  %-5s  %s-%s  %7.1f %7.1f +- %4.1f (%d)   %7.1f %7.1f   %7.1f %7.1f %7.1f %s\n",
                       windowName(CastWindow(w)), isoTime(vc.t_start).substr(11, 8).c_str(),
                       isoTime(vc.t_end).substr(11, 8).c_str(), 100 * vc.sadcp.real(),
                       100 * vc.sadcp.imag(), 100 * vc.sadcp_sigma, vc.sadcp_profiles, 100 * L.real(),
                       100 * L.imag(), mag(FitModel::kOrig), mag(FitModel::kConstant),
                       mag(FitModel::kGrid), joint_text);
      o << line;
    }
    o << stationConstantLine(st) << stationSinusoidLine(st) << "\n";
  }
  return o.str();
}

namespace {

/// One segment's drift of the hard-iron walk (nT per day), or why it has
/// none (its segment's note: not identifiable, e.g. the field at the edge
/// of its domain), never "nan".
std::string walkDriftLine(const CruiseResult& R, const HardIronWalkDrift& d) {
  const std::string name = R.config.segmentName(d.segment);
  if (!std::isfinite(d.bf_nT_per_day) || !std::isfinite(d.br_nT_per_day)) {
    std::string why = notIdentifiableIn(R.hard_iron_walk.segment_step, d.segment);
    if (why.empty()) why = "no estimate";
    return formatted("  %-20s ", name.c_str()) + why + "\n";
  }
  std::string line;
  if (!std::isfinite(d.bf_sd_nT_per_day) || !std::isfinite(d.br_sd_nT_per_day))
    line = formatted("  %-20s forward %8.0f nT/day, starboard %8.0f nT/day (no sigma: covariance "
                     "not computable)\n",
                     name.c_str(), d.bf_nT_per_day, d.br_nT_per_day);
  else
    line = formatted("  %-20s forward %8.0f +- %5.0f nT/day, starboard %8.0f +- %5.0f nT/day\n",
                     name.c_str(), d.bf_nT_per_day, d.bf_sd_nT_per_day, d.br_nT_per_day,
                     d.br_sd_nT_per_day);
  return line;
}

}  // namespace

std::string formatExportsNote(const CruiseResult& R) {
  std::map<std::string, int> frames;
  for (const StationResult& st : R.stations)
    if (!st.recorded_coordinates.empty() && st.recorded_coordinates != "earth")
      ++frames[st.recorded_coordinates];
  if (frames.empty()) return "";
  std::string which;
  for (const auto& [frame, n] : frames)
    which += (which.empty() ? "" : ", ") + std::to_string(n) + " stations' in " + frame;
  return "exports.csv: the PD0 files are not in earth coordinates (" + which +
         "): LADCPproc's -c terms act on earth-coordinate data only and do nothing here; "
         "correct the files with compasscal apply\n";
}

std::string formatTable1(const CruiseResult& R) {
  std::ostringstream o;
  std::string line;
  const bool any_sadcp =
      std::any_of(R.table1.begin(), R.table1.end(), [](const Table1Row& r) { return r.n > 0; });
  if (!any_sadcp)  // (nine tables of dashes, one per segment and cast, said nothing more)
    o << "VELOCITY ERROR (LADCP - SADCP): no station has SADCP, so Table 1 is empty "
         "(table1.csv, n = 0)\n";
  else
    o << "VELOCITY ERROR (LADCP - SADCP), cm/s\n";
  for (int w : {2, 0, 1}) {
    if (!any_sadcp) break;
    std::string seg;
    for (const auto& r : R.table1) {
      if (int(r.cast) != w) continue;
      if (r.segment != seg) {
        seg = r.segment;
        line = formatted("\n%s, %s cast (n = %d)\n%-24s %7s %7s %7s %7s %7s\n",
                         seg.c_str(), windowName(CastWindow(w)), r.n, "", "mean u", "mean v",
                         "mag", "rms u", "rms v");
        o << line;
      }
      if (r.n == 0) {
        line = formatted("%-24s %7s %7s %7s %7s %7s\n", modelName(r.model), "-",
                         "-", "-", "-", "-");
      } else {
        line = formatted("%-24s %7.2f %7.2f %7.2f %7.2f %7.2f\n",
                         modelName(r.model), r.mean_u, r.mean_v, r.mean_mag, r.rms_u, r.rms_v);
      }
      o << line;
    }
    if (w == 2) o << "\n(down and up virtual casts follow)\n";
  }
  if (R.config.joint_enabled) {
    line = formatted("\nJoint fit: %s, %d iterations, noise scale %.2f\n",
                     R.joint.termination.c_str(), R.joint.iterations, R.joint.noise_scale);
    o << line;
    o << castCorrelationText(R.cast_correlation);
    o << secondHarmonicText(R);
    if (!R.joint.segment_step.empty()) o << "The joint sinusoid's walk per segment:\n";
    for (const JointSegmentStep& g : R.joint.segment_step) {
      const char* name = R.config.segmentName(g.segment).c_str();
      if (!g.not_identifiable.empty())
        line = formatted("  %-20s %s\n", name, g.not_identifiable.c_str());
      else
        line = formatted("  %-20s q = %.3g deg per %s%s%s\n", name, g.q,
                         R.config.joint.step == WalkStep::kStation ? "station" : "sqrt(day)",
                         R.config.joint.auto_q ? " (by its evidence; sigmas marginalised over q)" : "",
                         oscillationFactorText(g).c_str());
      o << line;
    }
    if (std::isfinite(R.joint_coverage95)) {
      line = formatted("Truth inside the joint 95%% ellipse: %.1f%% of stations\n",
                       100 * R.joint_coverage95);
      o << line;
    }
    if (std::isfinite(R.hard_iron_coverage95)) {
      line = formatted("True field inside the hard-iron walk's 95%% ellipse: %.1f%% of stations\n",
                       100 * R.hard_iron_coverage95);
      o << line;
    }
    if (std::isfinite(R.recommended_coverage95)) {
      line = formatted("Truth inside the recommended model's 95%% ellipse: %.1f%% of stations\n",
                       100 * R.recommended_coverage95);
      o << line;
    }
  }
  auto fieldLines = [&](const HardIronFitResult& fit) {
    for (std::size_t g = 0; g < fit.segment.size(); ++g) {
      const auto& h = fit.segment[g];
      const char* name = R.config.segmentName(static_cast<int>(g)).c_str();
      if (!std::isfinite(h.bf_nT) || !std::isfinite(h.sbf_nT)) {  // said, not printed as numbers
        line = formatted("  %-20s n=%-4d %s\n", name, h.stations, h.note.c_str());
      } else {
        line = formatted("  %-20s n=%-4d forward %8.0f +- %5.0f nT, starboard %8.0f +- %5.0f nT\n",
                         name, h.stations, h.bf_nT, h.sbf_nT, h.br_nT, h.sbr_nT);
      }
      o << line;
    }
  };
  if (R.dual_hard_iron_done) {
    o << "\nHard-iron fit per head (one spurious field per head and segment, package coordinates,"
         " each head's own evidence):\n down head:\n";
    fieldLines(R.dual_hard_iron.head[0]);
    o << " up head:\n";
    fieldLines(R.dual_hard_iron.head[1]);
  }
  if (R.hard_iron_done) {
    o << "\nHard-iron fit (one spurious field per segment, package coordinates):\n";
    fieldLines(R.hard_iron);
    if (!R.hard_iron_walk.drift.empty()) {
      o << "Hard-iron walk, drift of the field per segment:\n";
      for (const HardIronWalkDrift& d : R.hard_iron_walk.drift) o << walkDriftLine(R, d);
    }
  }
  o << "\n" << formatModelComparison(R);
  if (!R.ab_errors.empty()) {
    o << "\nRMS error of (a, b) against the truth, deg (sqrt(mean(da^2 + db^2))):\n";
    for (const auto& e : R.ab_errors) {
      if (e.n > 0 && std::isfinite(e.rms_deg))
        line = formatted("  %-20s %-11s n=%-4d %7.2f\n", e.segment.c_str(),
                         e.estimator.c_str(), e.n, e.rms_deg);
      else  // the estimator gave no station of the segment an estimate
        line = formatted("  %-20s %-11s n=%-4d      --\n", e.segment.c_str(),
                         e.estimator.c_str(), e.n);
      o << line;
    }
  }
  return o.str();
}

}  // namespace compasscal
