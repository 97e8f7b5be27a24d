#include <cmath>
#include <cstdio>
#include <sstream>

#include "compasscal/io/atomic_file.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/report/tool_exports.h"

namespace compasscal {

namespace {

std::string num(double x, int prec = 4) {
  if (!std::isfinite(x)) return "";
  if (std::fabs(x) < 0.5 * std::pow(10.0, -prec)) x = 0.0;  // no "-0.000"
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, x);
  return b;
}

std::string jsonString(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    switch (c) {
      case '"': o += "\\\""; break;
      case '\\': o += "\\\\"; break;
      case '\n': o += "\\n"; break;
      case '\t': o += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", c);
          o += b;
        } else {
          o += c;
        }
    }
  }
  return o + "\"";
}

std::string jsonNumber(double x) {
  if (!std::isfinite(x)) return "null";
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", x);
  return b;
}

const int kModels[] = {int(FitModel::kOrig), int(FitModel::kConstant), int(FitModel::kGrid),
                       int(FitModel::kJoint), int(FitModel::kHardIron), int(FitModel::kTruth)};
const char* kModelShort[] = {"orig", "const", "grid", "joint", "hard_iron", "truth"};
constexpr int kNumModels = 6;

void writeStations(const CruiseResult& R, const std::string& path) {
  AtomicTextFile f(path);
  auto& o = f.out();
  o << "station,time,lat,lon,segment,declination_deg,H_nT,ensembles,max_depth_m,package_turns,"
       "flow_past_package_ms";
  for (int w : {0, 1, 2}) {
    o << ',' << windowName(CastWindow(w)) << "_sadcp_u_cm_s," << windowName(CastWindow(w))
      << "_sadcp_v_cm_s," << windowName(CastWindow(w)) << "_sigma_cm_s";
    for (int mi = 0; mi < kNumModels; ++mi) {
      if (kModels[mi] == int(FitModel::kTruth) && !R.has_truth) continue;
      for (const char* comp : {"du", "dv", "mag"})
        o << ',' << windowName(CastWindow(w)) << '_' << kModelShort[mi] << '_' << comp << "_cm_s";
    }
  }
  o << ",const_deg,const_scan_deg,grid_a_deg,grid_b_deg,grid_station_a_deg,grid_station_b_deg,"
       "grid_contrast_cm_s,joint_a_deg,joint_b_deg,joint_sa_deg,joint_sb_deg,joint_rho,"
       "joint_amp_deg,joint_amp_sd_deg,joint_phase_deg,joint_phase_sd_deg,joint_const_deg,"
       "joint_const_sd_deg,joint_note,hard_iron_bf_nT,hard_iron_br_nT,hard_iron_bf_sd_nT,"
       "hard_iron_br_sd_nT,hard_iron_rho";
  if (R.has_truth) o << ",truth_a_deg,truth_b_deg";
  o << ",ctd_lag_s,ctd_lag_correlation,up_minus_down_heading_deg,up_minus_down_harmonic_deg,"
       "osc_a_deg,osc_b_deg,osc_sa_deg,osc_sb_deg,osc_ensembles,skipped\n";
  for (const auto& st : R.stations) {
    const auto& red = st.reduction;
    o << st.number << ',' << (red.t_start > 0 ? isoTime(red.t_start) : "") << ','
      << num(st.skipped && red.t_start == 0 ? NAN : red.lat, 5) << ','
      << num(st.skipped && red.t_start == 0 ? NAN : red.lon, 5) << ',' << st.segment << ','
      << num(st.declination_deg, 3) << ',' << num(st.H_nT, 1) << ',' << red.ensembles_used << ',' << num(red.max_depth_m, 1)
      << ',' << num(red.package_turns, 2) << ',' << num(red.flow_past_package_ms, 4);
    for (int w : {0, 1, 2}) {
      const bool ok = !st.skipped && red.cast_ok[w];
      const VirtualCast& vc = red.cast[w];
      o << ',' << (ok ? num(vc.sadcp.real() * 100, 3) : "") << ','
        << (ok ? num(vc.sadcp.imag() * 100, 3) : "") << ','
        << (ok ? num(vc.sadcp_sigma * 100, 3) : "");
      for (int mi = 0; mi < kNumModels; ++mi) {
        if (kModels[mi] == int(FitModel::kTruth) && !R.has_truth) continue;
        const Complex d = st.misfit[kModels[mi]][w] * 100.0;
        o << ',' << num(d.real(), 3) << ',' << num(d.imag(), 3) << ','
          << num(std::isfinite(d.real()) ? std::abs(d) : NAN, 3);
      }
    }
    const bool fit = !st.skipped;
    o << ',' << (fit ? num(st.constant.c_deg, 3) : "") << ','
      << (fit ? num(st.constant_scan.c_deg, 3) : "") << ',' << (fit ? num(st.grid_a_deg, 2) : "")
      << ',' << (fit ? num(st.grid_b_deg, 2) : "") << ','
      << (fit ? num(st.grid_station_a_deg, 2) : "") << ','
      << (fit ? num(st.grid_station_b_deg, 2) : "") << ','
      << (fit ? num(st.grid_contrast_ms * 100, 3) : "");
    const bool j = st.in_joint;
    const auto& J = st.joint;
    for (double x : {J.a_deg, J.b_deg, J.sa_deg, J.sb_deg, J.rho, J.amp_deg, J.amp_sd_deg,
                     J.phase_deg, J.phase_sd_deg, st.joint_constant.a_deg,
                     st.joint_constant.sa_deg})
      o << ',' << (j ? num(x, 3) : "");
    std::string note = st.joint_note;
    for (char& ch : note)
      if (ch == ',' || ch == '\n') ch = ';';
    o << ',' << note;
    {
      // the station's field: its own (random walk) or its segment's
      const StationHardIronField g = stationHardIronField(R, st);
      o << ',' << num(g.bf_nT, 1) << ',' << num(g.br_nT, 1) << ',' << num(g.bf_sd_nT, 1) << ','
        << num(g.br_sd_nT, 1) << ',' << num(g.rho, 3);
    }
    if (R.has_truth)
      o << ',' << (st.has_truth ? num(st.truth.a_deg, 3) : "") << ','
        << (st.has_truth ? num(st.truth.b_deg, 3) : "");
    o << ',' << (st.raw_loaded ? num(st.lag_s, 3) : "") << ','
      << (st.raw_loaded ? num(st.lag_correlation, 4) : "") << ','
      << (st.has_comparison ? num(st.comparison.mean_deg, 2) : "") << ','
      << (st.has_comparison ? num(st.comparison.harmonic_amp_deg, 2) : "");
    {
      const HeadingOscillation& h = st.reduction.oscillation;
      const double det = h.info[0] * h.info[2] - h.info[1] * h.info[1];
      const bool ok = h.ok && det > 0;
      o << ',' << (ok ? num(h.a_deg, 3) : "") << ',' << (ok ? num(h.b_deg, 3) : "") << ','
        << (ok ? num(std::sqrt(h.info[2] / det), 3) : "") << ','
        << (ok ? num(std::sqrt(h.info[0] / det), 3) : "") << ',' << h.ensembles;
    }
    std::string reason = st.skip_reason;
    for (char& c : reason)
      if (c == ',' || c == '\n') c = ';';
    o << ',' << (st.skipped ? reason : "") << '\n';
  }
  f.commit();
}

