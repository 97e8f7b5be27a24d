#include "compasscal/app/model_choice.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <cstdio>
#include <sstream>

#include "compasscal/app/cruise_run.h"
#include "compasscal/core/conventions.h"
#include "compasscal/core/parallel_for.h"
#include "compasscal/core/student_t.h"

namespace compasscal {

namespace {

const char* const kConstant = "constant";
const char* const kSinusoid = "sinusoid";
const char* const kHardIron = "hard_iron";

/// A correction from harmonics (with their covariance).
ModelCorrection fromHarmonics(const std::string& name, const HeadingModel& m,
                              const CorrectionHarmonics& h) {
  ModelCorrection c;
  c.ok = m.valid();
  c.model = name;
  c.heading = m;
  c.const_deg = h.h[0];
  c.a_deg = h.h[1];
  c.b_deg = h.h[2];
  c.a2_deg = h.h[3];
  c.b2_deg = h.h[4];
  c.const_sd_deg = h.sd(0);
  c.sa_deg = h.sd(1);
  c.sb_deg = h.sd(2);
  c.a2_sd_deg = h.sd(3);
  c.b2_sd_deg = h.sd(4);
  if (h.cov_ok) c.rho = h.cov[1 * 5 + 2] / (c.sa_deg * c.sb_deg);
  return c;
}

/// The text left-aligned in a field of at least `width` characters.
std::string padded(const std::string& text, std::size_t width) {
  return text.size() >= width ? text : text + std::string(width - text.size(), ' ');
}

/// Which of the hard iron's fits serve segment g's stations: the walk, one
/// field per segment (a station not in the walk), or both.
struct HardIronFitsServing {
  bool walk = false, field = false;
};
HardIronFitsServing hardIronFitsServing(const CruiseResult& R, int g) {
  HardIronFitsServing s;
  for (const auto& st : R.stations)
    if (st.in_joint && st.segment_index == g) (st.hard_iron_walk ? s.walk : s.field) = true;
  return s;
}

/// Which solve of the named model's fit did not converge for segment g
/// ("" where it converged): the hard iron's field per segment is solved
/// segment by segment; the hard-iron walk, the joint fits and the cards'
/// are each one solve over every segment.
std::string notConvergedIn(const CruiseResult& R, const std::string& name, int g) {
  const std::string every = "its one solve over every segment";
  if (name == kConstant) return R.joint_constant.converged ? "" : every;
  if (name == kSinusoid) return R.joint.converged ? "" : every;
  if (name == kHardIron) {
    const HardIronFitsServing serving = hardIronFitsServing(R, g);
    if (serving.walk && !R.hard_iron_walk.converged) return "the walk's one solve over every segment";
    const bool field_failed = g >= 0 && g < static_cast<int>(R.hard_iron.segment.size()) &&
                              R.hard_iron.segment[g].not_converged;
    return serving.field && field_failed ? "the solve of this segment's field" : "";
  }
  const DeviationCardFit& f =
      name == cardKindName(CardKind::kPhysical) ? R.choice.card : R.choice.five_term;
  return f.converged && (!f.walk_done || f.walk.converged) ? "" : every;
}

/// Is the named model's fit of this run converged for segment g?
bool converged(const CruiseResult& R, const std::string& name, int g) {
  return notConvergedIn(R, name, g).empty();
}

/// Is the joint sinusoid not identifiable in segment g (its note says why)?
bool sinusoidNotIdentifiable(const CruiseResult& R, int g) {
  return !notIdentifiableIn(R.joint.segment_step, g).empty();
}

/// Per-segment starting cards: physical (c = 0, the hard-iron field, no
/// soft iron); five-term (c = 0, the segment's mean joint sinusoid).
std::vector<std::array<double, 5>> cardStart(const CruiseResult& R, CardKind kind, int nseg) {
  std::vector<std::array<double, 5>> start(nseg, {{0, 0, 0, 0, 0}});
  std::vector<int> n(nseg, 0);
  for (const auto& st : R.stations) {
    if (!st.in_joint || st.segment_index < 0 || st.segment_index >= nseg) continue;
    auto& s = start[st.segment_index];
    if (kind == CardKind::kPhysical) {
      // where the walk's solve ended (also where its field is reported not
      // identifiable), else the segment's field; none where not finite
      const StationHardIronField f = stationHardIronField(R, st);
      const double bf = st.hard_iron_walk ? st.hard_iron_walk_end_bf_nT : f.ok ? f.bf_nT : NAN;
      const double br = st.hard_iron_walk ? st.hard_iron_walk_end_br_nT : f.ok ? f.br_nT : NAN;
      if (std::isfinite(bf) && std::isfinite(br)) {
        s[1] += bf;
        s[2] += br;
      }
    } else {
      s[1] += st.joint.a_deg;
      s[2] += st.joint.b_deg;
    }
    ++n[st.segment_index];
  }
  for (int g = 0; g < nseg; ++g)
    if (n[g] > 0) {
      start[g][1] /= n[g];
      start[g][2] /= n[g];
    }
  return start;
}

CandidateFit paramsOf(const JointFitResult& f, std::size_t n, int np) {
  CandidateFit c;
  c.ok = f.station.size() == n;
  if (!c.ok) c.note = f.termination;
  for (const auto& s : f.station) {
    std::vector<double> p{s.a_deg};
    if (np == 2) p.push_back(s.b_deg);
    c.params.push_back(p);
  }
  return c;
}

/// The hard-iron correction of a field (nT) at H (nT), with its harmonics'
/// covariance from the field's where with_sigmas; not ok without a field or
/// where it reaches H.
ModelCorrection fieldCorrection(const StationHardIronField& f, double H, bool with_sigmas) {
  ModelCorrection c;
  c.model = kHardIron;
  if (!f.ok || !(H > 0)) return c;
  CardEstimate e;
  e.p = {0, f.bf_nT, f.br_nT, 0, 0};
  e.cov.fill(0);
  e.cov_ok = with_sigmas && std::isfinite(f.bf_sd_nT) && std::isfinite(f.br_sd_nT) &&
             std::isfinite(f.rho);
  e.cov[6] = f.bf_sd_nT * f.bf_sd_nT;
  e.cov[12] = f.br_sd_nT * f.br_sd_nT;
  e.cov[7] = e.cov[11] = f.rho * f.bf_sd_nT * f.br_sd_nT;
  auto model = [&](const std::array<double, 5>& p) { return HeadingModel::hardIron(p[1], p[2], H); };
  if (!model(e.p).valid()) return c;
  return fromHarmonics(kHardIron, model(e.p), correctionHarmonics(model, e));
}

/// A dual-head station's up head's own sinusoid (up_joint); false where it
/// has none.
bool upHeadSinusoid(const StationResult& st, HeadingModel* model) {
  if (!st.has_up_joint || !std::isfinite(st.up_joint.a_deg) || !std::isfinite(st.up_joint.b_deg))
    return false;
  *model = HeadingModel::sinusoid(st.up_joint.a_deg, st.up_joint.b_deg);
  return true;
}

}  // namespace

ModelCorrection stationCorrection(const CruiseResult& R, const StationResult& st,
                                  const std::string& name, bool with_sigmas) {
  ModelCorrection c;
  c.model = name;
  if (!st.in_joint) return c;
  if (name == kConstant) {
    const JointStationFit& f = st.joint_constant;
    c.ok = std::isfinite(f.a_deg);  // NaN: not identifiable there (its note says why)
    c.heading = HeadingModel::constant(f.a_deg);
    c.const_deg = f.a_deg;
    c.const_sd_deg = f.sa_deg;
    c.a_deg = c.b_deg = c.a2_deg = c.b2_deg = 0;  // the model has no harmonics
    // how far the compass's own are from zero: 0 +- 0 of the model's own,
    // widened by the model error of the others (addModelError); unknown
    // (NaN) where no heading-dependent model is identifiable at the station
    // (the joint sinusoid's note says why), not 0
    const double own = std::isfinite(st.joint.a_deg) ? 0.0 : NAN;
    c.sa_deg = c.sb_deg = c.a2_sd_deg = c.b2_sd_deg = own;
    return c;
  }
  if (name == kSinusoid) {
    const JointStationFit& f = st.joint;
    c.ok = std::isfinite(f.a_deg) && std::isfinite(f.b_deg);  // NaN: not identifiable there
    c.heading = HeadingModel::sinusoid(f.a_deg, f.b_deg);
    c.const_deg = c.a2_deg = c.b2_deg = 0;
    c.const_sd_deg = c.a2_sd_deg = c.b2_sd_deg = 0;
    c.a_deg = f.a_deg;
    c.b_deg = f.b_deg;
    c.sa_deg = f.sa_deg;
    c.sb_deg = f.sb_deg;
    c.rho = f.rho;
    // each head by its own sinusoid, as the joint row turns them
    c.per_head = upHeadSinusoid(st, &c.up_heading);
    return c;
  }
  if (!(st.H_nT > 0) && name != cardKindName(CardKind::kFiveTerm)) return c;
  const double H = st.H_nT;
  if (name == kHardIron) return fieldCorrection(stationHardIronField(R, st), H, with_sigmas);
  for (CardKind kind : {CardKind::kPhysical, CardKind::kFiveTerm}) {
    if (name != cardKindName(kind)) continue;
    const bool physical = kind == CardKind::kPhysical;
    const int k = physical ? st.card_index : st.five_term_index;
    const DeviationCardFit& f = physical ? R.choice.card : R.choice.five_term;
    if (k < 0 || k >= static_cast<int>(f.station.size())) return c;
    auto model = [&](const std::array<double, 5>& p) { return cardModel(kind, p, H); };
    CardEstimate e = f.station[k];
    e.cov_ok = e.cov_ok && with_sigmas;
    if (!model(e.p).valid()) return c;
    return fromHarmonics(name, model(e.p), correctionHarmonics(model, e));
  }
  return c;
}

std::string cardSegmentNote(const DeviationCardFit& f, int g) {
  const std::string own = g >= 0 && g < static_cast<int>(f.segment.size()) ? f.segment[g].note : "";
  return own.empty() && f.walk_done ? notIdentifiableIn(f.walk.segment_step, g) : own;
}

namespace {

/// Fewest stations in the joint fit for the card fits and the model choice.
constexpr std::size_t kMinStationsForModelChoice = 10;

/// Every segment's recommendation the joint sinusoid (too few stations).
void recommendSinusoid(CruiseResult& R, int nseg, const std::vector<StationResult*>& who) {
  ModelChoice& C = R.choice;
  C.recommended.assign(nseg, kSinusoid);
  C.recommended_converged = converged(R, kSinusoid, 0);
  // the joint constant where the sinusoid is not identifiable (said)
  for (int g = 0; g < nseg; ++g) {
    if (!sinusoidNotIdentifiable(R, g) || !converged(R, kConstant, g)) continue;
    C.recommended[g] = kConstant;
    C.note += "; segment " + R.config.segmentName(g) +
              ": the joint sinusoid is not identifiable there, the joint constant is recommended";
  }
  for (auto* st : who) {
    const int g = st->segment_index;
    const std::string& name = g >= 0 && g < nseg ? C.recommended[g] : kSinusoid;
    st->best = stationCorrection(R, *st, name);
  }
  C.done = true;
}

}  // namespace

namespace {

/// The stations as the joint fit saw them, and their results.
struct JointStations {
  std::vector<JointStation> js;
  std::vector<StationResult*> who;
  bool all_H = true;  ///< every station has the Earth's field
  /// a station's index by its cast time: refits of subsets start at the
  /// full fit's station values
  std::map<double, std::size_t> by_time;
};

JointStations jointStations(const CruiseConfig& config, CruiseResult& R) {
  JointStations J;
  for (auto& st : R.stations) {
    if (!st.in_joint) continue;
    // the full fits' view, with its heading-oscillation evidence: the
    // refits see what the fits they stand for saw
    JointStation j = stationJointStation(st, config);
    j.H_nT = st.H_nT > 0 ? st.H_nT : 0.0;
    j.headings = st.headings;
    J.all_H = J.all_H && st.H_nT > 0;
    J.js.push_back(j);
    J.who.push_back(&st);
  }
  for (std::size_t m = 0; m < J.js.size(); ++m) J.by_time[J.js[m].time_days] = m;
  return J;
}

/// The physical and the five-term cards on all stations.
void fitFullCards(const CruiseConfig& config, const JointStations& J, int nseg, CruiseResult& R) {
  ModelChoice& C = R.choice;
  const bool physical = config.card.enabled && R.hard_iron_done && J.all_H;
  // the two cards are independent fits: one on each thread
  const std::vector<std::array<double, 5>> physical_start = cardStart(R, CardKind::kPhysical, nseg);
  const std::vector<std::array<double, 5>> five_start = cardStart(R, CardKind::kFiveTerm, nseg);
  parallelFor(2, config.compare.threads, [&](std::size_t i) {
    if (i == 0 && physical)
      C.card = fitDeviationCard(J.js, nseg, CardKind::kPhysical, physical_start, config.card,
                                config.joint);
    if (i == 1 && config.card.enabled)
      C.five_term = fitDeviationCard(J.js, nseg, CardKind::kFiveTerm, five_start, config.card,
                                     config.joint);
  });
  if (physical) {
    C.card_done = true;
    for (std::size_t m = 0; m < J.who.size(); ++m) J.who[m]->card_index = static_cast<int>(m);
  }
  if (config.card.enabled) {
    C.five_term_done = true;
    for (std::size_t m = 0; m < J.who.size(); ++m) J.who[m]->five_term_index = static_cast<int>(m);
  }
  if (config.card.enabled && !physical)
    C.note = "the physical card needs H at every station (a magnetic model) and the hard-iron fit";
}

ModelCandidate constantCandidate(const CruiseConfig& config) {
  return {kConstant,
          [&config](const std::vector<JointStation>& train) {
            JointFitSettings s = config.joint;
            s.start = JointStart::kZero;
            s.heading_oscillation = false;
            return paramsOf(fitJointConstant(train, s), train.size(), 1);
          },
          [](const std::vector<double>& p, double) { return HeadingModel::constant(p[0]); },
          1};
}

ModelCandidate sinusoidCandidate(const CruiseConfig& config) {
  return {kSinusoid,
          [&config](const std::vector<JointStation>& train) {
            return paramsOf(fitJointSinusoid(train, config.joint), train.size(), 2);
          },
          [](const std::vector<double>& p, double) { return HeadingModel::sinusoid(p[0], p[1]); }};
}

/// The hard-iron walk on a subset, started at the full fit's station fields.
CandidateFit hardIronWalkRefit(const CruiseConfig& config, const JointStations& J,
                               const std::vector<JointStation>& train) {
  std::vector<HardIronWalkStation> hs;
  for (const auto& j : train) {
    const StationResult& st = *J.who[J.by_time.at(j.time_days)];
    // where the full walk's solve ended, also where its field is reported
    // not identifiable (at the edge of its domain)
    HardIronWalkStation h{j.segment, j.time_days, j.casts, j.H_nT, st.hard_iron_walk_end_bf_nT,
                          st.hard_iron_walk_end_br_nT};
    h.has_oscillation = j.has_oscillation;
    h.osc_a_deg = j.osc_a_deg;
    h.osc_b_deg = j.osc_b_deg;
    for (int i = 0; i < 3; ++i) h.osc_info[i] = j.osc_info[i];
    h.headings = j.headings;
    hs.push_back(h);
  }
  HardIronWalkSettings settings = config.hard_iron_walk;
  settings.edge_not_identifiable = false;  // the refits' predictions are scored where they end
  const HardIronWalkResult f = fitHardIronWalk(hs, settings);
  CandidateFit c;
  c.ok = f.station.size() == train.size();
  if (!c.ok) c.note = f.termination;
  for (const auto& w : f.station) c.params.push_back({w.bf_nT, w.br_nT});
  return c;
}

/// One hard-iron field per segment on a subset, started at the full fit's.
CandidateFit hardIronSegmentRefit(const CruiseConfig& config, const CruiseResult& R, int nseg,
                                  const std::vector<JointStation>& train) {
  CandidateFit c;
  std::vector<HardIronStation> hs;
  for (const auto& j : train) hs.push_back({j.segment, j.H_nT, j.casts, j.headings});
  std::vector<double> sbf(nseg), sbr(nseg);
  for (int g = 0; g < nseg; ++g) {
    sbf[g] = R.hard_iron.segment[g].bf_nT;
    sbr[g] = R.hard_iron.segment[g].br_nT;
  }
  const HardIronFitResult f = fitHardIron(hs, nseg, sbf, sbr, config.hard_iron);
  c.ok = true;
  for (const auto& j : train)
    c.params.push_back({f.segment[j.segment].bf_nT, f.segment[j.segment].br_nT});
  return c;
}

ModelCandidate hardIronCandidate(const CruiseConfig& config, const CruiseResult& R,
                                 const JointStations& J, int nseg) {
  return {kHardIron,
          [&config, &R, &J, nseg](const std::vector<JointStation>& train) {
            return config.hardIronWalkEnabled() ? hardIronWalkRefit(config, J, train)
                                                : hardIronSegmentRefit(config, R, nseg, train);
          },
          [](const std::vector<double>& p, double H) {
            return HeadingModel::hardIron(p[0], p[1], H);
          }};
}

/// A card's walk on a subset, started at the full fit's station cards.
ModelCandidate cardCandidate(const CruiseConfig& config, const JointStations& J, CardKind kind,
                             const DeviationCardFit& full) {
  return {cardKindName(kind),
          [&config, &J, &full, kind](const std::vector<JointStation>& train) {
            std::vector<std::array<double, 5>> start;
            for (const auto& j : train) start.push_back(full.station[J.by_time.at(j.time_days)].p);
            const DeviationCardFit f =
                fitDeviationCardWalk(train, kind, start, config.card, config.joint);
            CandidateFit c;
            c.ok = f.station.size() == train.size();
            for (const auto& e : f.station) c.params.emplace_back(e.p.begin(), e.p.end());
            return c;
          },
          [kind](const std::vector<double>& p, double H) {
            return cardModel(kind, {p[0], p[1], p[2], p[3], p[4]}, H);
          },
          5};
}

/// The candidates, each to be refitted without one fold at a time.
std::vector<ModelCandidate> modelCandidates(const CruiseConfig& config, const CruiseResult& R,
                                            const JointStations& J, int nseg) {
  const ModelChoice& C = R.choice;
  std::vector<ModelCandidate> cand;
  cand.push_back(constantCandidate(config));
  cand.push_back(sinusoidCandidate(config));
  if (R.hard_iron_done && J.all_H) cand.push_back(hardIronCandidate(config, R, J, nseg));
  if (C.card_done) cand.push_back(cardCandidate(config, J, CardKind::kPhysical, C.card));
  if (C.five_term_done) cand.push_back(cardCandidate(config, J, CardKind::kFiveTerm, C.five_term));
  return cand;
}

/// A first harmonic (a, b) with its covariance [saa, sab, sbb] (deg, deg^2).
struct Harmonic1 {
  double a = NAN, b = NAN, c[3] = {NAN, NAN, NAN};
  bool exact = false;  ///< no estimate: a value by construction (the constant's zero)
  bool finite() const {
    return std::isfinite(a) && std::isfinite(b) && std::isfinite(c[0]) && std::isfinite(c[1]) &&
           std::isfinite(c[2]);
  }
};

Harmonic1 harmonicOf(const ModelCorrection& m) {
  Harmonic1 h;
  if (!m.ok) return h;
  h.a = m.a_deg;
  h.b = m.b_deg;
  const double r = std::isfinite(m.rho) ? m.rho : 0.0;
  h.c[0] = m.sa_deg * m.sa_deg;
  h.c[1] = r * m.sa_deg * m.sb_deg;
  h.c[2] = m.sb_deg * m.sb_deg;
  return h;
}

/// The positive part of a symmetric 2x2 [m00, m01, m11]: its negative
/// eigenvalues dropped.
std::array<double, 3> positivePart(const std::array<double, 3>& m) {
  const double m00 = m[0], m01 = m[1], m11 = m[2];
  // eigen-decomposition of the symmetric 2x2, negative eigenvalues dropped
  const double tr = 0.5 * (m00 + m11), det = m00 * m11 - m01 * m01;
  const double disc = std::sqrt(std::max(0.0, tr * tr - det));
  std::array<double, 3> out{0, 0, 0};
  for (double l : {tr + disc, tr - disc}) {
    if (!(l > 0)) continue;
    // eigenvector of l
    double vx = m01, vy = l - m00;
    if (std::hypot(vx, vy) < 1e-12 * (std::fabs(l) + 1)) {
      vx = l - m11;
      vy = m01;
    }
    const double nrm = std::hypot(vx, vy);
    if (!(nrm > 0)) {  // m is l times the identity
      out[0] += l;
      out[2] += l;
      continue;
    }
    vx /= nrm;
    vy /= nrm;
    out[0] += l * vx * vx;
    out[1] += l * vx * vy;
    out[2] += l * vy * vy;
  }
  return out;
}

/// A joint fit's first harmonic (the up head's own sinusoid, up_joint).
Harmonic1 harmonicOf(const JointStationFit& f) {
  ModelCorrection m;
  m.ok = std::isfinite(f.a_deg) && std::isfinite(f.b_deg);
  m.a_deg = f.a_deg;
  m.b_deg = f.b_deg;
  m.sa_deg = f.sa_deg;
  m.sb_deg = f.sb_deg;
  m.rho = f.rho;
  return harmonicOf(m);
}

/// The model-error samples of each segment: the positive part of their
/// mean (docs/design.md §12.1).
struct SegmentMeans {
  std::vector<std::array<double, 3>> sum;
  std::vector<int> n;
  explicit SegmentMeans(std::size_t segments) : sum(segments, {0, 0, 0}), n(segments, 0) {}
  void add(int g, const std::array<double, 3>& e) {
    for (int j = 0; j < 3; ++j) sum[g][j] += e[j];
    ++n[g];
  }
  std::array<double, 3> at(int g) const {
    if (n[g] == 0) return {0, 0, 0};
    return positivePart({sum[g][0] / n[g], sum[g][1] / n[g], sum[g][2] / n[g]});
  }
};

/// A sample of the model error of estimate x seen from another model's
/// estimate y of the same first harmonic (docs/design.md §12.1):
/// d d^T - Var(d), d = y - x, as [saa, sab, sbb] (what of the disagreement
/// the two estimates' scatter does not explain); signed, so that where the
/// two differ by noise alone the samples of a segment average out
/// (positivePart of the mean, addModelError).  Both are fitted to the same
/// data, so Var(d) = C_x + C_y - 2 C_xy, and with x the efficient one where
/// both models hold, C_xy = C_x (Hausman's), Var(d) = C_y - C_x, its
/// positive part (the variance of Hausman's difference).  Until 2026-12-24
/// it was C_y: the samples' expectation was then the squared bias minus
/// C_x, and a bias as large as x's own sigma left no sample.  Where y is
/// exact (the constant's first harmonic, zero, no covariance: no
/// estimate), Var(d) = C_x, x's scatter about it.
std::array<double, 3> modelErrorFrom(const Harmonic1& x, const Harmonic1& y) {
  const double da = y.a - x.a, db = y.b - x.b;
  const std::array<double, 3> var =
      y.exact ? std::array<double, 3>{x.c[0], x.c[1], x.c[2]}
            : positivePart({y.c[0] - x.c[0], y.c[1] - x.c[1], y.c[2] - x.c[2]});
  return {da * da - var[0], da * db - var[1], db * db - var[2]};
}

/// The second moment of another model's estimate y about x, d d^T + C_y
/// (d = y - x), as [saa, sab, sbb]: the model error of an x with no
/// covariance of its own (the constant's first harmonic, zero by
/// construction), whose truth is known only as y knows it (docs/design.md
/// §12.1).
std::array<double, 3> secondMomentAbout(const Harmonic1& x, const Harmonic1& y) {
  const double da = y.a - x.a, db = y.b - x.b;
  return {da * da + y.c[0], da * db + y.c[1], db * db + y.c[2]};
}

/// Widen a first harmonic's sigmas by the model error E = [saa, sab, sbb].
void widen(const std::array<double, 3>& E, double* a_sd, double* b_sd, double* rho) {
  const double r = std::isfinite(*rho) ? *rho : 0.0;
  const double c00 = *a_sd * *a_sd + E[0], c11 = *b_sd * *b_sd + E[2];
  const double c01 = r * *a_sd * *b_sd + E[1];
  *a_sd = std::sqrt(c00);
  *b_sd = std::sqrt(c11);
  *rho = c01 / (*a_sd * *b_sd);
}

/// The same for the joint sinusoid's station fit: its covariance, sigmas,
/// and amplitude and phase sigmas (setAmplitudeAndPhase, as the fit gives
/// them); *note (the station's joint_note) gets the fit's note where the
/// widened amplitude is within its uncertainty.
void widenJoint(const std::array<double, 3>& E, JointStationFit* f, std::string* note) {
  if (E[0] == 0 && E[1] == 0 && E[2] == 0) return;
  widen(E, &f->sa_deg, &f->sb_deg, &f->rho);
  const double c00 = f->sa_deg * f->sa_deg, c11 = f->sb_deg * f->sb_deg;
  const double c01 = f->rho * f->sa_deg * f->sb_deg;
  if (f->cov.size() == 4) f->cov = {c00, c01, c01, c11};
  const double C[4] = {c00, c01, c01, c11};
  const std::string before = f->covariance_note;
  setAmplitudeAndPhase(C, f);
  if (f->covariance_note != before && note->empty())
    *note = f->covariance_note + " (with the model error)";
}

/// Standard errors of the cross-validated difference within which a model
/// is not rejected, for the model error (docs/design.md §12.1), on a large
/// segment; on a small one the Student t point of its stations.
constexpr double kNotRejectedSe = 2.0;

/// The models the cross-validation does not reject in a segment: the
/// heading-dependent candidates whose score is within kNotRejectedSe
/// standard errors of the lowest, or t_{n-1}(0.975) of them where the
/// standard error rests on n < 60 stations' differences (3.18 at n = 4:
/// with 2, a 4-station KVH segment rejected both heading-dependent models
/// at 3 SE and its recommended constant claimed a first harmonic of
/// 0 +- 0, the truth 3 deg off; 18-station kn9710, seed 1042).
std::vector<std::string> notRejected(const SegmentComparison& sc) {
  std::vector<std::string> out;
  for (const ModelScore& m : sc.score) {
    if (!m.ok || m.model == kConstant) continue;
    const double se = std::isfinite(m.delta_se) ? m.delta_se : 0.0;
    const double limit = std::max(kNotRejectedSe, studentT975(m.stations - 1));
    if (m.delta <= limit * se) out.push_back(m.model);
  }
  return out;
}

/// Does the cross-validation score the constant below the sinusoid in a
/// segment?  There the sinusoid's first harmonic is more than the data
/// support: kiting casts with a mounting offset give it the offset at their
/// heading (the 4-station KVH-second of the 18-station soft-iron cruise),
/// and the constant's first harmonic, zero, is a model-error sample of the
/// joint sinusoid (docs/design.md §12.1).  Not where the constant is merely
/// not rejected: on 8 stations t_7 keeps it at differences of 2 SE, and its
/// sample, the whole first harmonic, would widen every small cruise's
/// ellipses by the correction itself.
bool constantPreferred(const SegmentComparison& sc) {
  double constant = NAN, sinusoid = NAN;
  for (const ModelScore& m : sc.score) {
    if (!m.ok) continue;
    if (m.model == kConstant) constant = m.delta;
    if (m.model == kSinusoid) sinusoid = m.delta;
  }
  return constant < sinusoid;  // (false where either is missing: NaN)
}

/// The constant's first harmonic: zero, with no covariance.
Harmonic1 exactZero() {
  Harmonic1 h;
  h.a = h.b = 0;
  h.c[0] = h.c[1] = h.c[2] = 0;
  h.exact = true;
  return h;
}

/// A station's model errors [saa, sab, sbb] (deg^2) of the joint sinusoid's
/// and of the recommended model's first harmonic, seen from the other
/// models the data do not reject (the mean of modelErrorFrom over them;
/// for the joint sinusoid also the constant where it is preferred,
/// constantPreferred).
struct StationModelError {
  std::array<double, 3> joint{0, 0, 0}, recommended{0, 0, 0};
};

StationModelError stationModelError(const CruiseResult& R, const SegmentComparison& sc,
                                    const StationResult& st) {
  // each model's first harmonic at the station once (a card's costs 11
  // quadratures of its correction, correctionHarmonics)
  std::vector<std::pair<std::string, Harmonic1>> others;
  for (const std::string& name : notRejected(sc))
    others.emplace_back(name, harmonicOf(stationCorrection(R, st, name)));
  auto errorOf = [&](const Harmonic1& x, const std::string& own) {
    std::array<double, 3> E{0, 0, 0};
    int n = 0;
    for (const auto& [name, y] : others) {
      if (name == own) continue;
      if (!y.finite()) continue;
      const auto e = own == kConstant ? secondMomentAbout(x, y) : modelErrorFrom(x, y);
      for (int i = 0; i < 3; ++i) E[i] += e[i];
      ++n;
    }
    if (n > 0)
      for (double& v : E) v /= n;
    return E;
  };
  StationModelError out;
  auto sinusoid = std::find_if(others.begin(), others.end(),
                               [](const auto& o) { return o.first == kSinusoid; });
  const Harmonic1 joint = sinusoid != others.end()
                              ? sinusoid->second
                              : harmonicOf(stationCorrection(R, st, kSinusoid));
  if (joint.finite()) {
    // the constant too where the data prefer it to the sinusoid (its first
    // harmonic zero, exactly, with no covariance of its own)
    const bool preferred = constantPreferred(sc);
    if (preferred) others.emplace_back(kConstant, exactZero());
    out.joint = errorOf(joint, kSinusoid);
    if (preferred) others.pop_back();
  }
  const Harmonic1 rec = harmonicOf(st.best);
  // (the constant's first harmonic is zero by construction, with no
  // covariance of its own: its model error is what the others know of the
  // first harmonic, their second moment about zero, secondMomentAbout)
  if (st.best.ok && rec.finite()) out.recommended = errorOf(rec, st.best.model);
  return out;
}

/// The model error of the joint sinusoid's and the recommended model's first
/// harmonic (docs/design.md §12.1): per segment the positive part of the mean
/// over its stations of stationModelError (a variance of the model error,
/// not each station's own realised disagreement, which would put every
/// station inside by construction; the positive part of the mean, not the
/// mean of positive parts, which grows with the noise alone), added to each
/// station's covariance.
void addModelError(const CruiseResult& R, const std::vector<StationResult*>& who,
                   const std::vector<SegmentComparison>& comparison, int threads) {
  std::vector<StationModelError> each(who.size());
  auto counted = [&](std::size_t i) {
    const int g = who[i]->segment_index;
    return g >= 0 && g < static_cast<int>(comparison.size()) && who[i]->best.ok;
  };
  // each station's samples on the threads, summed in station order (the
  // sums do not depend on the number of threads)
  parallelFor(who.size(), threads, [&](std::size_t i) {
    if (counted(i)) each[i] = stationModelError(R, comparison[who[i]->segment_index], *who[i]);
  });
  SegmentMeans joint(comparison.size()), rec(comparison.size());
  for (std::size_t i = 0; i < who.size(); ++i) {
    if (!counted(i)) continue;
    joint.add(who[i]->segment_index, each[i].joint);
    rec.add(who[i]->segment_index, each[i].recommended);
  }
  for (std::size_t i = 0; i < who.size(); ++i) {
    if (!counted(i)) continue;
    StationResult* st = who[i];
    const int g = st->segment_index;
    if (std::isfinite(st->joint.sa_deg)) widenJoint(joint.at(g), &st->joint, &st->joint_note);
    if (st->best.model == kSinusoid) {
      st->best.sa_deg = st->joint.sa_deg;
      st->best.sb_deg = st->joint.sb_deg;
      st->best.rho = st->joint.rho;
    } else if (std::isfinite(st->best.sa_deg)) {
      widen(rec.at(g), &st->best.sa_deg, &st->best.sb_deg, &st->best.rho);
    }
  }
}

/// The model error of the up head's own sinusoid where the heads are
/// fitted separately (docs/design.md §12.1, "The up head's sinusoid"): the
/// model choice has no candidates per head, so its one other model is the
/// up head's hard-iron field of the two-head physical fit, one per segment
/// (it aliases a kiting cast's higher harmonics less than a walk that moves
/// station by station).  Per segment the positive part of the mean of the
/// stations' samples (modelErrorFrom), added to each station's up_joint.
void addUpHeadModelError(const CruiseResult& R, const std::vector<StationResult*>& who) {
  const int nseg = R.config.segmentCount();
  auto sample = [&](const StationResult& st, std::array<double, 3>* e) {
    const int g = st.segment_index;
    if (!st.has_up_joint || g < 0 || g >= nseg || !std::isfinite(st.up_joint.sa_deg)) return false;
    const Harmonic1 x = harmonicOf(st.up_joint);
    const Harmonic1 y = harmonicOf(fieldCorrection(stationUpHardIronField(R, st), st.H_nT, true));
    if (!x.finite() || !y.finite()) return false;
    *e = modelErrorFrom(x, y);
    return true;
  };
  SegmentMeans means(nseg);
  std::vector<bool> counted(who.size(), false);
  for (std::size_t i = 0; i < who.size(); ++i) {
    std::array<double, 3> e{0, 0, 0};
    counted[i] = sample(*who[i], &e);
    if (counted[i]) means.add(who[i]->segment_index, e);
  }
  for (std::size_t i = 0; i < who.size(); ++i) {
    std::string note;  // (the up head's covariance note is its fit's own)
    if (counted[i]) widenJoint(means.at(who[i]->segment_index), &who[i]->up_joint, &note);
  }
}

/// A dual-head run whose heads are fitted separately: where the
/// recommended model has no fit per head (the constant, the cards: fitted
/// to both heads as one compass), the up head is turned by its own sinusoid
/// (up_joint), as `compasscal apply` does; said as a warning per segment.
void upHeadOwnSinusoid(const std::vector<StationResult*>& who, CruiseResult& R) {
  std::vector<bool> said(R.choice.recommended.size(), false);
  for (auto* st : who) {
    const int g = st->segment_index;
    if (!st->best.ok || st->best.per_head || !upHeadSinusoid(*st, &st->best.up_heading)) continue;
    st->best.per_head = true;
    if (said[g]) continue;
    said[g] = true;
    R.warnings.push_back("segment " + R.config.segmentName(g) + ": the recommended model " +
                         R.choice.recommended[g] +
                         " has no fit per head; it turns the down head, and the up head is "
                         "turned by its own sinusoid (up_joint_*), as compasscal apply does");
  }
}

/// A station where the recommended model has a correction but no
/// uncertainty (a hard-iron field at the edge of its domain, |b| -> H, where
/// the harmonics' derivatives do not exist): the joint sinusoid is its
/// correction instead (best_model says so), with a warning in the station's
/// outputs and the run's, rather than a best_* row with sigma NaN.
void sinusoidWhereNoSigma(CruiseResult& R, StationResult* st) {
  std::string why = "its uncertainty is not computable there";
  if (st->best.model == kHardIron) {
    const StationHardIronField f = stationHardIronField(R, *st);
    if (f.ok && st->H_nT > 0) {
      char ratio[32];
      std::snprintf(ratio, sizeof ratio, "%.5f", std::hypot(f.bf_nT, f.br_nT) / st->H_nT);
      why = std::string("its field is ") + ratio +
            " of the horizontal field there, at the edge of the model's domain |b| < H, where "
            "its uncertainty is not computable";
    }
  }
  const std::string text = "station " + std::to_string(st->number) + ": the recommended " +
                           st->best.model + " has no uncertainty (" + why +
                           "): the joint sinusoid is the station's recommended correction";
  st->warnings.push_back(text);
  R.warnings.push_back(text);
  st->best = stationCorrection(R, *st, kSinusoid);
}

/// Is the hard-iron model not identifiable in segment g: its walk (or,
/// without one, its segment's field) says so (e.g. the field at the edge of
/// its domain)?
bool hardIronNotIdentifiable(const CruiseResult& R, int g) {
  if (!R.hard_iron_walk.station.empty())
    return !notIdentifiableIn(R.hard_iron_walk.segment_step, g).empty();
  return g >= 0 && g < static_cast<int>(R.hard_iron.segment.size()) &&
         R.hard_iron.segment[g].note.rfind("not identifiable", 0) == 0;
}

/// Why a candidate has no fit in segment g ("" where it has one or none is
/// known): the card's per-segment note, or the walk's "not identifiable".
std::string whyNotFitted(const CruiseResult& R, const std::string& model, int g) {
  if (model == cardKindName(CardKind::kPhysical)) return cardSegmentNote(R.choice.card, g);
  if (model == cardKindName(CardKind::kFiveTerm)) return cardSegmentNote(R.choice.five_term, g);
  if (model == kHardIron) return notIdentifiableIn(R.hard_iron_walk.segment_step, g);
  if (model == kSinusoid) return notIdentifiableIn(R.joint.segment_step, g);
  return "";
}

/// Why each candidate may not be recommended in each segment although it is
/// compared (ModelCandidate::set_aside), and why it has no fit there at all
/// (ModelCandidate::not_fitted, said in its score): its full-data fit did not converge
/// for the segment ("not converged": notConvergedIn), or the model is not identifiable in the
/// segment ("not identifiable": the hard iron's field at the edge of its
/// domain, the sinusoid seen too little); the rule then chooses among the
/// others (docs/design.md §12).
void setAsideWhereUnusable(const CruiseResult& R, int nseg, std::vector<ModelCandidate>& cand) {
  for (ModelCandidate& c : cand) {
    c.set_aside.assign(nseg, "");
    c.not_fitted.assign(nseg, "");
    for (int g = 0; g < nseg; ++g) {
      c.not_fitted[g] = whyNotFitted(R, c.name, g);  // said where no station is scored
      const bool unidentified = (c.name == kHardIron && hardIronNotIdentifiable(R, g)) ||
                                (c.name == kSinusoid && sinusoidNotIdentifiable(R, g));
      if (!converged(R, c.name, g)) c.set_aside[g] = "not converged";
      else if (unidentified) c.set_aside[g] = "not identifiable";
    }
  }
}

/// The note of a segment whose rule's choice was set aside.
std::string setAsideNote(const CruiseResult& R, const std::vector<ModelCandidate>& cand,
                         const SegmentComparison& sc) {
  const std::string& name = cand[sc.set_aside].name;
  // (which solve: one over every segment is not this segment's own failure)
  const std::string why = sc.set_aside_why == "not converged"
                              ? "'s fit did not converge (" +
                                    notConvergedIn(R, name, sc.segment) +
                                    "), so it is set aside in segment "
                              : " is not identifiable in segment ";
  return name + why + R.config.segmentName(sc.segment) + ": the rule chose among the others, " +
         cand[sc.best].name + " is recommended there";
}


/// Did a heading-dependent candidate (any but the constant) score stations
/// of the segment?
bool headingDependentScored(const SegmentComparison& sc) {
  for (const ModelScore& m : sc.score)
    if (m.model != kConstant && m.ok && m.stations > 0) return true;
  return false;
}

/// A segment without a cross-validated choice (`why` says so, naming it):
/// a prior choice, said.  The physical model (the hard-iron walk: a spurious
/// field against the Earth's H, the paper's Fig. 20) where it is a
/// candidate, serves the segment's stations, and is identifiable and
/// converged there; else the joint sinusoid;
/// the constant where the sinusoid is not identifiable there (its first
/// harmonic's sigma then unknown).  Each carries its own ellipse.
void recommendUncompared(CruiseResult& R, const std::vector<ModelCandidate>& cand, int g,
                         const std::string& why) {
  ModelChoice& C = R.choice;
  const bool candidate = std::any_of(cand.begin(), cand.end(),
                                     [](const ModelCandidate& c) { return c.name == kHardIron; });
  // the walk, whose sigma grows away from the stations that inform it (not
  // one field per segment, which would carry one spinning station's sigma
  // to every station of the segment); identifiable there by its own steps
  const bool hard_iron = candidate && hardIronFitsServing(R, g).walk &&
                         !hardIronNotIdentifiable(R, g) && converged(R, kHardIron, g);
  const bool sinusoid = !sinusoidNotIdentifiable(R, g);
  const std::string name = hard_iron ? kHardIron : sinusoid ? kSinusoid : kConstant;
  if (!converged(R, name, g)) return;
  C.recommended[g] = name;
  C.note += (C.note.empty() ? "" : "; ") + why + ": " +
            (hard_iron  ? "the physical model (hard_iron) is recommended there, as a prior "
                          "choice"
             : sinusoid ? "the joint sinusoid is recommended there"
                        : "the joint sinusoid is not identifiable there, the joint constant "
                          "is recommended");
}

/// Each segment's recommendation from the comparison, and each station's
/// correction under it.
void recommend(const CruiseConfig& config, const std::vector<ModelCandidate>& cand, int nseg,
               const JointStations& J, CruiseResult& R) {
  ModelChoice& C = R.choice;
  C.recommended.assign(nseg, "");
  C.set_aside.assign(nseg, "");
  for (int g = 0; g < nseg; ++g) {
    const SegmentComparison& sc = C.comparison[g];
    // only the constant scored: nothing tested its claim of no heading
    // dependence (its first harmonic 0 with no sigma from any other model:
    // a zero-size ellipse, 25 deg off, on the 18-station kn9710 without
    // SADCP until 2026-12-24), so as where nothing could be scored
    const bool constant_alone = sc.best >= 0 && cand[sc.best].name == kConstant &&
                                !headingDependentScored(sc);
    if (sc.best < 0 || constant_alone) {
      const std::string& seg = R.config.segmentName(g);
      recommendUncompared(R, cand, g,
                          constant_alone
                              ? "segment " + seg + " could be cross-validated only with the "
                                                   "constant (no heading-dependent model scored "
                                                   "a station there)"
                              : "no station of segment " + seg + " could be cross-validated");
      continue;
    }
    C.recommended[g] = cand[sc.best].name;
    if (sc.set_aside < 0) continue;
    C.set_aside[g] = sc.set_aside_why;
    C.note += (C.note.empty() ? "" : "; ") + setAsideNote(R, cand, sc);
  }
  // each station's correction under its segment's choice on the threads,
  // what it does where that fails in station order (warnings)
  parallelFor(J.who.size(), config.compare.threads, [&](std::size_t i) {
    StationResult* st = J.who[i];
    const std::string& name = C.recommended[st->segment_index];
    if (!name.empty()) st->best = stationCorrection(R, *st, name);
  });
  for (auto* st : J.who) {
    const std::string& name = C.recommended[st->segment_index];
    if (name.empty()) continue;
    if (!st->best.ok) st->best = stationCorrection(R, *st, kSinusoid);  // a station it cannot serve
    else if (!std::isfinite(st->best.sa_deg) && name != kSinusoid && name != kConstant)
      sinusoidWhereNoSigma(R, st);  // (a constant's is NaN only where nothing tells it)
  }
  upHeadOwnSinusoid(J.who, R);
  if (config.compare.enabled) addModelError(R, J.who, C.comparison, config.compare.threads);
  if (config.compare.enabled && fitsHeadsSeparately(config)) addUpHeadModelError(R, J.who);
  for (int g = 0; g < nseg; ++g)
    if (!C.recommended[g].empty() && !converged(R, C.recommended[g], g))
      C.recommended_converged = false;
}

}  // namespace

void chooseModels(const CruiseConfig& config, CruiseResult* result,
                  const ProgressCallback& progress) {
  CruiseResult& R = *result;
  ModelChoice& C = R.choice;
  if (!config.joint_enabled) {
    C.note = "the model choice needs the joint fit (model.joint.enabled)";
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const int nseg = config.segments.empty() ? 1 : static_cast<int>(config.segments.size());
  const JointStations J = jointStations(config, R);
  if (J.js.empty()) {
    C.note = "no station entered the joint fit";
    return;
  }
  // Too few stations for five card parameters per segment and a k-fold
  // cross-validation over stations: the joint sinusoid is recommended, said
  // in the note (docs/design.md §12).
  const std::size_t min_stations = std::max<std::size_t>(
      kMinStationsForModelChoice, 2 * static_cast<std::size_t>(config.compare.folds));
  // without SADCP anywhere, the held-out stations' oscillation evidence is scored
  ComparisonSettings compare = config.compare;
  if (std::none_of(J.js.begin(), J.js.end(), [](const JointStation& j) { return !j.casts.empty(); }))
    compare.scored_on = HeldOutEvidence::kOscillation;
  const bool any_scored = std::any_of(J.js.begin(), J.js.end(), [&](const JointStation& j) {
    return compare.scored_on == HeldOutEvidence::kSadcp || j.has_oscillation;
  });
  if (!any_scored) {
    C.note = "no station has SADCP or the heading-oscillation evidence, which the "
             "cross-validation scores: the joint sinusoid is recommended";
    recommendSinusoid(R, nseg, J.who);
    C.seconds = seconds();
    return;
  }
  C.scored_on = compare.scored_on;
  if (J.js.size() < min_stations) {
    C.note = "too few stations for the card fits and the cross-validated model choice (" +
             std::to_string(J.js.size()) + " in the joint fit, at least " +
             std::to_string(min_stations) + " needed): the joint sinusoid is recommended";
    recommendSinusoid(R, nseg, J.who);
    C.seconds = seconds();
    return;
  }
  fitFullCards(config, J, nseg, R);
  std::vector<ModelCandidate> cand = modelCandidates(config, R, J, nseg);
  setAsideWhereUnusable(R, nseg, cand);
  for (const auto& c : cand) C.candidates.push_back(c.name);
  if (config.compare.enabled) {
    RefitProgress refitted;
    if (progress)
      refitted = [&progress](int done, int total) {
        progress({"model choice", done, total, "refits"});
      };
    C.comparison = compareModels(J.js, nseg, cand, compare, refitted);
  } else {
    // without the comparison: the sinusoid, as before
    C.comparison.resize(nseg);
    for (int g = 0; g < nseg; ++g) {
      C.comparison[g].segment = g;
      C.comparison[g].best = 1;
    }
  }
  recommend(config, cand, nseg, J, R);
  C.done = true;
  C.seconds = seconds();
}

std::string formatModelComparison(const CruiseResult& R) {
  const ModelChoice& C = R.choice;
  std::ostringstream o;
  if (!C.done) {
    o << "model choice: not made (" << C.note << ")\n";
    return o.str();
  }
  if (C.comparison.empty()) {
    o << "model choice: " << C.note << "\n";
    return o.str();
  }
  if (!R.config.compare.enabled) {  // no scores to print (they read as empty segments)
    o << "Model choice: not compared (model.compare.enabled: false); recommended:";
    for (std::size_t g = 0; g < C.recommended.size(); ++g)
      o << (g ? ", " : " ") << R.config.segmentName(static_cast<int>(g)) << " "
        << C.recommended[g];
    o << "\n";
    return o.str();
  }
  o << "Model choice (" << R.config.compare.folds << "-fold cross-validation over stations of ";
  if (C.scored_on == HeldOutEvidence::kOscillation)
    o << "the heading-oscillation evidence's misfit (no SADCP), Huber " << kOscillationScoreSigmas
      << " sigmas";
  else
    o << "the virtual-cast misfit, Huber " << R.config.compare.loss_scale_cm_s << " cm/s";
  o << "; lower is better; "
    << (R.config.compare.rule == ChoiceRule::kOneStandardError
            ? "recommended: the simplest model within one standard error of the lowest"
            : "recommended: the lowest")
    << ", among the models with >= 2 stations per parameter"
    << ")\n";
  for (const auto& sc : C.comparison) {
    const std::string& seg = R.config.segmentName(sc.segment);
    o << "  segment " << seg << ":\n";
    const std::string& rec =
        sc.segment < static_cast<int>(C.recommended.size()) ? C.recommended[sc.segment] : "";
    const std::string why = sc.segment < static_cast<int>(C.set_aside.size())
                                ? C.set_aside[sc.segment] : "";
    const std::string set_aside = "  <- the rule's choice, " + why + " (see the note)";
    for (const auto& m : sc.score) {
      // the rule's choice is set aside where its fit did not converge or is
      // not identifiable (the note says so), and the rule chooses among the
      // rest: the arrow points at what is recommended
      const bool chosen = sc.best >= 0 && &m == &sc.score[sc.best] && sc.set_aside < 0;
      const std::string mark =
          m.model == rec ? (chosen ? "  <- recommended" : "  <- recommended (see the note)")
          : sc.set_aside >= 0 && &m == &sc.score[sc.set_aside] ? set_aside
          : sc.lowest >= 0 && &m == &sc.score[sc.lowest]       ? "  (lowest)"
                                                               : "";
      if (!m.ok) {  // (recommended without a score where nothing else could be: the note says why)
        o << "    " << padded(m.model, 15) << " not compared: " << m.note
          << (m.model == rec ? "  <- recommended (see the note)" : "") << "\n";
        continue;
      }
      char numbers[128], se[16] = "    --";  // (one station: no standard error)
      if (std::isfinite(m.delta_se)) std::snprintf(se, sizeof se, "%6.1f", m.delta_se);
      std::snprintf(numbers, sizeof numbers, " cv %10.1f  delta %8.1f +- %s  (%d stations)",
                    m.cv, m.delta, se, m.stations);
      o << "    " << padded(m.model, 15) << numbers << mark << (m.note.empty() ? "" : "  ")
        << m.note << "\n";
    }
  }
  if (!C.note.empty()) o << "  note: " << C.note << "\n";
  return o.str();
}

}  // namespace compasscal
