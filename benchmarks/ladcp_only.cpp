// The calibration without a shipboard ADCP, beside the SADCP-based one
// (docs/design.md §11), on seeds no test uses:
//   - single-head scenarios (in memory): per scenario, pooled over the seeds,
//     the joint (a, b) error per component (RMS over stations whose package
//     spun, and over all) and the 95% coverage, with SADCP and without;
//     the hard-iron walk's first harmonic (all stations) and the fraction
//     of stations whose true field is inside its 95% ellipse, where the
//     scenario has a magnetic model; the recommended model's (a, b) and coverage;
//   - the dual-head raw scenario (PD0 + CNV files in a temporary folder):
//     the up head's own (a, b) error against its truth, the error of taking
//     the down head's correction for it, the down head's and the grid's,
//     and both heads' coverage, with SADCP and without; each head's
//     hard-iron field per segment (its first harmonic) against its truth.
//   build/ladcp_only [configs folder] [scenario names...] [seeds...] [--stations=FILE]
// (--stations=FILE: one CSV row per single-head station and fit, to see which
// stations carry the error: truth, the station's own oscillation estimate
// and its sigmas, the joint result and its sigmas)
// (defaults: sim_kn9611 sim_kn9705 sim_kn9710 sim_dualhead_raw; seeds 404 505 606)
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/simulate/scenario.h"
#include "compasscal/simulate/simulator.h"
#include "simulated_cruise.h"

using namespace compasscal;