/// LDEO_IX's compass comparison of dual-head casts: up minus down heading in
/// 10-degree bins of the down heading, one row per station and bin.
void writeCompassComparison(const CruiseResult& R, const std::string& path) {
  AtomicTextFile f(path);
  auto& o = f.out();
  o << "station,down_heading_deg,pairs,up_minus_down_deg\n";
  for (const auto& st : R.stations) {
    if (!st.has_comparison) continue;
    const CompassComparison& c = st.comparison;
    for (std::size_t b = 0; b < c.bin_center_deg.size(); ++b)
      o << st.number << ',' << num(c.bin_center_deg[b], 1) << ',' << c.count[b] << ','
        << num(c.up_minus_down_deg[b], 3) << '\n';
  }
  f.commit();
}

/// The corrections in the tools' conventions, and a heading -> deviation
/// table (the correction C at every 10 deg of measured heading).
void writeExports(const CruiseResult& R, const std::string& folder) {
  {
    AtomicTextFile f(folder + "/exports.csv");
    auto& o = f.out();
    o << "station,segment,model,c_deg,a_deg,b_deg,ldeo_hdg_offset_deg,ladcpproc_c,"
         "codas_angle_0_deg,codas_angle_cos_H_deg,codas_angle_sin_H_deg\n";
    for (const auto& st : R.stations) {
      if (st.skipped) continue;
      struct M { const char* name; double c, a, b; bool ok; };
      const M models[] = {{"heading_independent", st.constant.c_deg, 0, 0, true},
                          {"heading_dependent_grid", 0, st.grid_a_deg, st.grid_b_deg, true},
                          {"heading_dependent_joint", 0, st.joint.a_deg, st.joint.b_deg, st.in_joint}};
      for (const M& m : models) {
        if (!m.ok) continue;
        const ToolExports e = toolExports(m.c, m.a, m.b);
        char lp[96];
        std::snprintf(lp, sizeof lp, "\"-c %s,%s,%s\"", num(e.ladcpproc_offset_deg, 3).c_str(),
                      num(e.ladcpproc_cos_deg, 3).c_str(), num(e.ladcpproc_sin_deg, 3).c_str());
        o << st.number << ',' << st.segment << ',' << m.name << ',' << num(m.c, 3) << ','
          << num(m.a, 3) << ',' << num(m.b, 3) << ',' << num(e.ldeo_hdg_offset_deg, 3) << ','
          << lp << ',' << num(e.codas_angle_0_deg, 3) << ',' << num(e.codas_angle_cos_H_deg, 3)
          << ',' << num(e.codas_angle_sin_H_deg, 3) << '\n';
      }
    }
    f.commit();
  }
  AtomicTextFile f(folder + "/deviation_table.csv");
  auto& o = f.out();
  o << "station,segment,measured_heading_deg,joint_correction_deg,hard_iron_correction_deg\n";
  for (const auto& st : R.stations) {
    if (!st.in_joint) continue;
    const HeadingModel j = HeadingModel::sinusoid(st.joint.a_deg, st.joint.b_deg);
    HeadingModel h;
    const bool has_h = stationHardIronModel(R, st, &h);
    for (int k = 0; k < 36; ++k) {
      const double th = 10.0 * k;
      o << st.number << ',' << st.segment << ',' << th << ',' << num(j.correction(th), 3) << ','
        << (has_h ? num(h.correction(th), 3) : "") << '\n';
    }
  }
  f.commit();
}

