// The grid-vs-joint comparison: for the paper-like scenarios and several
// seeds (none used by the tests), in one run, per scenario and segment: RMS
// error of (a, b) against the truth for grid and joint, Table 1 mean
// magnitude for orig, grid, joint, constant and truth, 95% coverage of the
// joint covariances, and wall time of grid and joint on the same data.
//   build/grid_vs_joint [configs folder] [scenario names...] [seeds...]
// (default scenarios sim_kn9611, sim_kn9705, sim_kn9710; default seeds
// 101 202 303; an argument of digits only is a seed)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <map>
#include <string>
#include <vector>

#include "compasscal/app/cruise_run.h"
#include "compasscal/simulate/scenario.h"
#include "simulated_cruise.h"

using namespace compasscal;

int main(int argc, char** argv) {
  const compasscal_bench::StudyArguments args = compasscal_bench::studyArguments(
      argc, argv, {"sim_kn9611", "sim_kn9705", "sim_kn9710"}, {101, 202, 303});
  for (const std::string& name_s : args.names) {
    const char* name = name_s.c_str();
    Scenario sc;
    if (!compasscal_bench::readStudyScenario("grid_vs_joint", args.folder, name_s, &sc)) return 1;
    std::printf("\n== %s (%d stations) ==\n", name, sc.totalStations());
    std::printf("%-6s %-12s %4s | %8s %8s %8s | %6s %6s %6s %6s %6s | %6s | %8s %8s %8s %6s\n",
                "seed", "segment", "n", "rms_grid", "rms_jnt", "rms_hi", "orig", "grid", "joint",
                "const", "truth", "cov95", "t_grid", "t_joint", "(t_cov)", "ratio");
    // pooled over the seeds, per segment: stations, station-weighted sums of
    // rms_grid^2 and rms_joint^2, the worst joint / truth Table 1 ratio
    struct Pool {
      double n = 0, g2 = 0, j2 = 0, h2 = 0, worst_t1 = 0;
    };
    std::map<std::string, Pool> pool;
    std::vector<std::string> order;
    double cov_in = 0, cov_n = 0, hi_in = 0, hi_n = 0, worst_ratio = INFINITY;
    for (unsigned seed : args.seeds) {
      CruiseConfig c = compasscal_bench::simulatedCruise(sc, seed);
      // tridiagonal (default) or ceres: the covariance method of the joint fit
      if (const char* cov = std::getenv("COMPASSCAL_COVARIANCE"))
        if (!parseEnum(cov, &c.joint.covariance))
          throw std::invalid_argument(std::string("COMPASSCAL_COVARIANCE must be ") +
                                      enumChoices<CovarianceMethod>());
      RunOptions o;
      const CruiseResult R = runCruise(c, o);
      auto mag = [&](const std::string& seg, FitModel m) {
        for (const auto& r : R.table1)
          if (r.segment == seg && r.model == m && r.cast == CastWindow::kMean) return r.mean_mag;
        return static_cast<double>(NAN);
      };
      cov_in += R.joint_coverage95 * R.joint_coverage_stations;
      cov_n += R.joint_coverage_stations;
      if (R.hard_iron_coverage_stations > 0) {
        hi_in += R.hard_iron_coverage95 * R.hard_iron_coverage_stations;
        hi_n += R.hard_iron_coverage_stations;
      }
      worst_ratio = std::min(worst_ratio, R.timings_s.at("grid") / R.timings_s.at("joint"));
      for (const auto& seg : c.segments) {
        double rg = NAN, rj = NAN, rh = NAN;
        int n = 0;
        for (const auto& e : R.ab_errors)
          if (e.segment == seg.name) {
            if (e.estimator == "grid") rg = e.rms_deg;
            if (e.estimator == "joint") rj = e.rms_deg;
            if (e.estimator == "hard_iron") rh = e.rms_deg;
            n = e.n;
          }
        std::printf("%-6u %-12s %4d | %8.2f %8.2f %8.2f | %6.2f %6.2f %6.2f %6.2f %6.2f | %6.3f | "
                    "%8.4f %8.4f %8.4f %6.1f\n",
                    seed, seg.name.c_str(), n, rg, rj, rh, mag(seg.name, FitModel::kOrig),
                    mag(seg.name, FitModel::kGrid), mag(seg.name, FitModel::kJoint),
                    mag(seg.name, FitModel::kConstant), mag(seg.name, FitModel::kTruth),
                    R.joint_coverage95, R.timings_s.at("grid"), R.timings_s.at("joint"),
                    R.joint.seconds_covariance, R.timings_s.at("grid") / R.timings_s.at("joint"));
        if (!pool.count(seg.name)) order.push_back(seg.name);
        Pool& P = pool[seg.name];
        P.n += n;
        P.g2 += n * rg * rg;
        P.j2 += n * rj * rj;
        P.h2 += n * rh * rh;
        P.worst_t1 = std::max(P.worst_t1,
                              mag(seg.name, FitModel::kJoint) / mag(seg.name, FitModel::kTruth));
      }
    }
    std::printf("pooled over %zu seeds:\n", args.seeds.size());
    for (const auto& name : order) {
      const Pool& P = pool[name];
      std::printf("  %-12s rms_joint/rms_grid %.2f, rms_hi/rms_grid %.2f (sqrt of the station-"
                  "weighted mean squares); worst joint/truth Table 1 %.2f\n",
                  name.c_str(), std::sqrt(P.j2 / P.g2), std::sqrt(P.h2 / P.g2), P.worst_t1);
    }
    std::printf("  cov95 %.3f over %.0f stations; lowest t_grid/t_joint %.1f\n", cov_in / cov_n,
                cov_n, worst_ratio);
    if (hi_n > 0)
      std::printf("  hard-iron walk: true field inside its 95%% ellipse at %.3f of %.0f stations\n",
                  hi_in / hi_n, hi_n);
  }
  std::printf("\nrms_*: sqrt(mean((a-a_t)^2+(b-b_t)^2)) deg (rms_hi: first harmonic of the hard-iron"
              " fit);\norig..truth: Table 1 mean |LADCP-SADCP|,"
              " mean cast, cm/s;\ncov95: fraction of the cruise's stations whose truth lies in the joint"
              " 95%% ellipse; t_*: wall seconds on the same reduced data;\n(t_cov): the part of t_joint"
              " spent on the covariance blocks (method: COMPASSCAL_COVARIANCE, default tridiagonal).\n");
  return 0;
}