namespace {

struct Pool {
  double n = 0, aa = 0, bb = 0, in = 0, nc = 0;  // stations, sum da^2, db^2; coverage
  int unknown = 0;  // stations without an estimate (not identifiable there): left out
  void add(const JointStationFit& f, double a_t, double b_t) {
    if (!std::isfinite(f.a_deg) || !std::isfinite(f.b_deg)) {
      ++unknown;
      return;
    }
    ++n;
    aa += std::pow(f.a_deg - a_t, 2);
    bb += std::pow(f.b_deg - b_t, 2);
    if (std::isfinite(f.sa_deg)) {
      ++nc;
      in += inside95(a_t - f.a_deg, b_t - f.b_deg, f);
    }
  }
  void print(const char* what) const {
    std::printf("  %-34s n %4.0f  rms_a %5.2f  rms_b %5.2f  cov95 %.3f (%.0f)", what, n,
                std::sqrt(aa / n), std::sqrt(bb / n), nc ? in / nc : NAN, nc);
    if (unknown > 0) std::printf("  (%d without an estimate)", unknown);
    std::printf("\n");
  }
};

std::FILE* g_stations = nullptr;  // --stations=FILE

void dumpStation(const std::string& scenario, unsigned seed, bool with_sadcp,
                 const StationResult& st) {
  if (!g_stations) return;
  const HeadingOscillation& o = st.reduction.oscillation;
  const double det = o.info[0] * o.info[2] - o.info[1] * o.info[1];
  const double osa = o.ok && det > 0 ? std::sqrt(o.info[2] / det) : NAN;
  const double osb = o.ok && det > 0 ? std::sqrt(o.info[0] / det) : NAN;
  std::fprintf(g_stations,
               "%s,%u,%d,%d,%s,%s,%.3f,%.3f,%.2f,%.3f,%d,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f\n",
               scenario.c_str(), seed, with_sadcp ? 1 : 0, st.number, st.segment.c_str(),
               st.truth.package.c_str(), st.truth.a_deg, st.truth.b_deg,
               st.reduction.package_turns, st.reduction.flow_past_package_ms, o.ok ? 1 : 0,
               o.ok ? o.a_deg : NAN, o.ok ? o.b_deg : NAN, osa, osb, st.joint.a_deg,
               st.joint.b_deg, st.joint.sa_deg, st.joint.sb_deg, st.joint.rho);
}

CruiseResult run(CruiseConfig c) {
  RunOptions o;
  return runCruise(c, o);
}

/// The hard-iron walk's first harmonic at a station (no sigma: its
/// coverage is the true field's, counted apart), false without a field.
bool walkHarmonic(const CruiseResult& R, const StationResult& st, JointStationFit* h) {
  HeadingModel m;
  h->sa_deg = NAN;
  if (!st.hard_iron_walk || !stationHardIronModel(R, st, &m)) return false;
  firstHarmonic(m, &h->a_deg, &h->b_deg);
  return true;
}

void singleHead(const std::string& name, const Scenario& sc, const std::vector<unsigned>& seeds) {
  Pool spin[2], all[2], walk[2], best[2];  // [with SADCP, without]
  double field_in[2] = {0, 0}, field_n[2] = {0, 0};  // true field inside the walk's ellipse
  for (unsigned seed : seeds) {
    CruiseConfig c = compasscal_bench::simulatedCruise(sc, seed);
    for (int w = 0; w < 2; ++w) {
      c.use_sadcp = w == 0;
      const CruiseResult R = run(c);
      for (const auto& st : R.stations) {
        if (!st.in_joint || !st.has_truth) continue;
        dumpStation(name, seed, w == 0, st);
        all[w].add(st.joint, st.truth.a_deg, st.truth.b_deg);
        if (st.truth.package == "spin") spin[w].add(st.joint, st.truth.a_deg, st.truth.b_deg);
        JointStationFit h;
        if (walkHarmonic(R, st, &h)) walk[w].add(h, st.truth.a_deg, st.truth.b_deg);
        // the recommended model's first harmonic with its sigma (where it
        // has one: a segment that nothing informs has none, and its zero
        // correction is no estimate)
        if (st.best.ok && std::isfinite(st.best.sa_deg)) {
          JointStationFit r;
          r.a_deg = st.best.a_deg;
          r.b_deg = st.best.b_deg;
          r.sa_deg = st.best.sa_deg;
          r.sb_deg = st.best.sb_deg;
          r.rho = st.best.rho;
          best[w].add(r, st.truth.a_deg, st.truth.b_deg);
        }
      }
      if (R.hard_iron_coverage_stations > 0) {
        field_in[w] += R.hard_iron_coverage95 * R.hard_iron_coverage_stations;
        field_n[w] += R.hard_iron_coverage_stations;
      }
    }
  }
  spin[0].print("with SADCP, spinning stations");
  spin[1].print("without SADCP, spinning stations");
  all[0].print("with SADCP, all stations");
  all[1].print("without SADCP, all stations");
  best[0].print("with SADCP, recommended model");
  best[1].print("without SADCP, recommended model");
  for (int w = 0; w < 2; ++w) {
    if (walk[w].n == 0) continue;
    walk[w].print(w == 0 ? "with SADCP, hard-iron walk" : "without SADCP, hard-iron walk");
    if (field_n[w] > 0)
      std::printf("  %-34s %.3f of %.0f stations\n", "  its true field in its 95% ellipse",
                  field_in[w] / field_n[w], field_n[w]);
  }
}

void dualHead(const std::string& path, const Scenario& sc, const std::vector<unsigned>& seeds) {
  Pool up[2], up_as_down[2], down[2], grid, up_field[2], down_field[2];
  for (unsigned seed : seeds) {
    Scenario s = sc;
    s.seed = seed;
    const std::string dir = "/tmp/compasscal_ladcp_only_" + std::to_string(::getpid()) + "_" +
                            std::to_string(seed);
    writeSimulatedCruiseRaw(simulateCruise(s), s, dir);
    for (int w = 0; w < 2; ++w) {
      const CruiseConfig read = readCruiseConfig(dir + "/cruise.yaml");
      const CruiseConfig c = w == 1 ? withoutSadcp(read) : read;
      const CruiseResult R = run(c);
      for (const auto& st : R.stations) {
        if (!st.has_up_joint || !st.has_truth || !st.truth.has_up) continue;
        up[w].add(st.up_joint, st.truth.up_a_deg, st.truth.up_b_deg);
        up_as_down[w].add(st.joint, st.truth.up_a_deg, st.truth.up_b_deg);
        down[w].add(st.joint, st.truth.a_deg, st.truth.b_deg);
        // each head's hard-iron field per segment, through its first harmonic
        HeadingModel m;
        JointStationFit h;  // (no sigma: the coverage column stays empty)
        h.sa_deg = NAN;
        if (stationUpHardIronModel(R, st, &m)) {
          firstHarmonic(m, &h.a_deg, &h.b_deg);
          up_field[w].add(h, st.truth.up_a_deg, st.truth.up_b_deg);
        }
        if (stationHardIronModel(R, st, &m)) {
          firstHarmonic(m, &h.a_deg, &h.b_deg);
          down_field[w].add(h, st.truth.a_deg, st.truth.b_deg);
        }
        if (w == 0 && std::isfinite(st.grid_a_deg)) {
          JointStationFit g;
          g.a_deg = st.grid_a_deg;
          g.b_deg = st.grid_b_deg;
          grid.add(g, st.truth.a_deg, st.truth.b_deg);
        }
      }
    }
    std::string rm = "rm -rf '" + dir + "'";
    if (std::system(rm.c_str()) != 0) std::fprintf(stderr, "ladcp_only: could not remove %s\n", dir.c_str());
  }
  (void)path;
  for (int w = 0; w < 2; ++w) {
    std::printf(" %s SADCP:\n", w == 0 ? "with" : "without");
    up[w].print("up head, its own correction");
    up_as_down[w].print("up head, the down head's taken");
    down[w].print("down head");
    up_field[w].print("up head, its own hard-iron field");
    down_field[w].print("down head, its hard-iron field");
  }
  grid.print("down head, grid (with SADCP)");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> plain;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--stations=", 0) != 0) {
      plain.push_back(argv[i]);
      continue;
    }
    g_stations = std::fopen(a.substr(11).c_str(), "w");
    if (!g_stations) {
      std::fprintf(stderr, "ladcp_only: cannot write %s\n", a.substr(11).c_str());
      return 1;
    }
    std::fprintf(g_stations,
                 "scenario,seed,with_sadcp,station,segment,package,a_true,b_true,turns,flow_ms,"
                 "osc_ok,osc_a,osc_b,osc_sa,osc_sb,a,b,sa,sb,rho\n");
  }
  const compasscal_bench::StudyArguments args = compasscal_bench::studyArguments(
      static_cast<int>(plain.size()), plain.data(), {"sim_kn9611", "sim_kn9705", "sim_kn9710", "sim_dualhead_raw"}, {404, 505, 606});
  const std::vector<unsigned>& seeds = args.seeds;
  for (const auto& name : args.names) {
    const std::string path = args.folder + "/" + name + ".yaml";
    Scenario sc;
    if (!compasscal_bench::readStudyScenario("ladcp_only", args.folder, name, &sc)) return 1;
    std::printf("\n== %s (%d stations, %zu seeds) ==\n", name.c_str(), sc.totalStations(),
                seeds.size());
    if (sc.up_looker) dualHead(path, sc, seeds);
    else singleHead(name, sc, seeds);
  }
  std::printf("\nrms_a, rms_b: RMS error per component against the truth, deg; cov95: fraction of"
              " stations whose truth lies in the 95%% ellipse (stations with a sigma).\n");
  if (g_stations) std::fclose(g_stations);
  return 0;
}