/// Heading statistics of every head of every station.
void writeHeads(const CruiseResult& R, const std::string& path) {
  AtomicTextFile f(path);
  auto& o = f.out();
  o << "station,head,ensembles,net_turns,total_turns,heading_coverage\n";
  for (const auto& st : R.stations)
    for (const auto& h : st.heads)
      o << st.number << ',' << h.head << ',' << h.ensembles << ',' << num(h.net_turns, 2) << ','
        << num(h.total_turns, 2) << ',' << num(h.coverage, 3) << '\n';
  f.commit();
}

void writeTable1(const CruiseResult& R, const std::string& path) {
  AtomicTextFile f(path);
  auto& o = f.out();
  o << "segment,cast,model,n,mean_u,mean_v,mean_mag,rms_u,rms_v\n";
  for (const auto& r : R.table1)
    o << r.segment << ',' << windowName(r.cast) << ',' << modelName(r.model) << ',' << r.n << ','
      << num(r.mean_u, 3) << ',' << num(r.mean_v, 3) << ',' << num(r.mean_mag, 3) << ','
      << num(r.rms_u, 3) << ',' << num(r.rms_v, 3) << '\n';
  f.commit();
}

void writeSummary(const CruiseResult& R, const std::string& path) {
  const CruiseConfig& c = R.config;
  AtomicTextFile f(path);
  auto& o = f.out();
  o << "{\n";
  o << "  \"software\": " << jsonString("compasscal " COMPASSCAL_VERSION) << ",\n";
  o << "  \"cruise\": " << jsonString(c.cruise) << ",\n";
  o << "  \"config\": " << jsonString(c.file) << ",\n";
  o << "  \"inputs\": {";
  if (c.simulate) {
    o << "\"simulate\": " << jsonString(c.scenario.name) << ", \"seed\": " << c.scenario.seed;
  } else {
    o << "\"ladcp\": " << jsonString(c.ladcp_pattern) << ", \"ladcp_files\": "
      << c.ladcp_files.size() << ", \"sadcp\": " << jsonString(c.sadcp_file);
  }
  o << ", \"navigation\": " << jsonString(c.navigation) << ", \"truth\": "
    << jsonString(R.has_truth ? "yes" : "no") << "},\n";
  o << "  \"declination\": "
    << jsonString(c.declination_from_model ? "model " + c.magnetic_model
                                           : "fixed " + num(c.declination_deg, 3) + " deg")
    << ",\n";
  const ReductionSettings& r = c.reduction;
  o << "  \"settings\": {\"down_minutes\": " << jsonNumber(r.down_window_s / 60)
    << ", \"up_minutes\": " << jsonNumber(r.up_window_s / 60) << ", \"sadcp_layer_m\": ["
    << jsonNumber(r.layer_top_m) << ", " << jsonNumber(r.layer_bottom_m)
    << "], \"sadcp_sigma_floor_m_s\": " << jsonNumber(r.sadcp_sigma_floor)
    << ", \"depth_cell_m\": " << jsonNumber(r.depth_cell_m) << ", \"reference_bins\": ["
    << r.reference_bin_first << ", " << r.reference_bin_last << "], \"fit\": [";
  for (std::size_t i = 0; i < c.fit_casts.size(); ++i)
    o << (i ? ", " : "") << jsonString(windowName(c.fit_casts[i]));
  o << "], \"grid\": {\"step_deg\": " << jsonNumber(c.grid.step_deg)
    << ", \"range_deg\": " << jsonNumber(c.grid.range_deg)
    << ", \"running_mean\": " << c.grid.running_mean << "}, \"constant_scan_step_deg\": "
    << jsonNumber(c.constant.scan_step_deg) << "},\n";
  o << "  \"segments\": [";
  for (std::size_t i = 0; i < c.segments.size(); ++i)
    o << (i ? ", " : "") << "{\"name\": " << jsonString(c.segments[i].name)
      << ", \"stations\": [" << c.segments[i].first_station << ", "
      << c.segments[i].last_station << "]}";
  o << "],\n";
  o << "  \"counts\": {\"stations\": " << R.stations.size() << ", \"used\": "
    << R.stations.size() - R.skipped() << ", \"skipped\": " << R.skipped() << "},\n";
  o << "  \"skipped\": [";
  bool first = true;
  for (const auto& st : R.stations)
    if (st.skipped) {
      o << (first ? "" : ", ") << "{\"station\": " << st.number << ", \"source\": "
        << jsonString(st.source) << ", \"reason\": " << jsonString(st.skip_reason) << "}";
      first = false;
    }
  o << "],\n";
  o << "  \"ab_rms_error_deg\": [";
  for (std::size_t i = 0; i < R.ab_errors.size(); ++i)
    o << (i ? ", " : "") << "{\"segment\": " << jsonString(R.ab_errors[i].segment)
      << ", \"estimator\": " << jsonString(R.ab_errors[i].estimator) << ", \"n\": "
      << R.ab_errors[i].n << ", \"rms_deg\": " << jsonNumber(R.ab_errors[i].rms_deg) << "}";
  o << "],\n";
  auto jointJson = [&](const char* key, const JointFitResult& J, const char* model) {
    const JointFitSettings& js = c.joint;
    o << "  \"" << key << "\": {\"model\": " << jsonString(model) << ", \"loss\": "
      << jsonString(js.loss) << ", \"loss_scale_cm_s\": " << jsonNumber(js.loss_scale_cm_s)
      << ", \"q_deg\": " << jsonNumber(J.q_deg) << ", \"q_mode\": "
      << jsonString(js.auto_q ? "auto (generalized cross-validation)" : "fixed")
      << ", \"step\": " << jsonString(js.per_station ? "per station" : "per sqrt(day)")
      << ", \"zero_prior_deg\": " << jsonNumber(js.zero_prior_deg) << ", \"start\": "
      << jsonString(js.start_from_grid ? "grid" : "zero") << ", \"noise_scale\": "
      << jsonNumber(J.noise_scale) << ", \"effective_parameters\": "
      << jsonNumber(J.effective_parameters) << ", \"data_residuals\": " << J.data_residuals
      << ", \"ceres\": {\"converged\": " << (J.converged ? "true" : "false")
      << ", \"termination\": " << jsonString(J.termination) << ", \"iterations\": "
      << J.iterations << ", \"initial_cost\": " << jsonNumber(J.initial_cost)
      << ", \"final_cost\": " << jsonNumber(J.final_cost) << "}, \"q_curve\": [";
    for (std::size_t i = 0; i < J.q_curve_deg.size(); ++i)
      o << (i ? ", " : "") << "{\"q_deg\": " << jsonNumber(J.q_curve_deg[i])
        << ", \"gcv\": " << jsonNumber(J.gcv_curve[i]) << "}";
    o << "], \"covariance_method\": " << jsonString(J.covariance_method)
      << ", \"seconds\": " << jsonNumber(J.seconds) << ", \"seconds_solve\": "
      << jsonNumber(J.seconds_solve) << ", \"seconds_covariance\": "
      << jsonNumber(J.seconds_covariance) << "},\n";
  };
  o << "  \"hard_iron\": {\"done\": " << (R.hard_iron_done ? "true" : "false")
    << ", \"note\": " << jsonString(R.hard_iron_note) << ", \"converged\": "
    << (R.hard_iron.converged ? "true" : "false") << ", \"termination\": "
    << jsonString(R.hard_iron.termination) << ", \"noise_scale\": "
    << jsonNumber(R.hard_iron.noise_scale) << ", \"walk_nT_per_sqrt_day\": "
    << jsonNumber(R.hard_iron_walk.q_deg) << ", \"walk_mode\": "
    << jsonString(c.hard_iron.walk_auto ? "auto (generalized cross-validation)" : "fixed")
    << ", \"walk_curve\": [";
  for (std::size_t i = 0; i < R.hard_iron_walk.q_curve_deg.size(); ++i)
    o << (i ? ", " : "") << "{\"walk_nT\": " << jsonNumber(R.hard_iron_walk.q_curve_deg[i])
      << ", \"gcv\": " << jsonNumber(R.hard_iron_walk.gcv_curve[i]) << "}";
  // the walk's drift per segment: a steady change of the field, nT per day
  // (with model.joint.step: station the walk and its drift count per station)
  o << "], \"drift_prior_nT_per_day\": " << jsonNumber(c.hard_iron.drift_nT_per_day)
    << ", \"walk_time_step\": " << jsonString(c.joint.per_station ? "station" : "day")
    << ", \"walk_drift\": [";
  for (std::size_t i = 0; i < R.hard_iron_walk.drift.size(); ++i) {
    const JointDrift& d = R.hard_iron_walk.drift[i];
    o << (i ? ", " : "") << "{\"segment\": "
      << jsonString(c.segments.empty() ? std::string("all") : c.segments[d.segment].name)
      << ", \"bf_nT_per_day\": " << jsonNumber(d.value[0])
      << ", \"br_nT_per_day\": " << jsonNumber(d.value[1])
      << ", \"bf_sd_nT_per_day\": " << jsonNumber(d.sd[0])
      << ", \"br_sd_nT_per_day\": " << jsonNumber(d.sd[1]) << ", \"rho\": " << jsonNumber(d.rho)
      << "}";
  }
  o << "], \"segments\": [";
  for (std::size_t g = 0; g < R.hard_iron.segment.size(); ++g) {
    const auto& h = R.hard_iron.segment[g];
    o << (g ? ", " : "") << "{\"segment\": "
      << jsonString(c.segments.empty() ? std::string("all") : c.segments[g].name)
      << ", \"stations\": " << h.stations << ", \"bf_nT\": " << jsonNumber(h.bf_nT)
      << ", \"br_nT\": " << jsonNumber(h.br_nT) << ", \"bf_sd_nT\": " << jsonNumber(h.sbf_nT)
      << ", \"br_sd_nT\": " << jsonNumber(h.sbr_nT) << ", \"rho\": " << jsonNumber(h.rho)
      << ", \"note\": " << jsonString(h.note) << "}";
  }
  o << "]},\n";
  if (c.joint_enabled) {
    jointJson("joint", R.joint, "sinusoid");
    jointJson("joint_constant", R.joint_constant, "constant");
    o << "  \"joint_coverage95\": " << jsonNumber(R.joint_coverage95) << ",\n";
    o << "  \"hard_iron_coverage95\": " << jsonNumber(R.hard_iron_coverage95) << ",\n";
  }
  o << "  \"warnings\": [";
  for (std::size_t i = 0; i < R.warnings.size(); ++i)
    o << (i ? ", " : "") << jsonString(R.warnings[i]);
  o << "],\n";
  o << "  \"timings_s\": {";
  first = true;
  for (const auto& kv : R.timings_s) {
    o << (first ? "" : ", ") << jsonString(kv.first) << ": " << jsonNumber(kv.second);
    first = false;
  }
  o << "}\n}\n";
  f.commit();
}

}  // namespace

