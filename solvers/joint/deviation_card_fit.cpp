// The deviation cards with Ceres: one card per segment (this file), then a
// card per station through the joint fit's random walk (joint_fit.cpp).
#include "compasscal/solvers/deviation_card_fit.h"

#include "ceres_loss.h"
#include "deviation_card_misfit.h"
#include "fit_diagnostics.h"

#include <ceres/ceres.h>

#include <chrono>
#include <map>
#include <numeric>
#include <cmath>

namespace compasscal {

bool DeviationCardSettings::IsValid(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error) *error = what;
    return false;
  };
  if (!(loss_scale_cm_s > 0)) return fail("loss_scale_cm_s must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  for (double w : {walk_const_deg, walk_hard_iron_nT, walk_soft_iron, walk_first_harmonic_deg,
                   walk_second_harmonic_deg})
    if (!(w > 0)) return fail("every walk step must be > 0");
  if (!(drift_steps_per_day >= 0)) return fail("drift_steps_per_day must be >= 0");
  if (!(zero_steps > 0)) return fail("zero_steps must be > 0");
  return true;
}

const char* cardKindName(CardKind kind) {
  return kind == CardKind::kPhysical ? "deviation_card" : "five_term";
}

const char* cardParameterName(CardKind kind, int i) {
  static const char* physical[5] = {"const_deg", "bf_nT", "br_nT", "soft_diag", "soft_off"};
  static const char* five[5] = {"const_deg", "a_deg", "b_deg", "a2_deg", "b2_deg"};
  if (i < 0 || i > 4) return "?";
  return kind == CardKind::kPhysical ? physical[i] : five[i];
}

HeadingModel cardModel(CardKind kind, const std::array<double, 5>& p, double H_nT) {
  if (kind == CardKind::kPhysical)
    return HeadingModel::deviationCard(p[0], p[1], p[2], p[3], p[4], H_nT);
  return HeadingModel::fiveTerm(p[0], p[1], p[2], p[3], p[4]);
}

namespace {
/// c0, a, b, a2, b2 of a correction sampled at 720 headings.
std::array<double, 5> harmonicsOf(const HeadingModel& m) {
  const FourierTerms f = fourierTerms(m, 720);
  return {{f.c0_deg, f.a_deg, f.b_deg, f.a2_deg, f.b2_deg}};
}
}  // namespace

CorrectionHarmonics correctionHarmonics(
    const std::function<HeadingModel(const std::array<double, 5>&)>& model,
    const CardEstimate& e) {
  CorrectionHarmonics out;
  out.h = harmonicsOf(model(e.p));
  if (!e.cov_ok) return out;
  // G = dh/dp by central differences, steps of 1% of each sigma
  double G[5][5];
  for (int i = 0; i < 5; ++i) {
    const double sd = std::sqrt(e.cov[i * 5 + i]);
    const double h = sd > 0 ? 1e-2 * sd : 1e-9;
    std::array<double, 5> up = e.p, dn = e.p;
    up[i] += h;
    dn[i] -= h;
    const auto hu = harmonicsOf(model(up)), hd = harmonicsOf(model(dn));
    for (int r = 0; r < 5; ++r) G[r][i] = sd > 0 ? (hu[r] - hd[r]) / (2 * h) : 0.0;
  }
  out.cov_ok = true;
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c) {
      double s = 0;
      for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 5; ++j) s += G[r][i] * e.cov[i * 5 + j] * G[c][j];
      out.cov[r * 5 + c] = s;
      out.cov_ok = out.cov_ok && std::isfinite(s);
    }
  return out;
}

namespace {

/// Physical units per fitted unit: the walk step of each parameter.
std::array<double, 5> walkScale(CardKind kind, const DeviationCardSettings& s) {
  if (kind == CardKind::kPhysical)
    return {s.walk_const_deg, s.walk_hard_iron_nT, s.walk_hard_iron_nT, s.walk_soft_iron,
            s.walk_soft_iron};
  return {s.walk_const_deg, s.walk_first_harmonic_deg, s.walk_first_harmonic_deg,
          s.walk_second_harmonic_deg, s.walk_second_harmonic_deg};
}


/// Physical estimate from fitted units (x, row-major cov) and the scales.
CardEstimate toPhysical(const double* x, const double* cov, bool cov_ok,
                        const std::array<double, 5>& scale) {
  CardEstimate e;
  for (int i = 0; i < 5; ++i) e.p[i] = x[i] * scale[i];
  e.cov_ok = cov_ok;
  if (cov_ok)
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 5; ++j) {
        e.cov[i * 5 + j] = cov[i * 5 + j] * scale[i] * scale[j];
        e.cov_ok = e.cov_ok && std::isfinite(e.cov[i * 5 + j]);
      }
  if (!e.cov_ok) e.cov.fill(NAN);
  return e;
}

