// compasscal: report.html and the report of a cruise from its output folder
// (see cruise_report.h).
#include "compasscal/report/cruise_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "compasscal/io/atomic_file.h"
#include "compasscal/report/compass_comparison_curve.h"
#include "compasscal/report/stations_netcdf.h"

namespace compasscal {

namespace {

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

const char* kStyle =
    "body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;max-width:1250px;margin:1.5em auto;"
    "padding:0 1em;color:#111;line-height:1.4}"
    "h1{font-size:1.6em;margin-bottom:0.2em}h2{font-size:1.25em;margin-top:1.8em;"
    "border-bottom:1px solid #ccc}"
    "table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0}"
    "th,td{border:1px solid #ccc;padding:2px 6px;text-align:right}"
    "th{background:#eef2f7}td.t,th.t{text-align:left}"
    "tr.best td{background:#e6f4ea;font-weight:bold}"
    "figure{margin:1.2em 0}figure img{width:100%;max-width:1200px;border:1px solid #ddd}"
    "figcaption{font-size:0.9em;color:#333}"
    ".scroll{overflow-x:auto}.warn{color:#8a4b00}.small{font-size:0.85em;color:#444}"
    "nav a{margin-right:1em}";

/// Table 1 rows of one cast, grouped by segment; the best heading-dependent
/// row (lowest RMS) of each segment highlighted.
void table1Html(std::ostream& o, const CsvTable& t, const std::string& cast) {
  o << "<table><tr><th class=t>segment</th><th class=t>model</th><th>n</th><th>mean u</th>"
       "<th>mean v</th><th>mean |d|</th><th>rms u</th><th>rms v</th></tr>\n";
  std::map<std::string, std::size_t> best;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    if (t.text(i, "cast") != cast) continue;
    const std::string& m = t.text(i, "model");
    if (m == "orig" || m == "truth") continue;
    const double r = std::hypot(t.number(i, "rms_u"), t.number(i, "rms_v"));
    const std::string& g = t.text(i, "segment");
    if (!std::isfinite(r)) continue;
    auto it = best.find(g);
    if (it == best.end() ||
        r < std::hypot(t.number(it->second, "rms_u"), t.number(it->second, "rms_v")))
      best[g] = i;
  }
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    if (t.text(i, "cast") != cast) continue;
    const bool b = best.count(t.text(i, "segment")) && best[t.text(i, "segment")] == i;
    o << "<tr" << (b ? " class=best" : "") << "><td class=t>" << esc(t.text(i, "segment"))
      << "</td><td class=t>" << esc(t.text(i, "model")) << "</td>";
    for (const char* c : {"n", "mean_u", "mean_v", "mean_mag", "rms_u", "rms_v"})
      o << "<td>" << esc(t.text(i, c)) << "</td>";
    o << "</tr>\n";
  }
  o << "</table>\n";
}

/// The per-station table: the columns a reader looks at first.
void stationsHtml(std::ostream& o, const RunOutputFolder& run, CorrectionModel rec) {
  const CsvTable& t = run.stations;
  // the recommended model's own misfit column where the run wrote one
  const std::string rec_key = t.has("mean_recommended_mag_cm_s") ? "recommended"
                              : rec == CorrectionModel::kConstant ? "const"
                              : rec == CorrectionModel::kGrid     ? "grid"
                              : rec == CorrectionModel::kJoint    ? "joint"
                                                                  : "hard_iron";
  struct Col { std::string name, head; };
  std::vector<Col> cols = {{"station", "station"},
                           {"time", "cast start (UTC)"},
                           {"lat", "lat"},
                           {"lon", "lon"},
                           {"segment", "segment"},
                           {"H_nT", "H (nT)"},
                           {"ensembles", "ens."},
                           {"package_turns", "net turns"},
                           {"mean_orig_mag_cm_s", "|Δ| orig (cm/s)"},
                           {"mean_" + rec_key + "_mag_cm_s", "|Δ| " + rec_key + " (cm/s)"},
                           {"best_model", "recommended"},
                           {"const_deg", "c (deg)"},
                           {"joint_a_deg", "a joint (deg)"},
                           {"joint_sa_deg", "σa"},
                           {"joint_b_deg", "b joint (deg)"},
                           {"joint_sb_deg", "σb"},
                           {"hard_iron_bf_nT", "b_f (nT)"},
                           {"hard_iron_br_nT", "b_r (nT)"},
                           {"truth_a_deg", "a truth"},
                           {"truth_b_deg", "b truth"},
                           {"skipped", "skipped: reason"}};
  o << "<div class=scroll><table><tr>";
  for (const Col& c : cols)
    if (t.has(c.name)) o << "<th" << (c.name == "skipped" || c.name == "segment" || c.name == "best_model" ? " class=t" : "")
                         << ">" << esc(c.head) << "</th>";
  o << "</tr>\n";
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    o << "<tr>";
    for (const Col& c : cols) {
      if (!t.has(c.name)) continue;
      const bool text = c.name == "skipped" || c.name == "segment" || c.name == "best_model";
      o << "<td" << (text ? " class=t" : "") << ">" << esc(t.text(i, c.name)) << "</td>";
    }
    o << "</tr>\n";
  }
  o << "</table></div>\n";
}

