#include "compasscal/app/station_columns.h"

#include <cmath>
#include <functional>
#include <string>

namespace compasscal {

namespace {

using Getter = std::function<double(const StationResult&)>;

StationColumn real(std::string name, std::string units, std::string long_name, int decimals,
                   Getter get) {
  return realColumn<StationResult>(std::move(name), std::move(units), std::move(long_name),
                                   decimals, std::move(get));
}

StationColumn integer(std::string name, std::string long_name, Getter get) {
  return integerColumn<StationResult>(std::move(name), std::move(long_name), std::move(get));
}

StationColumn text(std::string name, std::string long_name,
                   std::function<std::string(const StationResult&)> get) {
  return textColumn<StationResult>(std::move(name), std::move(long_name), std::move(get));
}

/// value where the station was fitted (not skipped), else NaN
Getter ifFitted(std::function<double(const StationResult&)> get) {
  return [get](const StationResult& s) { return s.skipped ? NAN : get(s); };
}

/// value where the station entered the joint fit, else NaN
Getter ifJoint(std::function<double(const StationResult&)> get) {
  return [get](const StationResult& s) { return s.in_joint ? get(s) : NAN; };
}

void addPositionColumns(std::vector<StationColumn>* t) {
  t->push_back(integer("station", "station number", [](const StationResult& s) { return s.number; }));
  StationColumn time = real("time", "seconds since 1970-01-01 00:00:00 UTC", "cast start (UTC)", 0,
                            [](const StationResult& s) { return s.reduction.t_start; });
  time.kind = ColumnKind::kTime;
  t->push_back(time);
  // a station skipped before its reduction has no position
  auto unplaced = [](const StationResult& s) { return s.skipped && s.reduction.t_start == 0; };
  t->push_back(real("lat", "degrees_north", "ship latitude at the cast start", 5,
                    [unplaced](const StationResult& s) { return unplaced(s) ? NAN : s.reduction.lat; }));
  t->push_back(real("lon", "degrees_east", "ship longitude at the cast start", 5,
                    [unplaced](const StationResult& s) { return unplaced(s) ? NAN : s.reduction.lon; }));
  t->push_back(text("segment", "compass segment", [](const StationResult& s) { return s.segment; }));
  t->push_back(real("declination_deg", "degree", "magnetic declination applied (east positive)", 3,
                    [](const StationResult& s) { return s.declination_deg; }));
  t->push_back(real("H_nT", "nT", "horizontal intensity of the Earth's field at the cast start", 1,
                    [](const StationResult& s) { return s.H_nT; }));
  t->push_back(integer("ensembles", "ensembles used by the reduction",
                       [](const StationResult& s) { return s.reduction.ensembles_used; }));
  t->push_back(real("max_depth_m", "m", "deepest package depth", 1,
                    [](const StationResult& s) { return s.reduction.max_depth_m; }));
  t->push_back(real("package_turns", "1", "net turns of the measured heading over the planned (in-water) ensembles", 2,
                    [](const StationResult& s) { return s.reduction.package_turns; }));
  t->push_back(real("flow_past_package_ms", "m s-1", "mean speed of the flow past the package", 4,
                    [](const StationResult& s) { return s.reduction.flow_past_package_ms; }));
  t->push_back(real("package_offset_down_m", "m",
                    "package's offset from the ship at the end of the down window (LADCP, at the "
                    "recommended correction)", 1, [](const StationResult& s) {
                      return s.has_package_offset ? std::abs(s.package_offset.down_end_m) : NAN;
                    }));
  t->push_back(real("package_offset_up_m", "m",
                    "package's offset from the ship at the start of the up window (LADCP, at the "
                    "recommended correction)", 1, [](const StationResult& s) {
                      return s.has_package_offset ? std::abs(s.package_offset.up_start_m) : NAN;
                    }));
}

/// The models whose misfits stations.csv carries, with their short names.
struct MisfitModel {
  FitModel model;
  const char* short_name;
};
const MisfitModel kMisfitModels[] = {{FitModel::kOrig, "orig"},      {FitModel::kConstant, "const"},
                                     {FitModel::kGrid, "grid"},      {FitModel::kJoint, "joint"},
                                     {FitModel::kHardIron, "hard_iron"}, {FitModel::kRecommended, "recommended"},
                                     {FitModel::kTruth, "truth"}};

void addVirtualCastColumns(const CruiseResult& R, std::vector<StationColumn>* t) {
  for (int w : {0, 1, 2}) {
    const std::string win = windowName(CastWindow(w));
    auto usable = [w](const StationResult& s) { return !s.skipped && s.reduction.cast_ok[w]; };
    auto sadcp = [w, usable](std::function<double(const VirtualCast&)> get) -> Getter {
      return [w, usable, get](const StationResult& s) {
        return usable(s) ? get(s.reduction.cast[w]) : NAN;
      };
    };
    t->push_back(real(win + "_sadcp_u_cm_s", "cm s-1", "SADCP eastward velocity, " + win + " cast", 3,
                      sadcp([](const VirtualCast& v) { return 100 * v.sadcp.real(); })));
    t->push_back(real(win + "_sadcp_v_cm_s", "cm s-1", "SADCP northward velocity, " + win + " cast", 3,
                      sadcp([](const VirtualCast& v) { return 100 * v.sadcp.imag(); })));
    t->push_back(real(win + "_sigma_cm_s", "cm s-1", "SADCP velocity uncertainty, " + win + " cast", 3,
                      sadcp([](const VirtualCast& v) { return 100 * v.sadcp_sigma; })));
    for (const MisfitModel& m : kMisfitModels) {
      if (m.model == FitModel::kTruth && !R.has_truth) continue;
      const int mi = static_cast<int>(m.model);
      const std::string pre = win + "_" + m.short_name + "_";
      const std::string what = std::string("LADCP - SADCP, ") + modelName(m.model) + ", " + win + " cast";
      t->push_back(real(pre + "du_cm_s", "cm s-1", "eastward " + what, 3,
                        [mi, w](const StationResult& s) { return 100 * s.misfit[mi][w].real(); }));
      t->push_back(real(pre + "dv_cm_s", "cm s-1", "northward " + what, 3,
                        [mi, w](const StationResult& s) { return 100 * s.misfit[mi][w].imag(); }));
      t->push_back(real(pre + "mag_cm_s", "cm s-1", "magnitude of " + what, 3,
                        [mi, w](const StationResult& s) {
                          const Complex d = s.misfit[mi][w] * 100.0;
                          return std::isfinite(d.real()) ? std::abs(d) : NAN;
                        }));
    }
  }
}

void addStationFitColumns(std::vector<StationColumn>* t) {
  t->push_back(real("const_deg", "degree", "heading-independent offset, least squares", 3,
                    ifFitted([](const StationResult& s) { return s.constant.c_deg; })));
  t->push_back(real("const_sd_deg", "degree",
                    "sigma of const_deg at the station's own residual level", 3,
                    ifFitted([](const StationResult& s) { return s.constant.sd_deg; })));
  t->push_back(real("const_scan_deg", "degree", "heading-independent offset, scan", 3,
                    ifFitted([](const StationResult& s) { return s.constant_scan.c_deg; })));
  t->push_back(real("grid_a_deg", "degree", "grid search cosine coefficient a (running mean)", 2,
                    ifFitted([](const StationResult& s) { return s.grid_a_deg; })));
  t->push_back(real("grid_b_deg", "degree", "grid search sine coefficient b (running mean)", 2,
                    ifFitted([](const StationResult& s) { return s.grid_b_deg; })));
  t->push_back(real("grid_station_a_deg", "degree", "grid search a of the station's own grid", 2,
                    ifFitted([](const StationResult& s) { return s.grid_station_a_deg; })));
  t->push_back(real("grid_station_b_deg", "degree", "grid search b of the station's own grid", 2,
                    ifFitted([](const StationResult& s) { return s.grid_station_b_deg; })));
  t->push_back(real("grid_contrast_cm_s", "cm s-1", "contrast of the station's error grid", 3,
                    ifFitted([](const StationResult& s) { return 100 * s.grid_contrast_ms; })));
}

void addJointColumns(std::vector<StationColumn>* t) {
  struct J {
    const char* name;
    const char* units;
    const char* long_name;
    double (*get)(const StationResult&);
  };
  const J joint[] = {
      {"joint_a_deg", "degree", "joint fit cosine coefficient a", [](const StationResult& s) { return s.joint.a_deg; }},
      {"joint_b_deg", "degree", "joint fit sine coefficient b", [](const StationResult& s) { return s.joint.b_deg; }},
      {"joint_sa_deg", "degree", "standard deviation of joint a", [](const StationResult& s) { return s.joint.sa_deg; }},
      {"joint_sb_deg", "degree", "standard deviation of joint b", [](const StationResult& s) { return s.joint.sb_deg; }},
      {"joint_rho", "1", "correlation of joint a and b", [](const StationResult& s) { return s.joint.rho; }},
      {"joint_amp_deg", "degree", "joint fit amplitude sqrt(a^2 + b^2)", [](const StationResult& s) { return s.joint.amp_deg; }},
      {"joint_amp_sd_deg", "degree", "standard deviation of the joint amplitude", [](const StationResult& s) { return s.joint.amp_sd_deg; }},
      {"joint_phase_deg", "degree", "joint fit phase atan2(b, a)", [](const StationResult& s) { return s.joint.phase_deg; }},
      {"joint_phase_sd_deg", "degree", "standard deviation of the joint phase", [](const StationResult& s) { return s.joint.phase_sd_deg; }},
      {"joint_const_deg", "degree", "joint constant-offset fit c", [](const StationResult& s) { return s.joint_constant.a_deg; }},
      {"joint_const_sd_deg", "degree", "standard deviation of joint c", [](const StationResult& s) { return s.joint_constant.sa_deg; }},
  };
  for (const J& j : joint) t->push_back(real(j.name, j.units, j.long_name, 3, ifJoint(j.get)));
  t->push_back(text("joint_note", "why the station is not in the joint fit, or a covariance note",
                    [](const StationResult& s) { return oneLineNote(s.joint_note); }));
}

/// The five columns of one field (prefix "hard_iron_" or "up_hard_iron_";
/// whose: "" or "up head's ").
void addFieldColumns(const std::string& prefix, const std::string& whose,
                     const std::function<StationHardIronField(const StationResult&)>& field,
                     std::vector<StationColumn>* t) {
  auto get = [field](double StationHardIronField::*member) -> Getter {
    return [field, member](const StationResult& s) { return field(s).*member; };
  };
  t->push_back(real(prefix + "bf_nT", "nT", whose + "spurious field, package forward", 1, get(&StationHardIronField::bf_nT)));
  t->push_back(real(prefix + "br_nT", "nT", whose + "spurious field, package starboard", 1, get(&StationHardIronField::br_nT)));
  t->push_back(real(prefix + "bf_sd_nT", "nT", "standard deviation of " + prefix + "bf_nT", 1, get(&StationHardIronField::bf_sd_nT)));
  t->push_back(real(prefix + "br_sd_nT", "nT", "standard deviation of " + prefix + "br_nT", 1, get(&StationHardIronField::br_sd_nT)));
  t->push_back(real(prefix + "rho", "1", "correlation of the " + whose + "field's components", 3, get(&StationHardIronField::rho)));
}

void addHardIronColumns(const CruiseResult& R, std::vector<StationColumn>* t) {
  // the station's field: its own (random walk) or its segment's; with two
  // heads, each head's segment field (docs/design.md §14)
  addFieldColumns("hard_iron_", "", [&R](const StationResult& s) { return stationHardIronField(R, s); }, t);
  t->push_back(text("hard_iron_note", "why the field or its sigmas are empty (not identifiable, not converged)",
                    [&R](const StationResult& s) {
                      const StationHardIronField f = stationHardIronField(R, s);
                      const bool empty = !std::isfinite(f.bf_nT) || !std::isfinite(f.bf_sd_nT);
                      return f.ok && empty ? oneLineNote(f.note) : std::string();
                    }));
  addFieldColumns("up_hard_iron_", "up head's ",
                  [&R](const StationResult& s) { return stationUpHardIronField(R, s); }, t);
}

void addTruthColumns(std::vector<StationColumn>* t) {
  t->push_back(real("truth_a_deg", "degree", "true cosine coefficient a (simulation)", 3,
                    [](const StationResult& s) { return s.has_truth ? s.truth.a_deg : NAN; }));
  t->push_back(real("truth_b_deg", "degree", "true sine coefficient b (simulation)", 3,
                    [](const StationResult& s) { return s.has_truth ? s.truth.b_deg : NAN; }));
  // the true correction's mean and second harmonic (its exact model's)
  using T = double FourierTerms::*;
  auto term = [](T m) {
    return [m](const StationResult& s) { return s.has_truth ? fourierTerms(s.truth.model()).*m : NAN; };
  };
  t->push_back(real("truth_c0_deg", "degree", "true correction: mean over headings (simulation)", 3,
                    term(&FourierTerms::c0_deg)));
  t->push_back(real("truth_a2_deg", "degree", "true correction: cos(2 theta) coefficient (simulation)", 3,
                    term(&FourierTerms::a2_deg)));
  t->push_back(real("truth_b2_deg", "degree", "true correction: sin(2 theta) coefficient (simulation)", 3,
                    term(&FourierTerms::b2_deg)));
}

void addRawColumns(std::vector<StationColumn>* t) {
  t->push_back(real("ctd_lag_s", "s", "LADCP-CTD clock lag, t_ctd = t_ladcp + lag", 3,
                    [](const StationResult& s) { return s.raw_loaded ? s.lag_s : NAN; }));
  t->push_back(real("ctd_lag_correlation", "1", "vertical-velocity correlation at the lag", 4,
                    [](const StationResult& s) { return s.raw_loaded ? s.lag_correlation : NAN; }));
  t->push_back(real("head_lag_s", "s",
                    "the other head's clock offset applied, t_main = t_other + lag (0: none)", 3,
                    [](const StationResult& s) { return s.has_comparison ? s.head_lag_s : NAN; }));
  t->push_back(real("up_minus_down_heading_deg", "degree", "up minus down head heading, circular mean", 2,
                    [](const StationResult& s) { return s.has_comparison ? s.comparison.mean_deg : NAN; }));
  t->push_back(real("up_minus_down_harmonic_deg", "degree", "first-harmonic amplitude of up minus down heading", 2,
                    [](const StationResult& s) { return s.has_comparison ? s.comparison.harmonic_amp_deg : NAN; }));
}

/// The heading-oscillation evidence: its solution and sigmas where its
/// information matrix is positive definite.
void addOscillationColumns(std::vector<StationColumn>* t) {
  auto osc = [](double (*get)(const HeadingOscillation&, double det)) -> Getter {
    return [get](const StationResult& s) {
      const HeadingOscillation& h = s.reduction.oscillation;
      const double det = h.info[0] * h.info[2] - h.info[1] * h.info[1];
      return h.ok && det > 0 ? get(h, det) : NAN;
    };
  };
  t->push_back(real("osc_a_deg", "degree", "heading-oscillation estimate of a", 3,
                    osc([](const HeadingOscillation& h, double) { return h.a_deg; })));
  t->push_back(real("osc_b_deg", "degree", "heading-oscillation estimate of b", 3,
                    osc([](const HeadingOscillation& h, double) { return h.b_deg; })));
  t->push_back(real("osc_sa_deg", "degree", "standard deviation of osc_a_deg", 3,
                    osc([](const HeadingOscillation& h, double det) { return std::sqrt(h.info[2] / det); })));
  t->push_back(real("osc_sb_deg", "degree", "standard deviation of osc_b_deg", 3,
                    osc([](const HeadingOscillation& h, double det) { return std::sqrt(h.info[0] / det); })));
  t->push_back(integer("osc_ensembles", "ensembles behind the heading-oscillation estimate",
                       [](const StationResult& s) { return s.reduction.oscillation.ensembles; }));
  t->push_back(text("osc_note", "why the station gave no heading-oscillation evidence",
                    [](const StationResult& s) {
                      const HeadingOscillation& h = s.reduction.oscillation;
                      return s.skipped || h.ok ? std::string() : oneLineNote(h.reason);
                    }));
}

/// What fixed the station and why its SADCP columns are empty
/// (docs/design.md §14).
void addEvidenceColumns(std::vector<StationColumn>* t) {
  t->push_back(text("evidence", "what fixed the station's (a, b): sadcp, oscillation, "
                                "up_oscillation, compass_comparison (joined by +) or prior",
                    [](const StationResult& s) { return s.evidence; }));
  t->push_back(text("sadcp_note", "why the virtual-cast SADCP and misfit columns are empty",
                    [](const StationResult& s) {
                      const auto& r = s.reduction;
                      if (s.skipped || r.cast_ok[0] || r.cast_ok[1] || r.cast_ok[2]) return std::string();
                      return oneLineNote(r.cast_reason[static_cast<int>(CastWindow::kMean)]);
                    }));
}

/// The up head's own compass model of a dual-head LADCP (docs/design.md §14),
/// beside the down head's joint_* columns, and its segment's mounting.
void addUpHeadColumns(const CruiseResult& R, std::vector<StationColumn>* t) {
  auto up = [](double JointStationFit::*member) -> Getter {
    return [member](const StationResult& s) { return s.has_up_joint ? s.up_joint.*member : NAN; };
  };
  t->push_back(real("up_joint_a_deg", "degree", "up head's own cosine coefficient a", 3, up(&JointStationFit::a_deg)));
  t->push_back(real("up_joint_b_deg", "degree", "up head's own sine coefficient b", 3, up(&JointStationFit::b_deg)));
  t->push_back(real("up_joint_sa_deg", "degree", "standard deviation of up_joint_a_deg", 3, up(&JointStationFit::sa_deg)));
  t->push_back(real("up_joint_sb_deg", "degree", "standard deviation of up_joint_b_deg", 3, up(&JointStationFit::sb_deg)));
  t->push_back(real("up_joint_rho", "1", "correlation of up_joint a and b", 3, up(&JointStationFit::rho)));
  t->push_back(text("up_joint_note", "a covariance or identifiability note on the up head",
                    [](const StationResult& s) { return oneLineNote(s.up_joint.covariance_note); }));
  auto mounting = [&R](bool sd) -> Getter {
    return [&R, sd](const StationResult& s) {
      const auto& m = R.dual_head_fit.mounting;
      if (!s.has_up_joint || s.segment_index < 0 || s.segment_index >= static_cast<int>(m.size()) ||
          !m[s.segment_index].fitted)
        return static_cast<double>(NAN);
      return sd ? m[s.segment_index].sd_deg : m[s.segment_index].deg;
    };
  };
  t->push_back(real("mounting_deg", "degree", "fitted mounting azimuth (up minus down heading) of the segment", 3, mounting(false)));
  t->push_back(real("mounting_sd_deg", "degree", "standard deviation of mounting_deg", 3, mounting(true)));
  if (R.has_truth) {
    t->push_back(real("truth_up_a_deg", "degree", "true cosine coefficient a of the up head (simulation)", 3,
                      [](const StationResult& s) { return s.has_truth && s.truth.has_up ? s.truth.up_a_deg : NAN; }));
    t->push_back(real("truth_up_b_deg", "degree", "true sine coefficient b of the up head (simulation)", 3,
                      [](const StationResult& s) { return s.has_truth && s.truth.has_up ? s.truth.up_b_deg : NAN; }));
  }
}

// ---- the model choice (model_choice.h): the recommended correction's
// harmonics, and the physical card's identifiable parameters

/// A card's note at a station whose card cells are empty (its segment's
/// reason); "" where the card has the station or no card was fitted.
std::function<std::string(const StationResult&)> cardNoteOf(const CruiseResult& R, bool physical) {
  return [&R, physical](const StationResult& s) -> std::string {
    const bool done = physical ? R.choice.card_done : R.choice.five_term_done;
    const DeviationCardFit& f = physical ? R.choice.card : R.choice.five_term;
    const int k = physical ? s.card_index : s.five_term_index;
    if (!done || !s.in_joint) return "";
    const bool has = k >= 0 && k < static_cast<int>(f.station.size()) &&
                     std::isfinite(f.station[k].p[1]) && f.station[k].cov_ok;
    return has ? std::string() : oneLineNote(cardSegmentNote(f, s.segment_index));
  };
}

void addModelChoiceColumns(const CruiseResult& R, std::vector<StationColumn>* t) {
  t->push_back(text("best_model", "the model recommended for the station's segment",
                    [](const StationResult& s) { return s.best.ok ? s.best.model : std::string(); }));
  using D = double ModelCorrection::*;
  auto best = [](D m) {
    return [m](const StationResult& s) { return s.best.ok ? s.best.*m : NAN; };
  };
  struct B {
    const char* name;
    const char* long_name;
    D member;
  };
  for (const B& b : {B{"best_const_deg", "recommended correction: mean over headings", &ModelCorrection::const_deg},
                     B{"best_const_sd_deg", "standard deviation of best_const_deg", &ModelCorrection::const_sd_deg},
                     B{"best_a_deg", "recommended correction: cos(theta) coefficient", &ModelCorrection::a_deg},
                     B{"best_b_deg", "recommended correction: sin(theta) coefficient", &ModelCorrection::b_deg},
                     B{"best_sa_deg", "standard deviation of best_a_deg", &ModelCorrection::sa_deg},
                     B{"best_sb_deg", "standard deviation of best_b_deg", &ModelCorrection::sb_deg},
                     B{"best_a2_deg", "recommended correction: cos(2 theta) coefficient", &ModelCorrection::a2_deg},
                     B{"best_b2_deg", "recommended correction: sin(2 theta) coefficient", &ModelCorrection::b2_deg},
                     B{"best_a2_sd_deg", "standard deviation of best_a2_deg", &ModelCorrection::a2_sd_deg},
                     B{"best_b2_sd_deg", "standard deviation of best_b2_deg", &ModelCorrection::b2_sd_deg}})
    t->push_back(real(b.name, "degree", b.long_name, 4, best(b.member)));
  t->push_back(real("best_rho", "1", "correlation of best_a_deg and best_b_deg", 3,
                    best(&ModelCorrection::rho)));
  // a card's parameter i (or its sigma) of the station, NaN where not fitted
  auto cardParam = [&R](bool physical, int i, bool sd) {
    return [&R, physical, i, sd](const StationResult& s) {
      const DeviationCardFit& f = physical ? R.choice.card : R.choice.five_term;
      const int k = physical ? s.card_index : s.five_term_index;
      if (k < 0 || k >= static_cast<int>(f.station.size())) return static_cast<double>(NAN);
      const CardEstimate& e = f.station[k];
      return sd ? e.sd(i) : e.p[i];
    };
  };
  auto card = [&cardParam](int i, bool sd) { return cardParam(true, i, sd); };
  const char* units[5] = {"degree", "nT", "nT", "1", "1"};
  const char* what[5] = {"total constant (mounting + antisymmetric soft iron)",
                         "hard iron b*_f, package forward", "hard iron b*_s, package starboard",
                         "soft iron (S_ff - S_ss)/2 (symmetric trace-free part)",
                         "soft iron (S_fs + S_sf)/2 (symmetric trace-free part)"};
  const int decimals[5] = {4, 1, 1, 6, 6};
  const char* names[5] = {"card_const_deg", "card_bf_nT", "card_br_nT", "card_soft_diag", "card_soft_off"};
  const char* sd_names[5] = {"card_const_sd_deg", "card_bf_sd_nT", "card_br_sd_nT",
                             "card_soft_diag_sd", "card_soft_off_sd"};
  for (int i = 0; i < 5; ++i) {
    t->push_back(real(names[i], units[i], std::string("deviation card: ") + what[i], decimals[i], card(i, false)));
    t->push_back(real(sd_names[i], units[i],
                      std::string("standard deviation of ") + names[i], decimals[i], card(i, true)));
  }
  t->push_back(text("card_note", "why the deviation card's cells are empty (not identifiable: "
                                 "stations and heading coverage)",
                    cardNoteOf(R, true)));
  // the five-term card, so that `compasscal apply --model five_term` has it
  const char* five_what[5] = {"constant c", "cos(theta) coefficient a", "sin(theta) coefficient b",
                              "cos(2 theta) coefficient a2", "sin(2 theta) coefficient b2"};
  for (int i = 0; i < 5; ++i) {
    const std::string name = std::string("five_term_") + cardParameterName(CardKind::kFiveTerm, i);
    const std::string sd_name =
        name.substr(0, name.size() - 4) + "_sd_deg";  // five_term_a_deg -> five_term_a_sd_deg
    t->push_back(real(name, "degree", std::string("five-term card: ") + five_what[i], 4,
                      cardParam(false, i, false)));
    t->push_back(real(sd_name, "degree", "standard deviation of " + name, 4,
                      cardParam(false, i, true)));
  }
  t->push_back(text("five_term_note", "why the five-term card's cells are empty", cardNoteOf(R, false)));
}
// ----

}  // namespace

std::vector<StationColumn> stationColumns(const CruiseResult& R) {
  std::vector<StationColumn> t;
  addPositionColumns(&t);
  addVirtualCastColumns(R, &t);
  addStationFitColumns(&t);
  addJointColumns(&t);
  if (R.dual_head) addUpHeadColumns(R, &t);
  addEvidenceColumns(&t);
  addHardIronColumns(R, &t);
  addModelChoiceColumns(R, &t);
  if (R.has_truth) addTruthColumns(&t);
  addRawColumns(&t);
  addOscillationColumns(&t);
  t.push_back(text("skipped", "why the station was skipped (empty: used)", [](const StationResult& s) {
    return s.skipped ? oneLineNote(s.skip_reason) : std::string();
  }));
  t.push_back(text("warnings", "the station's warnings, separated by ' | ' (their kinds: README, \"Running a real cruise\")",
                   [](const StationResult& s) {
                     std::string all;
                     for (const std::string& w : s.warnings) all += (all.empty() ? "" : " | ") + w;
                     return oneLineNote(all);
                   }));
  return t;
}

std::vector<ColumnAttributes> stationColumnAttributes() {
  CruiseResult every;  // the getters are not called: only the list is read
  every.has_truth = true;
  every.dual_head = true;  // the up head's columns too
  return columnAttributes(stationColumns(every));
}

}  // namespace compasscal