void writeRunOutputs(const CruiseResult& R, const std::string& folder) {
  makeFolders(folder);
  writeStations(R, folder + "/stations.csv");
  writeTable1(R, folder + "/table1.csv");
  writeSummary(R, folder + "/summary.json");
  bool raw = false, dual = false;
  for (const auto& st : R.stations) {
    raw |= st.raw_loaded;
    dual |= st.has_comparison;
  }
  if (raw) writeHeads(R, folder + "/heads.csv");
  if (dual) writeCompassComparison(R, folder + "/compass_comparison.csv");
  writeExports(R, folder);
  if (R.config.joint_enabled) writeCorrectedNetcdf(R, folder + "/corrected.nc");
}

std::string formatStationReport(const CruiseResult& R) {
  std::ostringstream o;
  char line[320];
  for (const auto& st : R.stations) {
    std::snprintf(line, sizeof line, "Station %d (%s)\n", st.number, st.source.c_str());
    o << line;
    if (st.skipped) {
      o << "  skipped: " << st.skip_reason << "\n\n";
      continue;
    }
    const auto& red = st.reduction;
    std::snprintf(line, sizeof line,
                  "  %s - %s, %.5f N %.5f E, max depth %.0f m, %d ensembles, declination %.2f deg\n",
                  isoTime(red.t_start).c_str(), isoTime(red.t_end).c_str(), red.lat, red.lon,
                  red.max_depth_m, red.ensembles_used, st.declination_deg);
    o << line;
    if (st.raw_loaded) {
      std::snprintf(line, sizeof line, "  LADCP-CTD lag %.2f s (t_ctd = t_ladcp + lag; correlation %.3f)\n",
                    st.lag_s, st.lag_correlation);
      o << line;
      for (const auto& h : st.heads) {
        std::snprintf(line, sizeof line,
                      "  %s head: %d ensembles, net %.1f turns, total %.1f turns, %.0f%% of 10-deg heading bins\n",
                      h.head.c_str(), h.ensembles, h.net_turns, h.total_turns, 100 * h.coverage);
        o << line;
      }
      if (st.has_comparison) {
        std::snprintf(line, sizeof line,
                      "  compass comparison: up - down heading %.1f deg, heading-dependent part +-%.1f deg\n",
                      st.comparison.mean_deg, st.comparison.harmonic_amp_deg);
        o << line;
      }
      for (const auto& w : st.warnings) o << "  warning: " << w << "\n";
    }
    std::snprintf(line, sizeof line, "  package turns %.1f, flow past the package %.2f m/s\n",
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
      std::snprintf(line, sizeof line,
                    "  %-5s  %s-%s  %7.1f %7.1f +- %4.1f (%d)   %7.1f %7.1f   %7.1f %7.1f %7.1f %7.1f\n",
                    windowName(CastWindow(w)), isoTime(vc.t_start).substr(11, 8).c_str(),
                    isoTime(vc.t_end).substr(11, 8).c_str(), 100 * vc.sadcp.real(),
                    100 * vc.sadcp.imag(), 100 * vc.sadcp_sigma, vc.sadcp_profiles, 100 * L.real(),
                    100 * L.imag(), mag(FitModel::kOrig), mag(FitModel::kConstant),
                    mag(FitModel::kGrid), st.in_joint ? mag(FitModel::kJoint) : NAN);
      o << line;
    }
    std::snprintf(line, sizeof line,
                  "  constant offset: %.2f deg (scan %.1f), joint %.2f +- %.2f deg\n",
                  st.constant.c_deg, st.constant_scan.c_deg, st.joint_constant.a_deg,
                  st.joint_constant.sa_deg);
    o << line;
    std::snprintf(line, sizeof line,
                  "  sinusoid: grid a = %.0f, b = %.0f deg; joint a = %.2f +- %.2f, b = %.2f +- %.2f deg "
                  "(rho %.2f), amplitude %.2f +- %.2f deg, phase %.1f +- %.1f deg\n\n",
                  st.grid_a_deg, st.grid_b_deg, st.joint.a_deg, st.joint.sa_deg, st.joint.b_deg,
                  st.joint.sb_deg, st.joint.rho, st.joint.amp_deg, st.joint.amp_sd_deg,
                  st.joint.phase_deg, st.joint.phase_sd_deg);
    o << line;
  }
  return o.str();
}

