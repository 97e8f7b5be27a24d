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
#include <stdexcept>

namespace compasscal {

std::shared_ptr<const StationHeadings> prepareStationHeadings(
    const std::vector<const VirtualCast*>& casts) {
  return std::make_shared<const StationHeadings>(casts);
}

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
  // per segment: the weakest H and which stations identify the field
  std::vector<double> min_H(segments, INFINITY);
  std::vector<std::vector<const std::vector<const VirtualCast*>*>> seg_casts(segments);
  for (const auto& k : st) {
    if (k.segment < 0 || k.segment >= segments || !(k.H_nT > 0) || k.casts.empty()) continue;
    min_H[k.segment] = std::min(min_H[k.segment], k.H_nT);
    seg_casts[k.segment].push_back(&k.casts);
  }
  std::vector<std::array<double, 2>> x(segments);
  std::vector<bool> fitted(segments, false);
  for (int g = 0; g < segments; ++g) {
    x[g] = {g < static_cast<int>(start_bf.size()) ? start_bf[g] : 0.0,
            g < static_cast<int>(start_br.size()) ? start_br[g] : 0.0};
    // start inside |b| < 0.9 H at every station: the exact model is
    // undefined at |b| >= H, where Ceres' first evaluation would fail
    const double over = std::hypot(x[g][0], x[g][1]) / (0.9 * min_H[g]);
    if (over > 1) x[g] = {x[g][0] / over, x[g][1] / over};
    const int n = static_cast<int>(seg_casts[g].size());
    R.segment[g].note = n == 0 ? "no station in this segment"
                               : notIdentifiable(n, headingCoverageDeg(seg_casts[g]));
    fitted[g] = n > 0 && R.segment[g].note.empty();
    if (!fitted[g]) {
      R.segment[g].bf_nT = R.segment[g].br_nT = NAN;
      R.segment[g].stations = n;
    }
  }
  ceres::Problem problem;
  std::vector<HardIronMisfitCore*> functors;
  for (const auto& k : st) {
    if (k.segment < 0 || k.segment >= segments || !(k.H_nT > 0) || k.casts.empty()) continue;
    if (!fitted[k.segment]) continue;
    auto* f = new HardIronMisfitCore;
    f->init(k.casts, k.H_nT, 1.0, k.headings);
    functors.push_back(f);
    double sig = INFINITY;
    for (const auto* c : k.casts) sig = std::min(sig, c->sadcp_sigma);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<HardIronMisfitCore, ceres::DYNAMIC, 2>(
                                 f, 2 * static_cast<int>(k.casts.size())),
                             makeCeresLoss(s.loss, s.loss_scale_cm_s, sig), x[k.segment].data());
    ++R.segment[k.segment].stations;
  }
  if (problem.NumResidualBlocks() == 0) {
    R.termination = "no segment with an identifiable field";
    return R;
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;  // 2 parameters per segment
  so.max_num_iterations = s.max_iterations;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  R.converged = summary.termination_type == ceres::CONVERGENCE;
  R.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " +
                  summary.message;
  R.iterations = static_cast<int>(summary.iterations.size());
  // noise level from the data chi^2 (no loss) and 2 parameters per segment
  double chi2 = 0;
  int m = 0, p = 0;
  for (const auto* f : functors) m += 2 * static_cast<int>(f->casts.size());
  for (int g = 0; g < segments; ++g) p += fitted[g] ? 2 : 0;
  {
    ceres::Problem::EvaluateOptions eo;
    eo.apply_loss_function = false;
    double cost = 0;
    problem.Evaluate(eo, &cost, nullptr, nullptr, nullptr);
    chi2 = 2 * cost;
  }
  R.noise_scale = std::sqrt(std::max(chi2 / std::max(1, m - p), 1e-12));
  ceres::Covariance::Options co;
  co.apply_loss_function = true;
  co.algorithm_type = ceres::DENSE_SVD;  // 2 parameters per segment
  co.null_space_rank = 0;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks;
  for (int g = 0; g < segments; ++g)
    if (fitted[g]) blocks.emplace_back(x[g].data(), x[g].data());
  const bool cov_ok = cov.Compute(blocks, &problem);
  for (int g = 0; g < segments; ++g) {
    HardIronSegmentFit& f = R.segment[g];
    if (!fitted[g]) continue;
    f.bf_nT = x[g][0];
    f.br_nT = x[g][1];
    double C[4];
    if (!R.converged) {
      f.note = "not converged: " + R.termination;
      continue;
    }
    if (!cov_ok || !cov.GetCovarianceBlock(x[g].data(), x[g].data(), C)) {
      f.note = "covariance not computable (field poorly determined)";
      continue;
    }
    const double s2 = R.noise_scale * R.noise_scale;
    f.sbf_nT = std::sqrt(C[0] * s2);
    f.sbr_nT = std::sqrt(C[3] * s2);
    f.rho = C[1] / std::sqrt(C[0] * C[3]);
  }
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

}  // namespace compasscal