/// Does station k give the card data (casts; H for the physical card)?
bool usableForCard(const JointStation& k, CardKind kind) {
  return !k.casts.empty() && (kind != CardKind::kPhysical || k.H_nT > 0);
}

/// Per segment (index >= 0) with usable stations where the data cannot
/// identify a card: the reason (cardNotIdentifiable).  stations (if given):
/// the usable stations per segment index.
std::map<int, std::string> cardNotIdentifiableSegments(const std::vector<JointStation>& st,
                                                       CardKind kind, std::vector<int>* stations) {
  std::map<int, std::vector<const std::vector<const VirtualCast*>*>> casts;
  for (const JointStation& k : st)
    if (k.segment >= 0 && usableForCard(k, kind)) casts[k.segment].push_back(&k.casts);
  std::map<int, std::string> why;
  for (const auto& [segment, c] : casts) {
    const int n = static_cast<int>(c.size());
    if (stations) {
      if (static_cast<int>(stations->size()) <= segment) stations->resize(segment + 1, 0);
      (*stations)[segment] = n;
    }
    const std::string reason = cardNotIdentifiable(n, headingCoverageDeg(c));
    if (!reason.empty()) why[segment] = reason;
  }
  return why;
}

/// A segment's own noise scale, sqrt(chi^2 / (m - 5)) over its residual
/// blocks (loss not applied); NaN without a residual.  Per segment, not per
/// cruise: segments of one cruise fit their cards unequally well (a soft
/// iron or a field that the constant card follows less well in one
/// compass), and one scale for all left the worse segment's ellipses too
/// small (docs/design.md §11).
double segmentNoiseScale(ceres::Problem* problem, const std::vector<ceres::ResidualBlockId>& blocks,
                         int m) {
  if (blocks.empty()) return NAN;
  ceres::Problem::EvaluateOptions eo;
  eo.apply_loss_function = false;
  eo.residual_blocks = blocks;
  double cost = 0;
  if (!problem->Evaluate(eo, &cost, nullptr, nullptr, nullptr)) return NAN;  // outside the domain
  return std::sqrt(std::max(2 * cost / std::max(1, m - 5), 1e-12));
}

/// Each station's score g_k = J_k^T r_k and information H_k = J_k^T J_k
/// over its residuals (loss applied) at x, for one segment's card in fitted
/// units, and their sum H.
struct StationScores {
  std::vector<Eigen::Matrix<double, 5, 5>> Hk;
  std::vector<Eigen::Matrix<double, 5, 1>> gk;
  Eigen::Matrix<double, 5, 5> H = Eigen::Matrix<double, 5, 5>::Zero();
};

bool stationScores(ceres::Problem* problem, const std::vector<ceres::ResidualBlockId>& blocks,
                   double* x, StationScores* S) {
  ceres::Problem::EvaluateOptions eo;
  eo.apply_loss_function = true;
  eo.parameter_blocks = {x};
  for (ceres::ResidualBlockId b : blocks) {
    eo.residual_blocks = {b};
    std::vector<double> r;
    ceres::CRSMatrix J;
    if (!problem->Evaluate(eo, nullptr, &r, nullptr, &J)) return false;
    Eigen::MatrixXd Jd = Eigen::MatrixXd::Zero(J.num_rows, 5);
    for (int i = 0; i < J.num_rows; ++i)
      for (int e = J.rows[i]; e < J.rows[i + 1]; ++e) Jd(i, J.cols[e]) = J.values[e];
    S->gk.push_back(Jd.transpose() * Eigen::Map<Eigen::VectorXd>(r.data(), r.size()));
    S->Hk.push_back(Jd.transpose() * Jd);
    S->H += S->Hk.back();
  }
  return true;
}

/// The leave-one-station-out jackknife, each refit by one Newton step:
/// d_k = (H - H_k)^-1 g_k, V = (n - 1)/n sum_k (d_k - mean d)(d_k - mean d)^T.
/// False where one station alone carries a direction (H - H_k singular).
bool jackknifeCovariance(const StationScores& S, Eigen::Matrix<double, 5, 5>* V) {
  using V5 = Eigen::Matrix<double, 5, 1>;
  const int n = static_cast<int>(S.gk.size());
  std::vector<V5> d(n);
  V5 mean = V5::Zero();
  for (int k = 0; k < n; ++k) {
    Eigen::LDLT<Eigen::Matrix<double, 5, 5>> ldlt(S.H - S.Hk[k]);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return false;
    d[k] = ldlt.solve(S.gk[k]);
    mean += d[k] / n;
  }
  V->setZero();
  for (int k = 0; k < n; ++k) *V += (d[k] - mean) * (d[k] - mean).transpose();
  *V *= static_cast<double>(n - 1) / n;
  return true;
}

