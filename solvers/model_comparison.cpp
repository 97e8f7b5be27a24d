#include "compasscal/solvers/model_comparison.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "compasscal/core/parallel_for.h"

namespace compasscal {

namespace {

/// Huber's rho of one virtual cast's misfit |r|^2 (r in sigma units), as
/// the fits' robust loss: r^2 inside the scale k, 2 k |r| - k^2 outside.
double castScore(const VirtualCast& c, const HeadingModel& model, double loss_scale_ms) {
  const Complex v = c.evaluate(model);
  const double e2 = std::norm(v - c.sadcp) / (c.sadcp_sigma * c.sadcp_sigma);
  if (!std::isfinite(e2)) return INFINITY;
  const double k = loss_scale_ms / c.sadcp_sigma;
  return e2 <= k * k ? e2 : 2 * k * std::sqrt(e2) - k * k;
}

/// Huber's rho of a held-out station's oscillation evidence against the
/// model's first harmonic: d^T I d (d the difference, deg; I the evidence's
/// information, 1/deg^2), linear beyond kOscillationScoreSigmas.
double oscillationScore(const JointStation& st, const HeadingModel& model) {
  double a, b;
  firstHarmonic(model, &a, &b);
  const double da = a - st.osc_a_deg, db = b - st.osc_b_deg;
  const double e2 = st.osc_info[0] * da * da + 2 * st.osc_info[1] * da * db +
                    st.osc_info[2] * db * db;
  if (!std::isfinite(e2)) return INFINITY;
  const double k = kOscillationScoreSigmas;
  return e2 <= k * k ? e2 : 2 * k * std::sqrt(std::max(e2, 0.0)) - k * k;
}

/// A held-out station's score under the model, or NaN where it has none of
/// the evidence scored (no SADCP, or no oscillation evidence).  A station
/// without SADCP scored 0 (a sum over no casts) for every model until
/// 2026-12-24.
double heldOutScore(const JointStation& st, const HeadingModel& model,
                    const ComparisonSettings& s) {
  if (s.scored_on == HeldOutEvidence::kOscillation)
    return st.has_oscillation ? oscillationScore(st, model) : NAN;
  if (st.casts.empty()) return NAN;
  double sum = 0;
  for (const auto* v : st.casts) sum += castScore(*v, model, s.loss_scale_cm_s / 100.0);
  return sum;
}

/// The held-out station's parameters: linear in time between its nearest
/// fitted neighbours in the segment (nearest at an end).
bool interpolate(const std::vector<JointStation>& st, const std::vector<int>& fitted_index,
                 const std::vector<std::vector<double>>& params, std::size_t k,
                 std::vector<double>* out) {
  int before = -1, after = -1;
  for (int j = static_cast<int>(k) - 1; j >= 0 && st[j].segment == st[k].segment; --j)
    if (fitted_index[j] >= 0) {
      before = j;
      break;
    }
  for (std::size_t j = k + 1; j < st.size() && st[j].segment == st[k].segment; ++j)
    if (fitted_index[j] >= 0) {
      after = static_cast<int>(j);
      break;
    }
  if (before < 0 && after < 0) return false;
  if (before < 0 || after < 0) {
    *out = params[fitted_index[before >= 0 ? before : after]];
    return true;
  }
  const auto& p0 = params[fitted_index[before]];
  const auto& p1 = params[fitted_index[after]];
  const double t0 = st[before].time_days, t1 = st[after].time_days;
  const double w = t1 > t0 ? (st[k].time_days - t0) / (t1 - t0) : 0.5;
  out->resize(p0.size());
  for (std::size_t i = 0; i < p0.size(); ++i) (*out)[i] = p0[i] + w * (p1[i] - p0[i]);
  return true;
}

/// Fold of each station: its position within its segment, mod K.
std::vector<int> foldsOf(const std::vector<JointStation>& st, int segments, int K) {
  std::vector<int> fold(st.size(), 0), position(segments, 0);
  for (std::size_t k = 0; k < st.size(); ++k)
    if (st[k].segment >= 0 && st[k].segment < segments) fold[k] = position[st[k].segment]++ % K;
  return fold;
}

/// One candidate refitted without one fold: the held-out stations' scores.
struct FoldScore {
  bool fitted = false;  ///< the fold held stations out and was fitted
  bool ok = true;       ///< false: the candidate fails (note says why)
  std::string note;
  std::vector<double> score;  ///< per station of the fold (NaN: not scored)
};

FoldScore scoreFold(const std::vector<JointStation>& st, const std::vector<int>& fold, int f,
                    const ModelCandidate& candidate, const ComparisonSettings& s) {
  const std::size_t n = st.size();
  FoldScore out;
  std::vector<JointStation> train;
  std::vector<int> fitted_index(n, -1);
  bool any_held = false;
  for (std::size_t k = 0; k < n; ++k) {
    if (fold[k] == f) {
      any_held = true;
      continue;
    }
    fitted_index[k] = static_cast<int>(train.size());
    train.push_back(st[k]);
  }
  if (!any_held) return out;
  out.fitted = true;
  if (train.empty()) {
    out.ok = false;
    out.note = "too few stations for cross-validation";
    return out;
  }
  const CandidateFit fit = candidate.fit(train);
  if (!fit.ok || fit.params.size() != train.size()) {
    out.ok = false;
    out.note = fit.note.empty() ? "fit failed in a cross-validation fold" : fit.note;
    return out;
  }
  out.score.assign(n, NAN);
  for (std::size_t k = 0; k < n; ++k) {
    if (fold[k] != f) continue;
    std::vector<double> p;
    if (!interpolate(st, fitted_index, fit.params, k, &p)) continue;
    out.score[k] = heldOutScore(st[k], candidate.model(p, st[k].H_nT), s);
  }
  return out;
}

/// Per candidate and station, the held-out scores of all folds.
struct HeldOutScores {
  std::vector<std::vector<double>> score;  ///< [candidate][station], NaN: not scored
  std::vector<std::string> note;           ///< why a candidate failed
  std::vector<bool> ok;
};

/// Every (candidate, fold) fit on the pool of threads; a candidate fails
/// with the note of its first failing fold, as a serial loop that stops
/// there would say.
HeldOutScores scoreAllFolds(const std::vector<JointStation>& st, const std::vector<int>& fold,
                            int K, const std::vector<ModelCandidate>& candidates,
                            const ComparisonSettings& s, const RefitProgress& progress) {
  const std::size_t n = st.size(), nc = candidates.size();
  std::vector<FoldScore> task(nc * K);
  std::mutex progress_mutex;
  int done = 0;
  parallelFor(task.size(), s.threads, [&](std::size_t i) {
    task[i] = scoreFold(st, fold, static_cast<int>(i % K), candidates[i / K], s);
    if (!progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    progress(++done, static_cast<int>(task.size()));
  });
  HeldOutScores out;
  out.score.assign(nc, std::vector<double>(n, NAN));
  out.note.resize(nc);
  out.ok.assign(nc, true);
  for (std::size_t c = 0; c < nc; ++c)
    for (int f = 0; f < K && out.ok[c]; ++f) {
      const FoldScore& t = task[c * K + f];
      if (!t.fitted) continue;
      if (!t.ok) {
        out.ok[c] = false;
        out.note[c] = t.note;
        break;
      }
      for (std::size_t k = 0; k < n; ++k)
        if (fold[k] == f) out.score[c][k] = t.score[k];
    }
  return out;
}

/// May a candidate be recommended on a segment of n stations?  Only with
/// at least two stations per parameter of a station (a card's five: ten),
/// so that the cross-validation that chooses it rests on more stations
/// than the model has free parameters at each; below that it is still
/// scored, printed and seen by the model error (docs/design.md §12).
bool recommendable(const ModelCandidate& c, int n) { return n >= 2 * c.parameters_per_station; }

/// The standard error of the summed score difference of candidate c to
/// candidate base over the common stations (their paired differences).
double seOfDifference(const std::vector<std::size_t>& common, const HeldOutScores& h,
                      std::size_t c, std::size_t base) {
  const double nk = static_cast<double>(common.size());
  double mean = 0, var = 0;
  for (std::size_t k : common) mean += h.score[c][k] - h.score[base][k];
  mean /= nk;
  for (std::size_t k : common) {
    const double d = h.score[c][k] - h.score[base][k] - mean;
    var += d * d;
  }
  return nk > 1 ? std::sqrt(nk * var / (nk - 1)) : NAN;
}

/// Why candidate c may not be recommended in segment g ("" where it may).
const std::string& setAsideWhy(const ModelCandidate& c, int g) {
  static const std::string none;
  return g >= 0 && g < static_cast<int>(c.set_aside.size()) ? c.set_aside[g] : none;
}

/// The recommended candidate among those allowed: of the allowed ones that
/// may be recommended on the segment, the lowest score (rule lowest), or the
/// simplest (fewest parameters per station; among equals the lower score)
/// whose score exceeds that lowest by at most one standard error of the
/// difference (one_se).  A candidate of one parameter per station (no
/// heading dependence, whose first harmonic is zero by construction, with no
/// sigma) only where it has the lowest score.  Where none allowed may be
/// recommended: the lowest allowed score (-1 where none is allowed).
int chooseCandidate(const std::vector<std::size_t>& common, const HeldOutScores& h,
                    const SegmentComparison& sc, const std::vector<ModelCandidate>& candidates,
                    int n, ChoiceRule rule, const std::vector<bool>& allowed) {
  auto lowestOf = [&](bool need_recommendable) {
    int base = -1;
    for (std::size_t c = 0; c < sc.score.size(); ++c)
      if (sc.score[c].ok && allowed[c] && (!need_recommendable || recommendable(candidates[c], n)) &&
          (base < 0 || sc.score[c].cv < sc.score[base].cv))
        base = static_cast<int>(c);
    return base;
  };
  const int base = lowestOf(true);
  if (base < 0) return lowestOf(false);  // none may: the lowest, as before
  if (rule == ChoiceRule::kLowest) return base;
  int pick = base;
  for (std::size_t c = 0; c < sc.score.size(); ++c) {
    if (!sc.score[c].ok || !allowed[c] || !recommendable(candidates[c], n)) continue;
    const double delta = sc.score[c].cv - sc.score[base].cv;
    const double se = seOfDifference(common, h, c, static_cast<std::size_t>(base));
    if (!(delta <= (std::isfinite(se) ? se : 0.0))) continue;
    const int pc = candidates[c].parameters_per_station;
    if (pc < 2) continue;  // no heading dependence: only as the lowest
    const int pp = candidates[pick].parameters_per_station;
    if (pc < pp || (pc == pp && sc.score[c].cv < sc.score[pick].cv)) pick = static_cast<int>(c);
  }
  return pick;
}

/// The segment's recommendation: the rule's choice among all candidates
/// (chooseCandidate), or, where that one is set aside in the segment
/// (ModelCandidate::set_aside), the rule applied among the candidates not
/// set aside, the set-aside one and its reason kept in sc (docs/design.md
/// §12).  Where every candidate is set aside the rule's choice stands.
void recommendIn(const std::vector<std::size_t>& common, const HeldOutScores& h,
                 const std::vector<ModelCandidate>& candidates, int n, ChoiceRule rule,
                 SegmentComparison& sc) {
  const std::size_t nc = candidates.size();
  const int choice = chooseCandidate(common, h, sc, candidates, n, rule, std::vector<bool>(nc, true));
  sc.best = choice;
  if (choice < 0 || setAsideWhy(candidates[choice], sc.segment).empty()) return;
  std::vector<bool> allowed(nc);
  for (std::size_t c = 0; c < nc; ++c) allowed[c] = setAsideWhy(candidates[c], sc.segment).empty();
  const int rest = chooseCandidate(common, h, sc, candidates, n, rule, allowed);
  if (rest < 0) return;
  sc.best = rest;
  sc.set_aside = choice;
  sc.set_aside_why = setAsideWhy(candidates[choice], sc.segment);
}

/// One segment's sums over the stations every working candidate scored,
/// each candidate's difference to the lowest with its standard error, and
/// the recommended candidate (chooseCandidate).
SegmentComparison compareSegment(const std::vector<JointStation>& st, int g,
                                 const std::vector<ModelCandidate>& candidates,
                                 const HeldOutScores& h, ChoiceRule rule) {
  const std::size_t n = st.size(), nc = candidates.size();
  SegmentComparison sc;
  sc.segment = g;
  // a candidate that scored no station of the segment (not fitted there,
  // e.g. a card on too few stations) is left out of its comparison
  std::vector<bool> here(nc, false);
  for (std::size_t c = 0; c < nc; ++c)
    for (std::size_t k = 0; k < n && h.ok[c] && !here[c]; ++k)
      here[c] = st[k].segment == g && std::isfinite(h.score[c][k]);
  // stations scored by every candidate that is compared, so that sums compare
  std::vector<std::size_t> common;
  for (std::size_t k = 0; k < n; ++k) {
    if (st[k].segment != g) continue;
    bool all = true;
    for (std::size_t c = 0; c < nc; ++c) all = all && (!here[c] || std::isfinite(h.score[c][k]));
    if (all) common.push_back(k);
  }
  sc.score.resize(nc);
  double best = INFINITY;
  for (std::size_t c = 0; c < nc; ++c) {
    ModelScore& m = sc.score[c];
    m.model = candidates[c].name;
    m.ok = here[c] && !common.empty();
    const std::vector<std::string>& why = candidates[c].not_fitted;
    const bool known = g < static_cast<int>(why.size()) && !why[g].empty();
    m.note = !h.ok[c]  ? h.note[c]
             : !here[c] ? (known ? "not fitted there: " + why[g]
                                 : "no station of the segment scored (with one held out, the "
                                   "others did not give the model an estimate there)")
             : common.empty() ? "no station could be scored"
                              : "";
    if (!m.ok) continue;
    m.cv = 0;
    for (std::size_t k : common) m.cv += h.score[c][k];
    m.stations = static_cast<int>(common.size());
    if (m.cv < best) {
      best = m.cv;
      sc.best = static_cast<int>(c);
    }
  }
  if (sc.best < 0) return sc;
  for (std::size_t c = 0; c < nc; ++c) {
    ModelScore& m = sc.score[c];
    if (!m.ok) continue;
    m.delta = m.cv - best;
    m.delta_se = seOfDifference(common, h, c, static_cast<std::size_t>(sc.best));
  }
  sc.lowest = sc.best;
  int n_seg = 0;
  for (const JointStation& k : st) n_seg += k.segment == g;
  for (std::size_t c = 0; c < nc; ++c)
    if (sc.score[c].ok && !recommendable(candidates[c], n_seg))
      sc.score[c].note = "not recommendable on " + std::to_string(n_seg) +
                         " stations (needs 2 per parameter: " +
                         std::to_string(2 * candidates[c].parameters_per_station) + ")";
  recommendIn(common, h, candidates, n_seg, rule, sc);
  return sc;
}

}  // namespace

const std::vector<EnumName<ChoiceRule>>& enumNames(ChoiceRule) {
  static const std::vector<EnumName<ChoiceRule>> t = {{ChoiceRule::kLowest, "lowest"},
                                                      {ChoiceRule::kOneStandardError, "one_se"}};
  return t;
}

const std::vector<EnumName<HeldOutEvidence>>& enumNames(HeldOutEvidence) {
  static const std::vector<EnumName<HeldOutEvidence>> t = {
      {HeldOutEvidence::kSadcp, "sadcp"}, {HeldOutEvidence::kOscillation, "oscillation"}};
  return t;
}

bool ComparisonSettings::IsValid(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error) *error = what;
    return false;
  };
  if (!enumValid(scored_on, "scored_on", error)) return false;
  if (folds < 2) return fail("folds must be >= 2");
  if (!(loss_scale_cm_s > 0)) return fail("loss_scale_cm_s must be > 0");
  if (threads < 0) return fail("threads must be >= 0");
  return true;
}

std::vector<SegmentComparison> compareModels(const std::vector<JointStation>& st, int segments,
                                             const std::vector<ModelCandidate>& candidates,
                                             const ComparisonSettings& s,
                                             const RefitProgress& progress) {
  std::string invalid;
  if (!s.IsValid(&invalid)) throw std::invalid_argument("ComparisonSettings: " + invalid);
  const int K = s.folds;
  const std::vector<int> fold = foldsOf(st, segments, K);
  const HeldOutScores held_out = scoreAllFolds(st, fold, K, candidates, s, progress);
  std::vector<SegmentComparison> out;
  for (int g = 0; g < segments; ++g) out.push_back(compareSegment(st, g, candidates, held_out, s.rule));
  return out;
}

}  // namespace compasscal
