// The run's steps for the two compasses of a dual-head LADCP and for the
// evidence behind each station (docs/design.md §14).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "compasscal/app/cruise_run.h"

namespace compasscal {

namespace {

HeadEvidence headEvidence(const HeadingOscillation& o, bool use) {
  HeadEvidence e;
  e.ok = use && o.ok;
  e.a_deg = o.a_deg;
  e.b_deg = o.b_deg;
  for (int i = 0; i < 3; ++i) e.info[i] = o.info[i];
  return e;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

/// "a = 1.23 ± 0.45°, b = ..." of one head's fit.
std::string headText(const JointStationFit& f) {
  if (!std::isfinite(f.a_deg) || !std::isfinite(f.b_deg))
    return "no (a, b): not identifiable from these data (the note says why)";
  return "a " + fmt("%+.2f", f.a_deg) + " ± " + fmt("%.2f", f.sa_deg) + "°, b " +
         fmt("%+.2f", f.b_deg) + " ± " + fmt("%.2f", f.sb_deg) + "° (rho " + fmt("%+.2f", f.rho) +
         ")";
}

void appendNote(std::string* note, const std::string& text) {
  if (!note->empty()) *note += "; ";
  *note += text;
}

/// Each segment's walk as the single-model fit's evidence found it (its
/// candidates' weights, its factor on the oscillation evidence's sigmas;
/// of the segment's longest run): the dual-head fit's steps, marginalised
/// as the single-model fit's (docs/design.md §14).  Empty where that fit
/// chose no step by evidence (auto_q off, or not evaluable); a segment it
/// did not reach walks at fixed_q_deg (deg per sqrt(day)).
std::vector<DualHeadSettings::SegmentWalk> segmentWalks(const JointFitResult& single, int nseg,
                                                      double fixed_q_deg) {
  std::vector<DualHeadSettings::SegmentWalk> walks;
  std::vector<int> stations(nseg, 0);
  const std::vector<double>& q = single.q_curve_deg;
  for (const JointSegmentStep& g : single.segment_step) {
    if (g.segment < 0 || g.segment >= nseg || g.stations <= stations[g.segment]) continue;
    std::vector<double> weight;
    for (double w : g.weight) weight.push_back(std::isfinite(w) && w > 0 ? w : 0.0);
    const bool any = std::any_of(weight.begin(), weight.end(), [](double w) { return w > 0; });
    if (q.empty() || weight.size() != q.size() || !any) continue;
    if (walks.empty()) walks.resize(nseg);
    stations[g.segment] = g.stations;
    walks[g.segment] = {q, weight, g.oscillation_sigma_factor};
  }
  // a segment the evidence did not reach: the fixed step alone
  for (int g = 0; g < static_cast<int>(walks.size()); ++g)
    if (walks[g].q_deg.empty()) walks[g] = {{fixed_q_deg}, {1.0}, 1.0};
  return walks;
}

}  // namespace

bool fitsHeadsSeparately(const CruiseConfig& c) {
  return !c.simulate && c.ladcp_format == LadcpFormat::kPd0 && c.raw.head == LadcpHead::kBoth &&
         c.raw.up_compass == UpCompass::kOwn;
}

void fitBothCompasses(CruiseResult* R) {
  const CruiseConfig& c = R->config;
  std::vector<DualHeadStation> ds;
  std::vector<StationResult*> who;
  for (auto& st : R->stations) {
    if (!st.in_joint) continue;
    DualHeadStation d;
    d.segment = st.segment_index;
    d.time_days = st.reduction.t_start / kSecondsPerDay;
    d.casts = stationFitCasts(st, c);
    d.oscillation[0] = headEvidence(st.reduction.oscillation, c.joint.heading_oscillation);
    d.oscillation[1] = headEvidence(st.reduction.second_oscillation, c.joint.heading_oscillation);
    d.comparison = st.pair_bins;
    // start: the down head at the single-model fit, the up head at its own
    // oscillation evidence where it has one
    // (zero where the joint fit marked the segment not identifiable)
    d.start_deg[0][0] = std::isfinite(st.joint.a_deg) ? st.joint.a_deg : 0.0;
    d.start_deg[0][1] = std::isfinite(st.joint.b_deg) ? st.joint.b_deg : 0.0;
    if (d.oscillation[1].ok) {
      d.start_deg[1][0] = d.oscillation[1].a_deg;
      d.start_deg[1][1] = d.oscillation[1].b_deg;
    }
    ds.push_back(std::move(d));
    who.push_back(&st);
  }
  DualHeadSettings s;
  s.joint = c.joint;
  s.joint.start = JointStart::kGrid;  // the starts above
  s.segment_walk = segmentWalks(R->joint, c.segmentCount(), c.joint.q_deg);
  R->dual_head_fit = fitDualHead(ds, c.segmentCount(), s);
  R->dual_head = true;
  // the compass comparison fixes only the difference of the two heads'
  // errors: where the single-head fit found the segment not identifiable
  // (docs/design.md §4.3), only the up head's own oscillation evidence can
  // identify it
  std::vector<bool> up_evidence(c.segmentCount() + 1, false);
  for (const DualHeadStation& d : ds)
    if (d.oscillation[1].ok && d.segment >= 0 && d.segment < static_cast<int>(up_evidence.size()))
      up_evidence[d.segment] = true;
  for (std::size_t m = 0; m < who.size(); ++m) {
    StationResult& st = *who[m];
    const bool masked = std::isnan(st.joint.a_deg) &&
                        st.joint.covariance_note.rfind("not identifiable", 0) == 0;
    if (masked && !up_evidence[ds[m].segment]) {
      st.up_joint = st.joint;  // NaN, with the reason
    } else {
      st.joint = R->dual_head_fit.head[0][m];
      st.joint_note = st.joint.covariance_note;
      st.up_joint = R->dual_head_fit.head[1][m];
    }
    st.has_up_joint = st.has_comparison;
    if (!st.has_comparison) {  // its up head left out (the warnings say why): no model of it
      st.up_joint = JointStationFit{};
      st.up_joint.a_deg = st.up_joint.b_deg = NAN;
      st.up_joint.covariance_note = "no up head at this station (its warnings say why)";
    }
  }
  if (!R->dual_head_fit.converged)
    R->warnings.push_back("dual-head fit did not converge: " + R->dual_head_fit.termination);
  int n = 0, in = 0;
  for (const StationResult* st : who) {
    if (!st->has_truth || !st->truth.has_up || !std::isfinite(st->up_joint.sa_deg)) continue;
    ++n;
    in += inside95(st->truth.up_a_deg - st->up_joint.a_deg, st->truth.up_b_deg - st->up_joint.b_deg,
                   st->up_joint);
  }
  R->up_joint_coverage_stations = n;
  R->up_joint_coverage95 = n ? static_cast<double>(in) / n : NAN;
}

void chooseEvidence(CruiseResult* R) {
  CruiseConfig& c = R->config;
  int usable = 0, without = 0;
  for (const auto& st : R->stations) {
    if (st.skipped) continue;
    ++usable;
    without += stationFitCasts(st, c).empty();
  }
  if (!c.use_sadcp)
    R->evidence_notes.push_back("no shipboard ADCP: the fit rests on the LADCP-only evidence "
                                "(the heading oscillation of spinning casts" +
                                std::string(fitsHeadsSeparately(c) ? ", the compass comparison" : "") +
                                ") and the random-walk prior; no Table 1");
  else if (without)
    R->evidence_notes.push_back(std::to_string(without) + " of " + std::to_string(usable) +
                                " stations have no SADCP: those rest on the LADCP-only evidence; "
                                "Table 1 counts only stations with SADCP");
  if ((without || fitsHeadsSeparately(c)) && !c.joint.heading_oscillation) {
    // every LADCP-only evidence: where SADCP is missing, and for the up head
    // of a dual-head system (its own compass has no other absolute evidence)
    c.joint.heading_oscillation = true;
    R->evidence_notes.push_back("the heading-oscillation evidence (model.joint.heading_oscillation) "
                                "is switched on");
  }
  if (fitsHeadsSeparately(c))
    R->evidence_notes.push_back("dual-head: each head has its own compass model, linked by the "
                                "compass comparison (up - down heading) with a mounting azimuth "
                                "per segment");
}

void fitBothHardIron(CruiseResult* R) {
  const CruiseConfig& c = R->config;
  const int nseg = c.segmentCount();
  std::vector<DualHeadHardIronStation> hs;
  // the start: each head's mean first-order field of its sinusoids
  // (b = b_f/H, a = b_r/H in radians)
  std::vector<double> start_bf[2], start_br[2], count(nseg, 0);
  for (int h = 0; h < 2; ++h) start_bf[h] = start_br[h] = std::vector<double>(nseg, 0);
  for (const auto& st : R->stations) {
    if (!st.in_joint || !st.has_up_joint || !(st.H_nT > 0)) continue;
    if (st.segment_index < 0 || st.segment_index >= nseg) continue;
    DualHeadHardIronStation d;
    d.segment = st.segment_index;
    d.H_nT = st.H_nT;
    d.casts = stationFitCasts(st, c);
    d.oscillation[0] = headEvidence(st.reduction.oscillation, c.joint.heading_oscillation);
    d.oscillation[1] = headEvidence(st.reduction.second_oscillation, c.joint.heading_oscillation);
    hs.push_back(std::move(d));
    const JointStationFit* f[2] = {&st.joint, &st.up_joint};
    bool finite = true;
    for (const JointStationFit* x : f) finite = finite && std::isfinite(x->a_deg) && std::isfinite(x->b_deg);
    if (!finite) continue;
    for (int h = 0; h < 2; ++h) {
      start_bf[h][st.segment_index] += f[h]->b_deg * kDegToRad * st.H_nT;
      start_br[h][st.segment_index] += f[h]->a_deg * kDegToRad * st.H_nT;
    }
    ++count[st.segment_index];
  }
  if (hs.empty()) {
    R->hard_iron_note = "no station of the dual-head fit has the Earth's horizontal field H "
                        "(give a magnetic model)";
    return;
  }
  for (int h = 0; h < 2; ++h)
    for (int g = 0; g < nseg; ++g)
      if (count[g] > 0) {
        start_bf[h][g] /= count[g];
        start_br[h][g] /= count[g];
      }
  R->dual_hard_iron = fitDualHeadHardIron(hs, nseg, start_bf, start_br, c.hard_iron);
  R->dual_hard_iron_done = true;
  R->hard_iron_note = "the two heads' compasses are fitted separately: one hard-iron field per "
                      "head and segment, on each head's own evidence (no per-station walk)";
  const char* head_name[2] = {"down", "up"};
  for (int h = 0; h < 2; ++h)
    for (int g = 0; g < nseg; ++g) {
      const std::string& note = R->dual_hard_iron.head[h].segment[g].note;
      if (note.rfind("not identifiable", 0) == 0)
        R->warnings.push_back("segment " + c.segmentName(g) + ": " + head_name[h] +
                              " head's hard-iron field " + note);
    }
  const bool any_rows = R->dual_hard_iron.sadcp_residuals + R->dual_hard_iron.oscillation_residuals > 0;
  if (any_rows && !R->dual_hard_iron.head[0].converged)
    R->warnings.push_back("two-head hard-iron fit did not converge: " +
                          R->dual_hard_iron.head[0].termination);
}

void addUpHeadErrors(CruiseResult* R, int segment, const std::string& name) {
  double s_own = 0, s_down = 0, s_field = 0;
  int n = 0, n_field = 0;
  for (const auto& st : R->stations) {
    if (!st.has_up_joint || !st.has_truth || !st.truth.has_up || st.segment_index != segment)
      continue;
    ++n;
    s_own += std::pow(st.up_joint.a_deg - st.truth.up_a_deg, 2) +
             std::pow(st.up_joint.b_deg - st.truth.up_b_deg, 2);
    s_down += std::pow(st.joint.a_deg - st.truth.up_a_deg, 2) +
              std::pow(st.joint.b_deg - st.truth.up_b_deg, 2);
    HeadingModel m;  // the up head's own field, through its first harmonic
    double a, b;
    if (!stationUpHardIronModel(*R, st, &m)) continue;
    firstHarmonic(m, &a, &b);
    ++n_field;
    s_field += std::pow(a - st.truth.up_a_deg, 2) + std::pow(b - st.truth.up_b_deg, 2);
  }
  if (n == 0) return;
  R->ab_errors.push_back({name, "up_joint", n, std::sqrt(s_own / n)});
  R->ab_errors.push_back({name, "up_as_down", n, std::sqrt(s_down / n)});
  if (n_field > 0) R->ab_errors.push_back({name, "up_hard_iron", n_field, std::sqrt(s_field / n_field)});
}

bool inside95(double dx, double dy, const JointStationFit& f) {
  const double sxx = f.sa_deg * f.sa_deg, syy = f.sb_deg * f.sb_deg;
  const double sxy = f.rho * f.sa_deg * f.sb_deg;
  const double det = sxx * syy - sxy * sxy;
  if (!(det > 0)) return false;
  return (syy * dx * dx - 2 * sxy * dx * dy + sxx * dy * dy) / det <= 5.991464547;
}

void describeEvidence(CruiseResult* R) {
  const CruiseConfig& c = R->config;
  R->evidence_counts.clear();
  for (const char* k : {"sadcp", "oscillation", "up_oscillation", "compass_comparison", "prior"})
    R->evidence_counts[k] = 0;
  for (auto& st : R->stations) {
    if (!st.in_joint) continue;
    const bool sadcp = !stationFitCasts(st, c).empty();
    const bool osc = c.joint.heading_oscillation && st.reduction.oscillation.ok;
    const bool up_osc =
        st.has_up_joint && c.joint.heading_oscillation && st.reduction.second_oscillation.ok;
    const bool comparison = st.has_up_joint && !st.pair_bins.empty();
    std::vector<std::string> parts;
    if (sadcp) parts.push_back("sadcp");
    if (osc) parts.push_back("oscillation");
    if (up_osc) parts.push_back("up_oscillation");
    if (comparison) parts.push_back("compass_comparison");
    if (parts.empty()) parts.push_back("prior");
    st.evidence.clear();
    for (const auto& p : parts) {
      ++R->evidence_counts[p];
      st.evidence += (st.evidence.empty() ? "" : "+") + p;
    }
    // identifiability (docs/design.md §14): without SADCP and oscillation a
    // head's (a, b) is what the walk from its neighbours and (dual-head) the
    // compass comparison with the other head give; its sigma is theirs
    const std::string rest = comparison ? "the random-walk prior and the compass comparison"
                                        : "the random-walk prior";
    if (!sadcp && !osc)
      appendNote(&st.joint_note, "no SADCP and no heading-oscillation evidence (package kited or "
                                 "did not turn): (a, b) rests on " + rest + " only");
    if (st.has_up_joint && !sadcp && !up_osc)
      appendNote(&st.up_joint.covariance_note,
                 "no SADCP and no heading-oscillation evidence of the up head: (a, b) rests on " +
                     rest + " only");
  }
}

std::string formatEvidence(const CruiseResult& R) {
  std::ostringstream o;
  for (const auto& n : R.evidence_notes) o << "Evidence: " << n << "\n";
  int fitted = 0;
  for (const auto& st : R.stations) fitted += st.in_joint;
  o << "Stations pinned by each source (of " << fitted << " fitted):";
  for (const char* k : {"sadcp", "oscillation", "up_oscillation", "compass_comparison", "prior"}) {
    auto it = R.evidence_counts.find(k);
    const int n = it == R.evidence_counts.end() ? 0 : it->second;
    if (n || std::string(k) == "sadcp" || std::string(k) == "prior")
      o << " " << (std::string(k) == "prior" ? "prior only" : k) << " " << n << ",";
  }
  o.seekp(-1, std::ios_base::cur);
  o << "\n";
  if (!R.dual_head) return o.str();
  const CruiseConfig& c = R.config;
  o << "Dual-head fit: each head its own compass model (" << R.dual_head_fit.iterations
    << " iterations, SADCP noise scale " << fmt("%.2f", R.dual_head_fit.noise_scale)
    << ", comparison scale " << fmt("%.2f", R.dual_head_fit.comparison_scale) << ")\n";
  for (std::size_t g = 0; g < R.dual_head_fit.segment_q_deg.size(); ++g)
    o << "  walk step, " << c.segmentName(static_cast<int>(g)) << ": "
      << fmt("%g", R.dual_head_fit.segment_q_deg[g])
      << (c.joint.step == WalkStep::kStation ? " deg per station" : " deg per sqrt(day)") << " per head"
      << (R.dual_head_fit.marginalised[g]
              ? " (the single-model fit's, by its evidence; sigmas marginalised over the steps)"
              : "")
      << "\n";
  for (const auto& m : R.dual_head_fit.mounting) {
    const std::string& name = c.segmentName(m.segment);
    if (m.fitted)
      o << "  mounting azimuth (up - down heading), " << name << ": " << fmt("%.2f", m.deg)
        << " ± " << fmt("%.2f", m.sd_deg) << "°\n";
    else
      o << "  mounting azimuth, " << name << ": no compass comparison\n";
  }
  for (const auto& st : R.stations) {
    if (!st.has_up_joint) continue;
    o << "  station " << st.number << " [" << st.evidence << "]\n"
      << "    down head: " << headText(st.joint) << "\n"
      << "    up head:   " << headText(st.up_joint) << "\n";
    if (st.has_comparison)
      o << "    compass comparison: up - down " << fmt("%.2f", st.comparison.mean_deg)
        << "° mean, first harmonic " << fmt("%.2f", st.comparison.harmonic_amp_deg) << "° in "
        << st.pair_bins.size() << " heading bins\n";
    if (!st.joint_note.empty()) o << "    note (down): " << st.joint_note << "\n";
    if (!st.up_joint.covariance_note.empty())
      o << "    note (up): " << st.up_joint.covariance_note << "\n";
  }
  return o.str();
}

}  // namespace compasscal