/// The plain station-clustered sandwich H^-1 (sum_k g_k g_k^T) H^-1 n/(n - 5).
bool sandwichCovariance(const StationScores& S, Eigen::Matrix<double, 5, 5>* V) {
  using M5 = Eigen::Matrix<double, 5, 5>;
  const int n = static_cast<int>(S.gk.size());
  Eigen::LDLT<M5> ldlt(S.H);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return false;
  const M5 Hi = ldlt.solve(M5::Identity());
  M5 G = M5::Zero();
  for (const auto& g : S.gk) G += g * g.transpose();
  *V = Hi * G * Hi * (static_cast<double>(n) / (n - 5));
  return true;
}

/// The station-clustered covariance of one segment's card (fitted units,
/// row-major 5x5): the leave-one-station-out jackknife (CR3), or the plain
/// sandwich where one station alone carries a direction.  It holds where
/// the model-based covariance does not (a station's residuals that share
/// an error, the ocean under its casts; a card that misfits), and the
/// jackknife, unlike the sandwich, does not shrink where a few stations
/// carry a term (docs/design.md §11).  False with fewer than ten stations
/// or a singular H.
bool stationJackknife(const StationScores& S, double out[25]) {
  if (S.gk.size() < 10) return false;
  Eigen::Matrix<double, 5, 5> V;
  if (!jackknifeCovariance(S, &V) && !sandwichCovariance(S, &V)) return false;
  Eigen::Map<Eigen::Matrix<double, 5, 5, Eigen::RowMajor>> cov_out(out);
  cov_out = V;
  return V.allFinite();
}

/// The model-based covariance of one segment's card, H^-1 (fitted units,
/// unit noise, row-major 5x5), as ceres::Covariance gives it with the loss
/// applied, but from the stations' scores: no sparse QR, which prints its
/// failures (CHOLMOD) where the library must print nothing, and no SVD of a
/// Jacobian with a NaN, which crashed (the 18-station kn9710, seed 1045,
/// whose cards there did not converge).  False where H is not finite or not
/// positive definite (reciprocal condition below 1e-14).
bool modelCovariance(const StationScores& S, double out[25]) {
  using M5 = Eigen::Matrix<double, 5, 5>;
  if (S.gk.empty() || !S.H.allFinite()) return false;
  Eigen::SelfAdjointEigenSolver<M5> es(S.H);
  if (es.info() != Eigen::Success) return false;
  const auto& l = es.eigenvalues();  // ascending
  if (!(l(0) > 1e-14 * l(4))) return false;
  Eigen::Map<Eigen::Matrix<double, 5, 5, Eigen::RowMajor>> cov_out(out);
  cov_out = es.eigenvectors() * l.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
  return cov_out.allFinite();
}

/// The envelope of two covariances: M plus the positive part of S - M (at
/// least M, and S where S is larger), row-major 5x5, in place in M.
void covarianceEnvelope(double M[25], const double S[25]) {
  using M5 = Eigen::Matrix<double, 5, 5, Eigen::RowMajor>;
  Eigen::Map<M5> m(M);
  const M5 d = Eigen::Map<const M5>(S) - m;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>> es(0.5 * (d + d.transpose()));
  const Eigen::Matrix<double, 5, 1> l = es.eigenvalues().cwiseMax(0.0);
  m += es.eigenvectors() * l.asDiagonal() * es.eigenvectors().transpose();
}

