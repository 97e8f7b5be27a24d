// The physical (hard-iron) fit with Ceres.
#include "compasscal/solvers/hard_iron_fit.h"

#include "ceres_loss.h"
#include "fit_diagnostics.h"
#include "hard_iron_rotation.h"

#include <ceres/ceres.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace compasscal {

std::shared_ptr<const StationHeadings> prepareStationHeadings(
    const std::vector<const VirtualCast*>& casts) {
  return std::make_shared<const StationHeadings>(casts);
}

namespace {

/// The solver options of both per-segment fits (a few parameters per segment).
ceres::Solver::Options segmentSolverOptions(int max_iterations) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  so.logging_type = ceres::SILENT;
  return so;
}

/// "TYPE: message" of a solve.
std::string terminationText(const ceres::Solver::Summary& summary) {
  return std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " +
         summary.message;
}

/// A segment's field x (nT) and its sigmas from the covariance block,
/// scaled by s2; the note where it did not converge or has no covariance.
void setSegmentFit(const double* x, bool converged, const std::string& termination, bool cov_ok,
                   const ceres::Covariance& cov, double s2, HardIronSegmentFit* f) {
  f->bf_nT = x[0];
  f->br_nT = x[1];
  f->not_converged = !converged;
  double C[4];
  if (!converged) {
    f->note = "not converged: " + termination;
  } else if (!cov_ok || !cov.GetCovarianceBlock(x, x, C)) {
    f->note = "covariance not computable (field poorly determined)";
  } else {
    f->sbf_nT = std::sqrt(C[0] * s2);
    f->sbr_nT = std::sqrt(C[3] * s2);
    f->rho = C[1] / std::sqrt(C[0] * C[3]);
  }
}

/// A segment's field that ends at the edge of the model's domain at one of
/// its stations (kFieldDomainEdge) has no ellipse there, as the walk's
/// (joint_fit.cpp, docs/design.md §4): its sigmas NaN with the note, the
/// field itself kept (the walk starts from it, inside 0.9 H).
void fieldAtTheDomainEdge(const std::vector<HardIronMisfitCore*>& functors,
                          const std::vector<int>& segment_of, HardIronFitResult* R) {
  for (std::size_t g = 0; g < R->segment.size(); ++g) {
    HardIronSegmentFit& f = R->segment[g];
    if (!std::isfinite(f.sbf_nT)) continue;
    FieldEdgeCount edge;
    for (std::size_t i = 0; i < functors.size(); ++i)
      if (segment_of[i] == static_cast<int>(g))
        edge.add(*functors[i]->distinct, f.bf_nT, f.br_nT, functors[i]->H);
    if (edge.at_edge == 0) continue;
    f.sbf_nT = f.sbr_nT = f.rho = NAN;
    f.note = edge.note();
  }
}

/// One segment's field as a problem of its own: the segments share no
/// parameter, so each is solved apart and converges (or not) on its own;
/// only the noise level is the cruise's (docs/design.md §4).
struct SegmentSolve {
  std::unique_ptr<ceres::Problem> problem = std::make_unique<ceres::Problem>();
  ceres::Solver::Summary summary;
  int residuals = 0;
};

/// The per-segment starts (scaled inside |b| < 0.9 H at every station: the
/// exact model is undefined at |b| >= H, where Ceres' first evaluation
/// would fail) and which segments are identifiable, said in their notes.
std::vector<bool> segmentStarts(const std::vector<HardIronStation>& st, int segments,
                                const std::vector<double>& start_bf,
                                const std::vector<double>& start_br,
                                std::vector<std::array<double, 2>>* x, HardIronFitResult* R) {
  std::vector<double> min_H(segments, INFINITY);
  std::vector<std::vector<const std::vector<const VirtualCast*>*>> seg_casts(segments);
  for (const auto& k : st) {
    if (k.segment < 0 || k.segment >= segments || !(k.H_nT > 0) || k.casts.empty()) continue;
    min_H[k.segment] = std::min(min_H[k.segment], k.H_nT);
    seg_casts[k.segment].push_back(&k.casts);
  }
  std::vector<bool> fitted(segments, false);
  for (int g = 0; g < segments; ++g) {
    (*x)[g] = {g < static_cast<int>(start_bf.size()) ? start_bf[g] : 0.0,
               g < static_cast<int>(start_br.size()) ? start_br[g] : 0.0};
    const double over = std::hypot((*x)[g][0], (*x)[g][1]) / (0.9 * min_H[g]);
    if (over > 1) (*x)[g] = {(*x)[g][0] / over, (*x)[g][1] / over};
    const int n = static_cast<int>(seg_casts[g].size());
    R->segment[g].note = n == 0 ? "no station in this segment"
                                : notIdentifiable(n, headingCoverageDeg(seg_casts[g]));
    fitted[g] = n > 0 && R->segment[g].note.empty();
    if (!fitted[g]) {
      R->segment[g].bf_nT = R->segment[g].br_nT = NAN;
      R->segment[g].stations = n;
    }
  }
  return fitted;
}