std::string recommendationText(const RunOutputFolder& run, CorrectionModel rec) {
  if (run.stations.has("best_model") && run.summary.model_choice.empty())
    return "the model choice's default where it could not cross-validate (below): the "
           "<code>best_model</code> column of stations.csv";
  if (run.stations.has("best_model"))
    return "per compass segment the simplest model whose cross-validated misfit is within one "
           "standard error of the lowest, among the models with at least two stations per "
           "parameter there (the "
           "<code>best_model</code> column of stations.csv; a station that model cannot serve "
           "gets the joint sinusoid); named here is the model of most stations";
  switch (rec) {
    case CorrectionModel::kHardIron:
      return "the hard-iron (physical) fit, which ran: one spurious field per station against "
             "Earth's horizontal field, exact asin model";
    case CorrectionModel::kJoint:
      return "the joint sinusoid fit (the hard-iron fit did not run)";
    default:
      return "the grid search (neither the joint nor the hard-iron fit ran)";
  }
}

std::string number(double x, const char* f = "%.1f") {
  if (!std::isfinite(x)) return "";
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

/// The model choice per segment (summary.json model_choice), and what was
/// A model-choice row's note: the model's own, and, for the rule's choice
/// that was set aside (not converged, not identifiable), that it was and
/// that the rule chose among the others.
std::string setAsideNote(const RunSummary::SegmentChoice& g, const RunSummary::ModelScore& m) {
  if (g.set_aside_model.empty() || m.model != g.set_aside_model) return m.note;
  const std::string why = "the rule's choice, " + g.set_aside + ": set aside, the rule chose among the others";
  return m.note.empty() ? why : m.note + "; " + why;
}

/// not computed.
void modelChoiceHtml(std::ostream& o, const RunSummary& s, bool has_figure) {
  if (s.model_choice.empty()) {
    o << "<p>No cross-validated model choice in this run"
      << (s.model_choice_note.empty() ? "" : ": " + esc(s.model_choice_note)) << ".</p>\n";
  } else {
    o << "<p>" << s.model_choice_folds
      << "-fold cross-validation over the stations of each segment: the summed held-out "
         "Huber misfit of "
      << (s.model_choice_scored_on == "oscillation"
              ? "the heading-oscillation evidence, no station having SADCP,"
              : "the virtual casts")
      << " (σ² units; lower is better), its excess over the "
         "segment's best with the standard error of that difference over the stations.</p>\n"
         "<table><tr><th class=t>segment</th><th class=t>model</th><th>cv score</th>"
         "<th>− best</th><th>± s.e.</th><th>stations</th><th class=t>note</th></tr>\n";
    for (const auto& g : s.model_choice)
      for (const auto& m : g.scores)
        o << "<tr" << (m.model == g.recommended ? " class=best" : "") << "><td class=t>"
          << esc(g.segment) << "</td><td class=t>" << esc(m.model)
          << (m.model == g.recommended ? " (recommended)"
              : m.delta == 0 ? " (lowest)" : "")
          << "</td><td>" << number(m.cv)
          << "</td><td>" << number(m.delta) << "</td><td>" << number(m.delta_se) << "</td><td>"
          << m.stations << "</td><td class=t>" << esc(setAsideNote(g, m)) << "</td></tr>\n";
    o << "</table>\n";
    if (!s.model_choice_note.empty())
      o << "<p class=small>Note: " << esc(s.model_choice_note) << "</p>\n";
  }
  bool evidence = false;
  for (const auto& e : s.step_evidence) evidence |= stepIdentified(e);
  if (!evidence)
    o << "<p>No random-walk step was chosen by its evidence in this run (the steps were fixed "
         "in the config, no walk was fitted, or no segment has two stations for a walk to "
         "step between).</p>\n";
  if (!has_figure)
    o << "<p>Neither was computed, so there is no model-choice figure.</p>\n";
  else
    o << "<p>See the figure <a href=\"#fig-model_choice\">model choice</a>.</p>\n";
}

/// Per segment, which harmonics its heading-oscillation evidence took and
/// the pooled second harmonic behind the choice (docs/design.md §3).
std::string secondHarmonicText(const RunSummary& s) {
  std::string out;
  char buf[480];
  for (const RunSummary::SecondHarmonic& g : s.second_harmonic) {
    if (!out.empty()) out += "; ";
    const std::string name = g.segment + (g.head.empty() ? "" : " (" + g.head + " head)");
    if (g.stations == 0) {
      out += name + ": no station's evidence";
      continue;
    }
    std::snprintf(buf, sizeof buf,
                  "%s: %s; pooled a2, b2 = %.2f ± %.2f, %.2f ± %.2f deg (χ² %.1f, %d station%s)",
                  name.c_str(), g.regressed ? "second harmonic regressed" : "first harmonic only",
                  g.a2_deg, g.a2_sd_deg, g.b2_deg, g.b2_sd_deg, g.chi2, g.stations,
                  g.stations == 1 ? "" : "s");
    out += buf;
  }
  return out;
}

/// The dual-head fit's mounting azimuth per segment, "all: -94.99 ± 0.22°".
std::string mountingText(const RunSummary& s) {
  std::string out;
  for (const RunSummary::Mounting& m : s.mounting)
    out += (out.empty() ? "" : "; ") + m.segment + ": " +
           (m.fitted ? number(m.deg, "%.2f") + " ± " + number(m.sd_deg, "%.2f") + "°"
                     : std::string("not fitted (no compass comparison)"));
  return out;
}

/// What the report's other up − down headings are beside the fitted
/// mounting azimuth: the comparison figure's curve constant per segment and
/// each station's mean (stations.csv up_minus_down_heading_deg).
void mountingHtml(std::ostream& o, const RunOutputFolder& run) {
  std::string curves, stations;
  for (const ComparisonCurve& c : compassComparisonCurves(run.comparison, run.stations))
    curves += (curves.empty() ? "" : ", ") + c.segment + " " + number(c.constant_deg) + "°";
  const bool has_column = run.stations.has("up_minus_down_heading_deg");
  for (std::size_t i = 0; has_column && i < run.stations.rows.size(); ++i) {
    const double d = run.stations.number(i, "up_minus_down_heading_deg");
    if (std::isfinite(d) && stations.size() < 200)
      stations += (stations.empty() ? "" : ", ") + run.stations.text(i, "station") + ": " +
                  number(d, "%.2f") + "°";
  }
  o << "<p class=small>The <b>mounting azimuth</b> above is the dual-head fit's (summary.json "
       "<code>dual_head.mounting_deg</code>, stations.csv <code>mounting_deg</code>): the up − "
       "down heading with each head's own compass model taken out, fitted with the SADCP and "
       "each head's sinusoid (docs/design.md §14). Two other up − down headings appear: the "
       "compass-comparison figure's constant ("
    << esc(curves.empty() ? "no comparison bins" : curves)
    << ") is the constant term of a descriptive least-squares curve through the measured 10° "
       "bins (weighted by their pairs, with the harmonics their headings support), no compass "
       "model in it; stations.csv's <code>up_minus_down_heading_deg</code> and the run's "
       "printed \"compass comparison\" ("
    << esc(stations.empty() ? "none" : stations)
    << ") are each station's circular mean of the measured up − down heading over its "
       "ensemble pairs, before any model, in which the heads' heading-dependent errors cancel "
       "only where the cast sampled the headings evenly.</p>\n";
}

/// The recommended model per compass segment, "TCM2: hard_iron; KVH:
/// sinusoid" (summary.json model_choice), or the run's one model when every
/// segment has the same or the run made no model choice.
std::string recommendedBySegment(const RunSummary& s, CorrectionModel overall) {
  std::set<std::string> models;
  std::string out;
  for (const auto& g : s.model_choice) {
    if (g.recommended.empty()) continue;
    models.insert(g.recommended);
    out += (out.empty() ? "" : "; ") + g.segment + ": " + g.recommended;
  }
  return models.size() > 1 ? out : correctionModelName(overall);
}

/// The most skipped stations and run warnings listed in the page (a
/// pattern over a range with gaps can skip tens of thousands of stations).
constexpr std::size_t kMaxListed = 200;

/// "... and N more" under a list cut at kMaxListed, with where all are.
void moreNotListed(std::ostream& o, std::size_t total, const char* what, const char* where) {
  if (total <= kMaxListed) return;
  o << "<p class=warn>The first " << kMaxListed << " of " << total << " " << what
    << " are listed here; every one is in " << where << ".</p>\n";
}

/// The skipped stations (with their reasons) and the warnings, the run's
/// and each station's; long lists cut at kMaxListed with the count.
void warningsHtml(std::ostream& o, const RunSummary& s) {
  o << "<h2 id=warnings>Warnings and skipped stations</h2>\n";
  if (s.skipped_stations.empty()) o << "<p>No station was skipped.</p>\n";
  else {
    o << "<table><tr><th>station</th><th class=t>source</th><th class=t>reason</th></tr>\n";
    const std::size_t n = std::min(s.skipped_stations.size(), kMaxListed);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& k = s.skipped_stations[i];
      o << "<tr><td>" << k.station << "</td><td class=t>" << esc(k.source) << "</td><td class=t>"
        << esc(k.reason) << "</td></tr>\n";
    }
    o << "</table>\n";
    moreNotListed(o, s.skipped_stations.size(), "skipped stations",
                  "the stations table above and summary.json (<code>skipped</code>)");
  }
  if (s.warnings.empty() && s.station_warnings.empty()) o << "<p>No warnings.</p>\n";
  if (!s.warnings.empty()) {
    o << "<p>The run:</p><ul class=warn>\n";
    for (std::size_t i = 0; i < std::min(s.warnings.size(), kMaxListed); ++i)
      o << "<li>" << esc(s.warnings[i]) << "</li>\n";
    o << "</ul>\n";
    moreNotListed(o, s.warnings.size(), "warnings of the run", "summary.json (<code>warnings</code>)");
  }
  if (!s.station_warnings.empty()) {
    o << "<table><tr><th>station</th><th class=t>warning</th></tr>\n";
    for (const auto& w : s.station_warnings)
      o << "<tr><td>" << w.station << "</td><td class=\"t warn\">" << esc(w.text) << "</td></tr>\n";
    o << "</table>\n";
  }
}

}  // namespace