/// One card per segment: the misfits of all its stations, DENSE_QR.
/// *ended: per segment where the solve ended (physical units), also where
/// it ended outside the card's domain and the reported card is NaN: the
/// walk's start (the walk moves it inside); NaN where not identifiable.
void fitPerSegment(const std::vector<JointStation>& st, int segments, CardKind kind,
                   const std::vector<std::array<double, 5>>& start,
                   const DeviationCardSettings& s, const std::array<double, 5>& scale,
                   DeviationCardFit* R, std::vector<std::array<double, 5>>* ended) {
  ended->assign(segments, {{0, 0, 0, 0, 0}});
  R->segment.assign(segments, {});
  std::vector<std::array<double, 5>> x(segments);
  for (int g = 0; g < segments; ++g)
    for (int i = 0; i < 5; ++i)
      x[g][i] = (g < static_cast<int>(start.size()) ? start[g][i] : 0.0) / scale[i];
  // a segment the data cannot identify a card in gets none (its note says why)
  std::vector<int> seg_stations;
  const std::map<int, std::string> why = cardNotIdentifiableSegments(st, kind, &seg_stations);
  seg_stations.resize(segments, 0);
  std::vector<bool> identifiable(segments, false);
  for (int g = 0; g < segments; ++g) {
    const auto it = why.find(g);
    if (it != why.end()) R->segment[g].note = it->second;
    identifiable[g] = seg_stations[g] > 0 && it == why.end();
  }
  auto usable = [&](const JointStation& k) {
    return k.segment >= 0 && k.segment < segments && usableForCard(k, kind);
  };
  ceres::Problem problem;
  std::vector<std::vector<ceres::ResidualBlockId>> blocks_of(segments);
  std::vector<int> m_of(segments, 0);
  for (const auto& k : st) {
    if (!usable(k) || !identifiable[k.segment]) continue;
    auto* f = new DeviationCardMisfitCore;
    f->init(k.casts, k.H_nT, 1.0, kind == CardKind::kFiveTerm, scale, k.headings);
    const int nres = 2 * static_cast<int>(k.casts.size());
    double sig = INFINITY;
    for (const auto* c : k.casts) sig = std::min(sig, c->sadcp_sigma);
    blocks_of[k.segment].push_back(problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<DeviationCardMisfitCore, ceres::DYNAMIC, 5>(f, nres),
        makeCeresLoss(s.loss, s.loss_scale_cm_s, sig), x[k.segment].data()));
    m_of[k.segment] += nres;
    ++R->segment[k.segment].stations;
  }
  int p = 0;
  for (int g = 0; g < segments; ++g) {
    if (R->segment[g].stations > 0) p += 5;
    else if (seg_stations[g] == 0)
      R->segment[g].note = "no station with SADCP in this segment (a card is fitted to it)";
  }
  if (problem.NumResidualBlocks() == 0) {
    R->termination = "no stations";
    return;
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = s.max_iterations;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  R->converged = summary.termination_type == ceres::CONVERGENCE;
  R->termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " +
                   summary.message;
  R->iterations = static_cast<int>(summary.iterations.size());
  ceres::Problem::EvaluateOptions eo;
  eo.apply_loss_function = false;
  double cost = 0;
  problem.Evaluate(eo, &cost, nullptr, nullptr, nullptr);
  const int m = std::accumulate(m_of.begin(), m_of.end(), 0);
  R->noise_scale = std::sqrt(std::max(2 * cost / std::max(1, m - p), 1e-12));
  for (int g = 0; g < segments; ++g) {
    CardSegmentFit& f = R->segment[g];
    f.noise_scale = segmentNoiseScale(&problem, blocks_of[g], m_of[g]);
    const double s2 = f.noise_scale * f.noise_scale;
    StationScores scores;
    double C[25];
    const bool scored = f.stations > 0 && stationScores(&problem, blocks_of[g], x[g].data(), &scores);
    const bool ok = scored && modelCovariance(scores, C);
    for (double& c : C) c *= s2;
    double S[25];
    if (ok && stationJackknife(scores, S)) covarianceEnvelope(C, S);
    f.estimate = toPhysical(x[g].data(), C, ok, scale);
    (*ended)[g] = identifiable[g] ? f.estimate.p : std::array<double, 5>{{NAN, NAN, NAN, NAN, NAN}};
    if (identifiable[g] && f.stations > 0 && !scored)
      f.note = "no card: the fit ended outside the card's domain (its field or soft iron too "
               "strong for H at a station: the compass would not cover 360 deg)";
    if (!identifiable[g] || (f.stations > 0 && !scored)) {  // no card: NaN, the note says why
      f.stations = seg_stations[g];
      f.estimate.p.fill(NAN);
      continue;
    }
    if (f.stations > 0 && !f.estimate.cov_ok)
      f.note = "covariance not computable (card poorly determined: too few stations or "
               "too narrow a heading coverage)";
  }
}