/// The whole fit's convergence and termination from its segments' solves.
void summariseSolves(const std::vector<SegmentSolve>& solve, const std::vector<bool>& fitted,
                     HardIronFitResult* R) {
  R->converged = true;
  std::string failed;
  int solves = 0;
  for (std::size_t g = 0; g < solve.size(); ++g) {
    if (!fitted[g]) continue;
    ++solves;
    R->iterations += static_cast<int>(solve[g].summary.iterations.size());
    if (solve[g].summary.termination_type == ceres::CONVERGENCE) continue;
    R->converged = false;
    if (failed.empty()) failed = terminationText(solve[g].summary);
  }
  R->termination = R->converged ? "CONVERGENCE: each of the " + std::to_string(solves) +
                                      " segments' solves converged"
                                : failed + " (in some segment: each segment's note says which)";
}

}  // namespace

HardIronFitResult fitHardIron(const std::vector<HardIronStation>& st, int segments,
                              const std::vector<double>& start_bf,
                              const std::vector<double>& start_br,
                              const HardIronFitSettings& s) {
  silenceCeresLogging();
  std::string invalid;
  if (!s.IsValid(&invalid)) throw std::invalid_argument("HardIronFitSettings: " + invalid);
  const auto t0 = std::chrono::steady_clock::now();
  HardIronFitResult R;
  R.segment.resize(segments);
  std::vector<std::array<double, 2>> x(segments);
  const std::vector<bool> fitted = segmentStarts(st, segments, start_bf, start_br, &x, &R);
  std::vector<SegmentSolve> solve(segments);
  std::vector<HardIronMisfitCore*> functors;
  std::vector<int> segment_of;  // each functor's segment
  for (const auto& k : st) {
    if (k.segment < 0 || k.segment >= segments || !(k.H_nT > 0) || k.casts.empty()) continue;
    if (!fitted[k.segment]) continue;
    auto* f = new HardIronMisfitCore;
    f->init(k.casts, k.H_nT, 1.0, k.headings);
    functors.push_back(f);
    segment_of.push_back(k.segment);
    double sig = INFINITY;
    for (const auto* c : k.casts) sig = std::min(sig, c->sadcp_sigma);
    const int m = 2 * static_cast<int>(k.casts.size());
    solve[k.segment].problem->AddResidualBlock(
        new ceres::AutoDiffCostFunction<HardIronMisfitCore, ceres::DYNAMIC, 2>(f, m),
        makeCeresLoss(s.loss, s.loss_scale_cm_s, sig), x[k.segment].data());
    solve[k.segment].residuals += m;
    ++R.segment[k.segment].stations;
  }
  if (functors.empty()) {
    R.termination = "no segment with an identifiable field";
    return R;
  }
  // noise level from the data chi^2 (no loss) and 2 parameters per segment
  double chi2 = 0;
  int m = 0, p = 0;
  for (int g = 0; g < segments; ++g) {
    if (!fitted[g]) continue;
    ceres::Solve(segmentSolverOptions(s.max_iterations), solve[g].problem.get(), &solve[g].summary);
    ceres::Problem::EvaluateOptions eo;
    eo.apply_loss_function = false;
    double cost = 0;
    solve[g].problem->Evaluate(eo, &cost, nullptr, nullptr, nullptr);
    chi2 += 2 * cost;
    m += solve[g].residuals;
    p += 2;
  }
  summariseSolves(solve, fitted, &R);
  R.noise_scale = std::sqrt(std::max(chi2 / std::max(1, m - p), 1e-12));
  for (int g = 0; g < segments; ++g) {
    if (!fitted[g]) continue;
    ceres::Covariance cov(segmentCovarianceOptions());
    const bool cov_ok =
        computeCovarianceIfFinite(&cov, {{x[g].data(), x[g].data()}}, solve[g].problem.get());
    setSegmentFit(x[g].data(), solve[g].summary.termination_type == ceres::CONVERGENCE,
                  terminationText(solve[g].summary), cov_ok, cov, R.noise_scale * R.noise_scale,
                  &R.segment[g]);
  }
  fieldAtTheDomainEdge(functors, segment_of, &R);
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

namespace {

/// The SADCP misfit of a dual-head station under each head's field
/// x_h = (b_f, b_r) in nT: every contributor turned exactly by its own
/// head's field (the last second_count of each cast are the up head's),
/// r_v = (V_v - S_v) / (noise * sigma_v).
struct TwoHeadHardIronMisfit {
  std::vector<const VirtualCast*> casts;
  std::vector<HeadingTable> tables;
  double H = 1, noise_scale = 1;
  TwoHeadHardIronMisfit(const std::vector<const VirtualCast*>& c, double H_nT) : casts(c), H(H_nT) {
    for (const auto* v : casts) tables.emplace_back(*v);
  }
  template <typename T>
  bool operator()(const T* down, const T* up, T* r) const {
    for (std::size_t v = 0; v < casts.size(); ++v) {
      const VirtualCast& c = *casts[v];
      T re, im;
      if (!hardIronCastHeads(c, tables[v], down[0] / H, down[1] / H, up[0] / H, up[1] / H, &re, &im))
        return false;  // the compass would not cover 360 deg
      const double wt = 1.0 / (noise_scale * c.sadcp_sigma);
      r[2 * v] = (re - c.sadcp.real()) * wt;
      r[2 * v + 1] = (im - c.sadcp.imag()) * wt;
    }
    return true;
  }
};

/// One head's heading-oscillation evidence about the first harmonic of its
/// field: r = L^T ((a, b)(x) - x_osc) / noise, L L^T its information.
struct FieldOscillationEvidence {
  double xa, xb, l11, l21, l22, H;
  double noise_scale = 1;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    T a, b;
    hardIronFirstHarmonic(x[0], x[1], H, &a, &b);
    const T da = a - xa, db = b - xb;
    r[0] = (l11 * da + l21 * db) / noise_scale;
    r[1] = l22 * db / noise_scale;
    return true;
  }
};

/// The heading coverage (deg, in 10-degree bins) of one head's contributors
/// (head 0: the first, 1: the last second_count of each cast).
double headCoverageDeg(const std::vector<const std::vector<const VirtualCast*>*>& stations, int head) {
  return headingCoverageDeg(stations, head);
}

/// A station the two-head fit can use: its segment in range and H > 0.
bool usableDualHead(const DualHeadHardIronStation& k, int segments) {
  return k.segment >= 0 && k.segment < segments && k.H_nT > 0;
}

/// The Cholesky factor (l11, l21, l22) of a head's oscillation information;
/// false where it is not positive definite (no block is added for it).
bool oscillationFactor(const HeadEvidence& e, double* l11, double* l21, double* l22) {
  *l11 = std::sqrt(e.info[0]);
  *l21 = e.info[1] / *l11;
  *l22 = std::sqrt(std::max(e.info[2] - *l21 * *l21, 0.0));
  return std::isfinite(*l11) && *l11 > 0 && std::isfinite(*l22) && *l22 > 0;
}

/// Per segment and head of the two-head fit: the start (inside |b| < 0.9 H
/// at every station) and whether the field is fitted (identifiable by the
/// SADCP or by the head's oscillation evidence); the reason in R's segment
/// note where not.
struct DualHeadStarts {
  std::vector<std::array<std::array<double, 2>, 2>> x;
  std::vector<std::array<bool, 2>> fitted;
};

DualHeadStarts dualHeadStarts(const std::vector<DualHeadHardIronStation>& st, int segments,
                              const std::vector<double> start_bf[2],
                              const std::vector<double> start_br[2], DualHeadHardIronResult* R) {
  // per segment: the weakest H, the stations with SADCP, and per head
  // whether some station has oscillation evidence
  std::vector<double> min_H(segments, INFINITY);
  std::vector<std::vector<const std::vector<const VirtualCast*>*>> seg_casts(segments);
  std::vector<std::array<int, 2>> osc(segments, {{0, 0}});
  for (const auto& k : st) {
    if (!usableDualHead(k, segments)) continue;
    min_H[k.segment] = std::min(min_H[k.segment], k.H_nT);
    if (!k.casts.empty()) seg_casts[k.segment].push_back(&k.casts);
    for (int h = 0; h < 2; ++h) osc[k.segment][h] += k.oscillation[h].ok;
  }
  DualHeadStarts out;
  auto& x = out.x;
  auto& fitted = out.fitted;
  x.resize(segments);
  fitted.assign(segments, {{false, false}});
  for (int h = 0; h < 2; ++h) {
    R->head[h].segment.resize(segments);
    for (int g = 0; g < segments; ++g) {
      HardIronSegmentFit& f = R->head[h].segment[g];
      x[g][h] = {g < static_cast<int>(start_bf[h].size()) ? start_bf[h][g] : 0.0,
                 g < static_cast<int>(start_br[h].size()) ? start_br[h][g] : 0.0};
      // start inside |b| < 0.9 H at every station (the exact model is
      // undefined at |b| >= H)
      const double over = std::hypot(x[g][h][0], x[g][h][1]) / (0.9 * min_H[g]);
      if (over > 1) x[g][h] = {x[g][h][0] / over, x[g][h][1] / over};
      const int n = static_cast<int>(seg_casts[g].size());
      const std::string by_sadcp =
          notIdentifiable(n, headCoverageDeg(seg_casts[g], h), kMinStationsHeadingModel,
                          kMinHeadingCoverageDeg, "a field from the SADCP alone");
      fitted[g][h] = std::isfinite(min_H[g]) && (by_sadcp.empty() || osc[g][h] > 0);
      if (!std::isfinite(min_H[g])) f.note = "no station in this segment";
      else if (!fitted[g][h])
        f.note = (n == 0 ? std::string("not identifiable: no station with SADCP") : by_sadcp) +
                 ", and no station has this head's oscillation evidence";
      if (!fitted[g][h]) f.bf_nT = f.br_nT = NAN;
    }
  }
  return out;
}

/// The chi^2 of the rows the noise level is fitted on (the SADCP's, or
/// without any the oscillation evidence's), walking the residuals in the
/// order the blocks were added.
double dualHeadChi2(const std::vector<DualHeadHardIronStation>& st, int segments,
                    const std::vector<std::array<bool, 2>>& fitted, const std::vector<double>& res,
                    bool on_sadcp) {
  double chi2 = 0;
  std::size_t at = 0;
  for (const auto& k : st) {
    if (!usableDualHead(k, segments)) continue;
    const int g = k.segment;
    if (!k.casts.empty() && (fitted[g][0] || fitted[g][1])) {
      const std::size_t n = 2 * k.casts.size();
      if (on_sadcp)
        for (std::size_t i = 0; i < n; ++i) chi2 += res[at + i] * res[at + i];
      at += n;
    }
    for (int h = 0; h < 2; ++h) {
      const HeadEvidence& e = k.oscillation[h];
      double l11, l21, l22;
      if (!e.ok || !fitted[g][h] || !oscillationFactor(e, &l11, &l21, &l22)) continue;
      if (!on_sadcp) chi2 += res[at] * res[at] + res[at + 1] * res[at + 1];
      at += 2;
    }
  }
  return chi2;
}

}  // namespace

