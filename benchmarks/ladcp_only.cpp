// The calibration without a shipboard ADCP, beside the SADCP-based one
// (docs/design.md §11), on seeds no test uses:
//   - single-head scenarios (in memory): per scenario, pooled over the seeds,
//     the joint (a, b) error per component (RMS over stations whose package
//     spun, and over all) and the 95% coverage, with SADCP and without;
//   - the dual-head raw scenario (PD0 + CNV files in a temporary folder):
//     the up head's own (a, b) error against its truth, the error of taking
//     the down head's correction for it, the down head's and the grid's,
//     and both heads' coverage, with SADCP and without.
//   build/ladcp_only [configs folder] [scenario names...] [seeds...]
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

using namespace compasscal;

namespace {

struct Pool {
  double n = 0, aa = 0, bb = 0, in = 0, nc = 0;  // stations, sum da^2, db^2; coverage
  void add(const JointStationFit& f, double a_t, double b_t) {
    ++n;
    aa += std::pow(f.a_deg - a_t, 2);
    bb += std::pow(f.b_deg - b_t, 2);
    if (std::isfinite(f.sa_deg)) {
      ++nc;
      in += inside95(a_t - f.a_deg, b_t - f.b_deg, f);
    }
  }
  void print(const char* what) const {
    std::printf("  %-34s n %4.0f  rms_a %5.2f  rms_b %5.2f  cov95 %.3f (%.0f)\n", what, n,
                std::sqrt(aa / n), std::sqrt(bb / n), nc ? in / nc : NAN, nc);
  }
};

CruiseResult run(CruiseConfig c) {
  RunOptions o;
  return runCruise(c, o);
}

void singleHead(const Scenario& sc, const std::vector<unsigned>& seeds) {
  Pool spin[2], all[2];  // [with SADCP, without]
  for (unsigned seed : seeds) {
    CruiseConfig c;
    c.simulate = true;
    c.scenario = sc;
    c.scenario.seed = seed;
    int first = 1;
    for (const auto& comp : sc.compasses) {
      c.segments.push_back({comp.name, first, first + comp.stations - 1});
      first += comp.stations;
    }
    for (int w = 0; w < 2; ++w) {
      c.use_sadcp = w == 0;
      const CruiseResult R = run(c);
      for (const auto& st : R.stations) {
        if (!st.in_joint || !st.has_truth) continue;
        all[w].add(st.joint, st.truth.a_deg, st.truth.b_deg);
        if (st.truth.package == "spin") spin[w].add(st.joint, st.truth.a_deg, st.truth.b_deg);
      }
    }
  }
  spin[0].print("with SADCP, spinning stations");
  spin[1].print("without SADCP, spinning stations");
  all[0].print("with SADCP, all stations");
  all[1].print("without SADCP, all stations");
}

void dualHead(const std::string& path, const Scenario& sc, const std::vector<unsigned>& seeds) {
  Pool up[2], up_as_down[2], down[2], grid;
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
  }
  grid.print("down head, grid (with SADCP)");
}

}  // namespace

int main(int argc, char** argv) {
  const std::string folder = argc > 1 ? argv[1] : "configs";
  std::vector<unsigned> seeds;
  std::vector<std::string> names;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (!a.empty() && a.find_first_not_of("0123456789") == std::string::npos)
      seeds.push_back(static_cast<unsigned>(std::stoul(a)));
    else
      names.push_back(a);
  }
  if (seeds.empty()) seeds = {404, 505, 606};
  if (names.empty()) names = {"sim_kn9611", "sim_kn9705", "sim_kn9710", "sim_dualhead_raw"};
  for (const auto& name : names) {
    const std::string path = folder + "/" + name + ".yaml";
    Scenario sc;
    try {
      sc = readScenario(path);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "ladcp_only: %s\n", e.what());
      return 1;
    }
    std::printf("\n== %s (%d stations, %zu seeds) ==\n", name.c_str(), sc.totalStations(),
                seeds.size());
    if (sc.up_looker) dualHead(path, sc, seeds);
    else singleHead(sc, seeds);
  }
  std::printf("\nrms_a, rms_b: RMS error per component against the truth, deg; cov95: fraction of"
              " stations whose truth lies in the 95%% ellipse (stations with a sigma).\n");
  return 0;
}
