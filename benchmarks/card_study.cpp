// The deviation-card study: for each scenario and seed (none used by the
// tests), per segment: the recommended model, the RMS error of its first
// harmonic against the truth as a ratio to the grid's, and, where the
// simulated card is constant within the segment, whether the per-segment
// physical card's identifiable parameters (hard iron b*, symmetric
// trace-free soft iron E*, total constant c) lie inside their 95% regions
// (chi^2 with 2, 2 and 1 degrees of freedom).
//   build/card_study [configs folder] [scenario names...] [seeds...]
// (default scenario sim_softiron; default seeds 601..610)
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "compasscal/app/cruise_run.h"
#include "compasscal/core/deviation_card.h"
#include "compasscal/simulate/scenario.h"
#include "simulated_cruise.h"

using namespace compasscal;


namespace {

/// x^T C^-1 x for the 2x2 block (i, j) of a 5x5 covariance.
double chi2Pair(const CardEstimate& e, int i, int j, double di, double dj) {
  const double a = e.cov[i * 5 + i], b = e.cov[i * 5 + j], d = e.cov[j * 5 + j];
  const double det = a * d - b * b;
  return (d * di * di - 2 * b * di * dj + a * dj * dj) / det;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<unsigned> default_seeds;
  for (unsigned s = 601; s <= 610; ++s) default_seeds.push_back(s);
  const compasscal_bench::StudyArguments args =
      compasscal_bench::studyArguments(argc, argv, {"sim_softiron"}, default_seeds);
  for (const std::string& name : args.names) {
    Scenario sc;
    if (!compasscal_bench::readStudyScenario("card_study", args.folder, name, &sc)) return 1;
    std::printf("\n== %s (%d stations) ==\n", name.c_str(), sc.totalStations());
    std::printf("%-6s %-12s %4s %-15s | %8s %8s %8s %8s | %6s | %5s %5s %5s\n", "seed", "segment",
                "n", "recommended", "rms_grid", "rms_jnt", "rms_hi", "rms_rec", "ratio", "b_in",
                "E_in", "c_in");
    int seg_n = 0, b_in = 0, e_in = 0, c_in = 0, card_segments = 0;
    double worst_ratio = 0;
    for (unsigned seed : args.seeds) {
      const CruiseConfig c = compasscal_bench::simulatedCruise(sc, seed);
      RunOptions o;
      const CruiseResult R = runCruise(c, o);
      for (std::size_t g = 0; g < c.segments.size(); ++g) {
        const std::string& seg = c.segments[g].name;
        auto rms = [&](const char* est) {
          for (const auto& e : R.ab_errors)
            if (e.segment == seg && e.estimator == est) return e.rms_deg;
          return static_cast<double>(NAN);
        };
        const double ratio = rms("recommended") / rms("grid");
        worst_ratio = std::max(worst_ratio, ratio);
        ++seg_n;
        // the simulated card, if constant over the segment
        const CompassSpec& comp = sc.compasses[g];
        const bool constant = comp.from_field && comp.bf_start_nT == comp.bf_end_nT &&
                              comp.br_start_nT == comp.br_end_nT &&
                              comp.soft_iron_start == comp.soft_iron_end;
        std::string in[3] = {"-", "-", "-"};
        if (constant && R.choice.card_done && g < R.choice.card.segment.size() &&
            R.choice.card.segment[g].estimate.cov_ok) {
          const DeviationCard t = deviationCardFromPhysics(comp.soft_iron_start.data(),
                                                           comp.bf_start_nT, comp.br_start_nT,
                                                           comp.mounting_deg);
          const CardEstimate& e = R.choice.card.segment[g].estimate;
          const bool bi = chi2Pair(e, 1, 2, e.p[1] - t.bf_nT, e.p[2] - t.br_nT) < 5.991;
          const bool ei = chi2Pair(e, 3, 4, e.p[3] - t.soft_diag, e.p[4] - t.soft_off) < 5.991;
          const bool ci = std::fabs(e.p[0] - t.constant_deg) < 1.96 * e.sd(0);
          ++card_segments;
          b_in += bi;
          e_in += ei;
          c_in += ci;
          in[0] = bi ? "yes" : "NO";
          in[1] = ei ? "yes" : "NO";
          in[2] = ci ? "yes" : "NO";
        }
        std::printf("%-6u %-12s %4d %-15s | %8.2f %8.2f %8.2f %8.2f | %6.3f | %5s %5s %5s\n", seed,
                    seg.c_str(), c.segments[g].last_station - c.segments[g].first_station + 1,
                    R.choice.recommended.size() > g ? R.choice.recommended[g].c_str() : "",
                    rms("grid"), rms("joint"), rms("hard_iron"), rms("recommended"), ratio,
                    in[0].c_str(), in[1].c_str(), in[2].c_str());
      }
      std::fflush(stdout);
    }
    std::printf("%s: %d segments, worst rms_rec/rms_grid %.3f", name.c_str(), seg_n, worst_ratio);
    if (card_segments > 0)
      std::printf("; card inside its 95%% region in %d segments: b %.3f, E %.3f, c %.3f",
                  card_segments, double(b_in) / card_segments, double(e_in) / card_segments,
                  double(c_in) / card_segments);
    std::printf("\n");
  }
  return 0;
}