DualHeadHardIronResult fitDualHeadHardIron(const std::vector<DualHeadHardIronStation>& st,
                                           int segments,
                                           const std::vector<double> start_bf[2],
                                           const std::vector<double> start_br[2],
                                           const HardIronFitSettings& s) {
  silenceCeresLogging();
  std::string invalid;
  if (!s.IsValid(&invalid)) throw std::invalid_argument("HardIronFitSettings: " + invalid);
  const auto t0 = std::chrono::steady_clock::now();
  DualHeadHardIronResult R;
  DualHeadStarts starts = dualHeadStarts(st, segments, start_bf, start_br, &R);
  auto& x = starts.x;
  const auto& fitted = starts.fitted;
  ceres::Problem problem;
  std::vector<TwoHeadHardIronMisfit*> sadcp;
  std::vector<FieldOscillationEvidence*> evidence;
  for (const auto& k : st) {
    if (!usableDualHead(k, segments)) continue;
    const int g = k.segment;
    if (!k.casts.empty() && (fitted[g][0] || fitted[g][1])) {
      auto* f = new TwoHeadHardIronMisfit(k.casts, k.H_nT);
      sadcp.push_back(f);
      double sig = INFINITY;
      for (const auto* c : k.casts) sig = std::min(sig, c->sadcp_sigma);
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<TwoHeadHardIronMisfit, ceres::DYNAMIC, 2, 2>(
              f, 2 * static_cast<int>(k.casts.size())),
          makeCeresLoss(s.loss, s.loss_scale_cm_s, sig), x[g][0].data(), x[g][1].data());
      R.sadcp_residuals += 2 * static_cast<int>(k.casts.size());
    }
    for (int h = 0; h < 2; ++h) {
      const HeadEvidence& e = k.oscillation[h];
      double l11, l21, l22;
      if (!e.ok || !fitted[g][h] || !oscillationFactor(e, &l11, &l21, &l22)) continue;
      auto* f = new FieldOscillationEvidence{e.a_deg, e.b_deg, l11, l21, l22, k.H_nT};
      evidence.push_back(f);
      // robust: a station whose flow turned with the package gives
      // confident but wrong evidence (as in the joint fit)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FieldOscillationEvidence, 2, 2>(f),
                               new ceres::CauchyLoss(2.0), x[g][h].data());
      R.oscillation_residuals += 2;
    }
    for (int h = 0; h < 2; ++h) ++R.head[h].segment[g].stations;
  }
  // a head not fitted in a segment where the other is: its field stays at
  // the start (the SADCP rows need some value for its contributors)
  for (int g = 0; g < segments; ++g)
    for (int h = 0; h < 2; ++h)
      if (!fitted[g][h] && problem.HasParameterBlock(x[g][h].data()))
        problem.SetParameterBlockConstant(x[g][h].data());
  if (problem.NumResidualBlocks() == 0) {
    for (int h = 0; h < 2; ++h) R.head[h].termination = "no segment with an identifiable field";
    return R;
  }
  const ceres::Solver::Options so = segmentSolverOptions(s.max_iterations);
  int p = 0;
  for (int g = 0; g < segments; ++g) p += 2 * (fitted[g][0] + fitted[g][1]);
  // the noise level of the rows it is fitted on (SADCP, else the
  // oscillation evidence with >= 20 degrees of freedom), chi^2/(m - p)
  // after a first solve, applied to those rows for the second
  const bool on_sadcp = R.sadcp_residuals > 0;
  const int m = on_sadcp ? R.sadcp_residuals : R.oscillation_residuals;
  double noise = 1;
  ceres::Solver::Summary summary;
  for (int pass = 0; pass < 2; ++pass) {
    ceres::Solve(so, &problem, &summary);
    if (pass == 1 || (!on_sadcp && m - p < 20)) break;
    ceres::Problem::EvaluateOptions eo;
    eo.apply_loss_function = false;
    std::vector<double> res;
    problem.Evaluate(eo, nullptr, &res, nullptr, nullptr);
    const double chi2 = dualHeadChi2(st, segments, fitted, res, on_sadcp);
    noise = std::sqrt(std::max(chi2 / std::max(1, m - p), 1e-12));
    for (auto* f : sadcp) f->noise_scale = on_sadcp ? noise : 1.0;
    for (auto* f : evidence) f->noise_scale = on_sadcp ? 1.0 : noise;
  }
  const bool converged = summary.termination_type == ceres::CONVERGENCE;
  const std::string termination = terminationText(summary);
  ceres::Covariance cov(segmentCovarianceOptions());
  std::vector<std::pair<const double*, const double*>> blocks;
  for (int g = 0; g < segments; ++g)
    for (int h = 0; h < 2; ++h)
      if (fitted[g][h]) blocks.emplace_back(x[g][h].data(), x[g][h].data());
  const bool cov_ok = computeCovarianceIfFinite(&cov, blocks, &problem);
  for (int h = 0; h < 2; ++h) {
    HardIronFitResult& out = R.head[h];
    out.converged = converged;
    out.termination = termination;
    out.iterations = static_cast<int>(summary.iterations.size());
    out.noise_scale = noise;
    // (the noise level is already in the rows it was fitted on)
    for (int g = 0; g < segments; ++g)
      if (fitted[g][h])
        setSegmentFit(x[g][h].data(), converged, termination, cov_ok, cov, 1.0, &out.segment[g]);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  R.head[0].seconds = R.head[1].seconds = seconds;
  return R;
}

}  // namespace compasscal