/// The stations of a segment in which the data cannot identify a card
/// (cardNotIdentifiableSegments) keep no data in the walk: the walk does
/// not converge on five parameters that one or two stations leave free, and
/// the fit marks those stations not identifiable (NaN, with the reason).
void dropUnidentifiableSegments(CardKind kind, std::vector<JointStation>* js) {
  const std::map<int, std::string> why = cardNotIdentifiableSegments(*js, kind, nullptr);
  for (JointStation& j : *js)
    if (why.count(j.segment)) j.casts.clear();
}

/// The walk from a card per station (physical units).
void walkFrom(const std::vector<JointStation>& stations, CardKind kind,
              const std::vector<std::array<double, 5>>& station_start,
              const DeviationCardSettings& s, const JointFitSettings& walk_base,
              DeviationCardFit* out) {
  DeviationCardFit& R = *out;
  const std::array<double, 5> scale = walkScale(kind, s);
  // fitted units are walk steps, so q = 1 and the priors are counted in steps
  std::vector<JointStation> js = stations;
  for (std::size_t k = 0; k < js.size(); ++k) {
    JointStation& j = js[k];
    j.card_five_term = kind == CardKind::kFiveTerm;
    j.card_scale = scale;
    j.start.assign(5, 0.0);
    for (int i = 0; i < 5; ++i) j.start[i] = station_start[k][i] / scale[i];
    if (kind == CardKind::kPhysical && j.H_nT > 0) {
      // keep the start inside the card's domain at this station's H
      const double b = std::hypot(j.start[1], j.start[2]) * scale[1] / (0.8 * j.H_nT);
      if (b > 1) {
        j.start[1] /= b;
        j.start[2] /= b;
      }
    }
  }
  dropUnidentifiableSegments(kind, &js);
  JointFitSettings ws = walk_base;
  // the LADCP's own evidence through the card's first harmonic, as in the
  // sinusoid's and the hard-iron walk (docs/design.md §11)
  ws.heading_oscillation = walk_base.heading_oscillation;
  ws.loss = s.loss;
  ws.loss_scale_cm_s = s.loss_scale_cm_s;
  ws.auto_q = false;
  ws.q_deg = 1.0;
  ws.zero_prior_deg = s.zero_steps;
  ws.drift_prior = s.drift_steps_per_day;
  ws.start = JointStart::kGrid;
  ws.noise_from_start = false;
  R.walk = fitJointDeviationCard(js, ws);
  R.walk_done = true;
  R.station.resize(stations.size());
  for (std::size_t k = 0; k < stations.size(); ++k) {
    const JointStationFit& f = R.walk.station[k];
    if (f.x.size() != 5) {  // not identifiable there (f.covariance_note says why)
      R.station[k].p.fill(NAN);
      continue;
    }
    R.station[k] = toPhysical(f.x.data(), f.cov.size() == 25 ? f.cov.data() : f.x.data(),
                              f.cov.size() == 25, scale);
  }
}

}  // namespace

DeviationCardFit fitDeviationCard(const std::vector<JointStation>& stations, int segments,
                                  CardKind kind, const std::vector<std::array<double, 5>>& start,
                                  const DeviationCardSettings& s,
                                  const JointFitSettings& walk_base) {
  silenceCeresLogging();
  const auto t0 = std::chrono::steady_clock::now();
  DeviationCardFit R;
  R.kind = kind;
  std::string why;
  if (!s.IsValid(&why)) throw std::invalid_argument("fitDeviationCard: " + why);
  const std::array<double, 5> scale = walkScale(kind, s);
  std::vector<std::array<double, 5>> ended;
  fitPerSegment(stations, segments, kind, start, s, scale, &R, &ended);
  R.station.resize(stations.size());
  std::vector<std::array<double, 5>> station_start(stations.size(), {{0, 0, 0, 0, 0}});
  for (std::size_t k = 0; k < stations.size(); ++k) {
    const int g = stations[k].segment;
    if (g < 0 || g >= segments) continue;
    R.station[k] = R.segment[g].estimate;
    station_start[k] = ended[g];
  }
  if (s.walk && !stations.empty()) walkFrom(stations, kind, station_start, s, walk_base, &R);
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

DeviationCardFit fitDeviationCardWalk(const std::vector<JointStation>& stations, CardKind kind,
                                      const std::vector<std::array<double, 5>>& station_start,
                                      const DeviationCardSettings& settings,
                                      const JointFitSettings& walk_base) {
  const auto t0 = std::chrono::steady_clock::now();
  DeviationCardFit R;
  R.kind = kind;
  R.converged = true;  // no per-segment solve
  if (!stations.empty() && station_start.size() == stations.size())
    walkFrom(stations, kind, station_start, settings, walk_base, &R);
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

}  // namespace compasscal