std::string formatTable1(const CruiseResult& R) {
  std::ostringstream o;
  char line[256];
  o << "VELOCITY ERROR (LADCP - SADCP), cm/s\n";
  for (int w : {2, 0, 1}) {
    std::string seg;
    for (const auto& r : R.table1) {
      if (int(r.cast) != w) continue;
      if (r.segment != seg) {
        seg = r.segment;
        std::snprintf(line, sizeof line, "\n%s, %s cast (n = %d)\n%-24s %7s %7s %7s %7s %7s\n",
                      seg.c_str(), windowName(CastWindow(w)), r.n, "", "mean u", "mean v",
                      "mag", "rms u", "rms v");
        o << line;
      }
      if (r.n == 0) {
        std::snprintf(line, sizeof line, "%-24s %7s %7s %7s %7s %7s\n", modelName(r.model), "-",
                      "-", "-", "-", "-");
      } else {
        std::snprintf(line, sizeof line, "%-24s %7.2f %7.2f %7.2f %7.2f %7.2f\n",
                      modelName(r.model), r.mean_u, r.mean_v, r.mean_mag, r.rms_u, r.rms_v);
      }
      o << line;
    }
    if (w == 2) o << "\n(down and up virtual casts follow)\n";
  }
  if (R.config.joint_enabled) {
    std::snprintf(line, sizeof line,
                  "\nJoint fit: %s, %d iterations, q = %.3g deg, noise scale %.2f\n",
                  R.joint.termination.c_str(), R.joint.iterations, R.joint.q_deg,
                  R.joint.noise_scale);
    o << line;
    if (std::isfinite(R.joint_coverage95)) {
      std::snprintf(line, sizeof line, "Truth inside the joint 95%% ellipse: %.1f%% of stations\n",
                    100 * R.joint_coverage95);
      o << line;
    }
    if (std::isfinite(R.hard_iron_coverage95)) {
      std::snprintf(line, sizeof line,
                    "True field inside the hard-iron walk's 95%% ellipse: %.1f%% of stations\n",
                    100 * R.hard_iron_coverage95);
      o << line;
    }
  }
  if (R.hard_iron_done) {
    o << "\nHard-iron fit (one spurious field per segment, package coordinates):\n";
    for (std::size_t g = 0; g < R.hard_iron.segment.size(); ++g) {
      const auto& h = R.hard_iron.segment[g];
      std::snprintf(line, sizeof line,
                    "  %-20s n=%-4d forward %8.0f +- %5.0f nT, starboard %8.0f +- %5.0f nT\n",
                    R.config.segments.empty() ? "all" : R.config.segments[g].name.c_str(),
                    h.stations, h.bf_nT, h.sbf_nT, h.br_nT, h.sbr_nT);
      o << line;
    }
    if (!R.hard_iron_walk.drift.empty()) {
      o << "Hard-iron walk, drift of the field per segment:\n";
      for (const JointDrift& d : R.hard_iron_walk.drift) {
        std::snprintf(line, sizeof line,
                      "  %-20s forward %8.0f +- %5.0f nT/day, starboard %8.0f +- %5.0f nT/day\n",
                      R.config.segments.empty() ? "all" : R.config.segments[d.segment].name.c_str(),
                      d.value[0], d.sd[0], d.value[1], d.sd[1]);
        o << line;
      }
    }
  }
  if (!R.ab_errors.empty()) {
    o << "\nRMS error of (a, b) against the truth, deg (sqrt(mean(da^2 + db^2))):\n";
    for (const auto& e : R.ab_errors) {
      std::snprintf(line, sizeof line, "  %-20s %-9s n=%-4d %7.2f\n", e.segment.c_str(),
                    e.estimator.c_str(), e.n, e.rms_deg);
      o << line;
    }
  }
  return o.str();
}

}  // namespace compasscal
