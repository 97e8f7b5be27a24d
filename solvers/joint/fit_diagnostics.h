// Internal to solvers/joint: what the Ceres fits share besides their cost
// functions: Ceres' (glog's) own logging kept off the user's terminal, and
// whether a heading-dependent model is identifiable from a set of stations.
#pragma once

#include <ceres/covariance.h>
#include <ceres/crs_matrix.h>
#include <ceres/problem.h>
#include <dlfcn.h>
#include <glog/logging.h>
#include <suitesparse/SuiteSparse_config.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

#include "compasscal/reduce/virtual_cast.h"

namespace compasscal {

/// Ceres reports through glog (its trust-region and covariance code log
/// failures at ERROR level to stderr before the caller sees them); the
/// library prints nothing, so only FATAL passes.  SuiteSparse (CHOLMOD,
/// SPQR: Ceres' sparse Cholesky and QR) prints its warnings and errors to
/// stdout through SuiteSparse_config.printf_func; that pointer is cleared
/// (looked up at run time, so no link of our own to SuiteSparse).  The
/// failures come back to the caller as termination messages and
/// covariance notes.
inline void silenceCeresLogging() {
  static std::once_flag once;
  std::call_once(once, [] {
    FLAGS_minloglevel = google::GLOG_FATAL;
    if (void* config = dlsym(RTLD_DEFAULT, "SuiteSparse_config"))
      static_cast<SuiteSparse_config_struct*>(config)->printf_func = nullptr;
  });
}

/// ceres::Covariance::Compute, but false without calling it where the
/// Jacobian (loss applied) or the residuals are not finite: its dense SVD
/// crashed on a NaN (a fit started at or ending outside its model's
/// domain), and a covariance there means nothing.
inline bool computeCovarianceIfFinite(
    ceres::Covariance* cov, const std::vector<std::pair<const double*, const double*>>& blocks,
    ceres::Problem* problem) {
  ceres::Problem::EvaluateOptions eo;
  eo.apply_loss_function = true;
  std::vector<double> r;
  ceres::CRSMatrix J;
  if (!problem->Evaluate(eo, nullptr, &r, nullptr, &J)) return false;
  for (double v : r)
    if (!std::isfinite(v)) return false;
  for (double v : J.values)
    if (!std::isfinite(v)) return false;
  return cov->Compute(blocks, problem);
}

/// The covariance of the few parameters of a per-segment fit, loss applied,
/// by dense SVD: never SuiteSparse's QR, which prints its failures to
/// stdout (CHOLMOD) where the library must print nothing.
inline ceres::Covariance::Options segmentCovarianceOptions() {
  ceres::Covariance::Options co;
  co.apply_loss_function = true;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = 0;
  return co;
}

/// The headings sampled by the contributing ensembles (nonzero weight) of a
/// set of stations' virtual casts, in degrees of the circle: 10 x the number
/// of 10-degree bins with at least one ensemble, in [0, 360].  head: -1
/// every ensemble; 0 the first head's, 1 the second's (the last
/// second_count of each cast).  (The fits ask it of every segment at every
/// fold of the model choice: it stops once every bin is filled, and tests a
/// weight for zero without its modulus, which took 5% of a run's time in
/// hypot.)
inline double headingCoverageDeg(const std::vector<const std::vector<const VirtualCast*>*>& stations,
                                 int head = -1) {
  bool bin[36] = {};
  int n = 0;
  for (const auto* casts : stations)
    for (const VirtualCast* c : *casts) {
      const std::size_t m = c->heading_deg.size();
      const std::size_t first_second = m - std::min(c->second_count, m);
      const std::size_t from = head == 1 ? first_second : 0;
      const std::size_t to = head == 0 ? first_second : m;
      for (std::size_t j = from; j < to; ++j) {
        const double h = c->heading_deg[j];
        if (!std::isfinite(h) || (j < c->weight.size() && c->weight[j] == Complex(0.0, 0.0)))
          continue;
        const int b = static_cast<int>(std::floor(wrap360(h) / 10.0)) % 36;
        n += !bin[b];
        bin[b] = true;
        if (n == 36) return 360.0;
      }
    }
  return 10.0 * n;
}

/// A heading-dependent model (first harmonic or more) needs this many
/// stations and this much of the circle (docs/design.md §4.3).
constexpr int kMinStationsHeadingModel = 3;
constexpr double kMinHeadingCoverageDeg = 90.0;

/// A deviation card (five parameters, a second harmonic among them) needs
/// this many stations and headings over this much of the circle: a second
/// harmonic (period 180 deg) is told from the first and the constant only
/// over at least half the circle (docs/design.md §11).
constexpr int kMinStationsCard = 5;
constexpr double kMinHeadingCoverageCardDeg = 180.0;

/// Empty when identifiable, else the reason (stations and heading coverage).
/// model: what needs them, e.g. "a heading-dependent model".
inline std::string notIdentifiable(int stations, double coverage_deg,
                                   int min_stations = kMinStationsHeadingModel,
                                   double min_coverage_deg = kMinHeadingCoverageDeg,
                                   const char* model = "a heading-dependent model") {
  if (stations >= min_stations && coverage_deg >= min_coverage_deg) return "";
  // the condition that fails is marked, so that a wide coverage beside too
  // few stations does not read as the cause
  const bool few = stations < min_stations, narrow = !(coverage_deg >= min_coverage_deg);
  char b[280];
  std::snprintf(b, sizeof b,
                "not identifiable: %d station%s%s, headings cover %.0f deg of the circle%s (%s "
                "needs >= %d stations and >= %.0f deg)",
                stations, stations == 1 ? "" : "s", few ? " (too few)" : "", coverage_deg,
                narrow ? " (too little)" : "", model, min_stations, min_coverage_deg);
  return b;
}

/// A first-order sigma of (a, b) above this (deg, the fit's noise scale
/// applied) from the SADCP comparison, with no heading-oscillation
/// evidence: the comparison sees the heading dependence only to second
/// order.  Measured (the 18-station kn9710, seeds 1042-1057): 1-5 deg where
/// some station kited or gave the evidence, 22 deg in a segment whose four
/// stations all spun without it (docs/design.md §3).
constexpr double kSecondOrderOnlySigmaDeg = 10.0;

/// Empty, or the reason a heading-dependent model is not identifiable where
/// the SADCP comparison's first-order sigma is sigma_deg and no station gives
/// oscillation evidence: a spinning cast's mean sees the first harmonic only
/// through J_0 of its amplitude, never its phase (a ring-shaped likelihood
/// that no ellipse describes).
inline std::string seenOnlyToSecondOrder(double sigma_deg) {
  if (!(sigma_deg > kSecondOrderOnlySigmaDeg)) return "";
  char why[64] = "no first-order information";
  if (std::isfinite(sigma_deg))
    std::snprintf(why, sizeof why, "first-order sigma %.0f deg, > %.0f", sigma_deg,
                  kSecondOrderOnlySigmaDeg);
  return std::string("not identifiable: no station kited and none gave heading-oscillation "
                     "evidence, so the SADCP comparison sees the heading dependence only to "
                     "second order (") + why + ")";
}

/// The same for a deviation card.
inline std::string cardNotIdentifiable(int stations, double coverage_deg) {
  return notIdentifiable(stations, coverage_deg, kMinStationsCard, kMinHeadingCoverageCardDeg,
                         "a deviation card");
}

}  // namespace compasscal