void writeReportHtml(const RunOutputFolder& run, const std::vector<FigureFile>& figures,
                     const std::string& path) {
  const RunSummary& s = run.summary;
  const CorrectionModel rec = recommendedModel(run);
  AtomicTextFile f(path);
  auto& o = f.out();
  o << "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8>\n<title>compasscal: "
    << esc(s.cruise) << "</title>\n<style>" << kStyle << "</style></head><body>\n";
  o << "<h1>Compass calibration of cruise " << esc(s.cruise) << "</h1>\n";
  o << "<p class=small>" << esc(s.software) << "; config <code>" << esc(s.config)
    << "</code>; LADCP − SADCP after Hummon &amp; Firing (2000).</p>\n";
  o << "<nav><a href=\"#summary\">summary</a><a href=\"#table1\">Table 1</a><a href=\"#model\">"
       "model</a><a href=\"#figures\">figures</a><a href=\"#stations\">stations</a><a "
       "href=\"#warnings\">warnings</a><a href=\"#settings\">settings</a></nav>\n";
  o << "<h2 id=summary>Summary</h2>\n<table>";
  auto row = [&](const std::string& k, const std::string& v) {
    o << "<tr><th class=t>" << esc(k) << "</th><td class=t>" << esc(v) << "</td></tr>\n";
  };
  row("cruise", s.cruise);
  row("stations", std::to_string(s.stations) + " (" + std::to_string(s.used) + " used, " +
                      std::to_string(s.skipped) + " skipped)");
  {
    std::set<std::string> segs;
    std::string order;
    for (std::size_t i = 0; i < run.stations.rows.size(); ++i) {
      const std::string& g = run.stations.text(i, "segment");
      if (!g.empty() && segs.insert(g).second) order += (order.empty() ? "" : ", ") + g;
    }
    row("compass segments", order);
  }
  row("declination", s.declination);
  // stations with a correction under their recommended model
  int served = 0, used = 0;
  for (std::size_t i = 0; i < run.stations.rows.size(); ++i) {
    if (!run.stations.text(i, "skipped").empty()) continue;
    ++used;
    HeadingModel h;
    served += stationCorrection(run.stations, i, stationRecommendedModel(run, i, rec), &h);
  }
  row("recommended model", recommendedBySegment(s, rec) +
                               (served == 0 ? " (no station has a correction under it)" : ""));
  if (!s.second_harmonic.empty()) row("heading-oscillation evidence", secondHarmonicText(s));
  if (!s.mounting.empty()) row("mounting azimuth (up − down heading)", mountingText(s));
  row("outputs", "stations.csv, stations.nc, table1.csv, summary.json, exports.csv, "
                 "deviation_table.csv, ldeo_deviation_table.m, corrected.nc, figures/");
  o << "</table>\n";
  if (!s.mounting.empty()) mountingHtml(o, run);

  o << "<h2 id=table1>Table 1: LADCP − SADCP (cm/s)</h2>\n";
  bool any_sadcp = false;  // (without SADCP: one sentence, not 63 rows of n = 0)
  for (std::size_t i = 0; i < run.table1.rows.size(); ++i)
    any_sadcp = any_sadcp || run.table1.number(i, "n") > 0;
  if (!any_sadcp) {
    o << "<p>No station has SADCP, so there is no Table 1 (table1.csv has its rows with n = 0): "
         "the calibration rests on the LADCP-only evidence, the heading oscillation of spinning "
         "casts (and for a dual-head LADCP the compass comparison), with the random-walk prior "
         "between stations.</p>\n";
  } else {
    o << "<p>Per compass segment and model; the heading-dependent or -independent model with "
         "the lowest RMS is highlighted: the best fit to these same data, in-sample, which "
         "favours the models with the most freedom. "
         "Which model to use is the model choice's, below, by cross-validation; its row is "
         "<code>recommended</code>.</p>\n";
    for (const char* cast : {"mean", "down", "up"}) {
      o << "<h3>" << cast << " cast</h3>\n";
      table1Html(o, run.table1, cast);
    }
  }

  o << "<h2 id=model>Model choice</h2>\n<p>Recommended: <b>" << correctionModelName(rec)
    << "</b> — " << recommendationText(run, rec);
  if (served == 0)
    o << ".  <b class=warn>No station has a correction under it</b> (the fit was not "
         "identifiable here: see <code>joint_note</code> in stations.csv and the warnings); "
         "<code>apply</code> copies the files unchanged";
  else if (served < used)
    o << ".  " << served << " of the " << used << " used stations have a correction under "
      << "it; <code>apply</code> copies the others unchanged";
  o << ".</p>\n<p><code>compasscal apply CRUISE.yaml --from " << esc(run.folder)
    << " --out DIR</code> writes PD0 files corrected with it; <code>--model NAME</code> "
       "applies another:</p>\n<ul class=small>\n";
  for (CorrectionModel m : correctionModels()) {
    const std::string aliases = correctionModelAliases(m);
    o << "<li><code>" << correctionModelName(m) << "</code>"
      << (aliases.empty() ? "" : " (" + esc(aliases) + ")") << ": "
      << esc(correctionModelDescription(m)) << "</li>\n";
  }
  o << "</ul>\n";
  {
    bool has_figure = false;
    for (const FigureFile& g : figures) has_figure |= g.name == "model_choice";
    modelChoiceHtml(o, s, has_figure);
  }

  o << "<h2 id=figures>Figures</h2>\n";
  for (const FigureFile& g : figures) {
    o << "<figure id=\"fig-" << esc(g.name) << "\"><img src=\"" << esc(g.png) << "\" width="
      << g.width_px << " height=" << g.height_px << " alt=\"" << esc(g.title) << "\">\n"
      << "<figcaption><b>" << esc(g.title) << ".</b> " << esc(g.caption);
    if (!g.svg.empty()) o << " <a href=\"" << esc(g.svg) << "\">SVG</a>";
    o << "</figcaption></figure>\n";
  }

  o << "<h2 id=stations>Stations</h2>\n<p>Every column is in stations.csv (and stations.nc); "
       "|Δ| is the mean cast's LADCP − SADCP magnitude.</p>\n";
  stationsHtml(o, run, rec);

  warningsHtml(o, s);

  o << "<h2 id=settings>Settings</h2>\n<div class=scroll><table>\n";
  for (const auto& kv : s.settings) row(kv.first, kv.second);
  o << "</table></div>\n</body></html>\n";
  f.commit();
}

CruiseReportFiles writeCruiseReport(const std::string& folder,
                                    const std::vector<ColumnAttributes>& station_columns,
                                    const FigureOptions& options) {
  const RunOutputFolder run = readRunOutputFolder(folder);
  CruiseReportFiles files;
  files.figures = writeFiguresAlongside(run, options, [&] {
    writeStationsNetcdf(run.stations, station_columns, run.summary.cruise,
                       folder + "/" + files.stations_netcdf);
  });
  writeReportHtml(run, files.figures, folder + "/" + files.html);
  return files;
}

}  // namespace compasscal
