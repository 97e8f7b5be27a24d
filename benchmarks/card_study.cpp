// The deviation-card study: for each scenario and seed (none used by the
// tests), per segment: the recommended model, the RMS error of its first
// harmonic against the truth as a ratio to the grid's, and, where the
// simulated card is constant within the segment, whether the per-segment
// physical card's identifiable parameters (hard iron b*, symmetric
// trace-free soft iron E*, total constant c) lie inside their 95% regions
// (chi^2 with 2, 2 and 1 degrees of freedom), with each Mahalanobis d^2,
// the physical card walk's own first-harmonic error whether recommended or
// not (rms_card),
// and, per scenario, the median d^2 over chi^2's median (the factor by which
// the regions' variances are too small, > 1, or too large, < 1).
//   build/card_study [configs folder] [scenario names...] [seeds...]
// (default scenario sim_softiron; default seeds 601..610; --lowest:
// model.compare.rule lowest instead of one_se)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "compasscal/app/cruise_run.h"
#include "compasscal/app/model_choice.h"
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

/// RMS (a, b) error against the truth of the named model's first harmonic
/// over a segment's stations (deg), NaN where it serves none.
double modelRmsDeg(const CruiseResult& R, int segment, const std::string& model) {
  double s = 0;
  int n = 0;
  for (const StationResult& st : R.stations) {
    if (st.segment_index != segment || !st.in_joint || !st.has_truth) continue;
    const ModelCorrection m = stationCorrection(R, st, model, false);
    if (!m.ok || !std::isfinite(m.a_deg)) continue;
    s += std::pow(m.a_deg - st.truth.a_deg, 2) + std::pow(m.b_deg - st.truth.b_deg, 2);
    ++n;
  }
  return n ? std::sqrt(s / n) : NAN;
}

/// The median of v over the median of chi^2 with k degrees of freedom.
double medianRatio(std::vector<double> v, double chi2_median) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2] / chi2_median;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<unsigned> default_seeds;
  for (unsigned s = 601; s <= 610; ++s) default_seeds.push_back(s);
  std::vector<char*> rest;
  bool lowest = false;
  for (int i = 0; i < argc; ++i) {
    if (std::string(argv[i]) == "--lowest") lowest = true;
    else rest.push_back(argv[i]);
  }
  const compasscal_bench::StudyArguments args = compasscal_bench::studyArguments(
      static_cast<int>(rest.size()), rest.data(), {"sim_softiron"}, default_seeds);
  for (const std::string& name : args.names) {
    Scenario sc;
    if (!compasscal_bench::readStudyScenario("card_study", args.folder, name, &sc)) return 1;
    std::printf("\n== %s (%d stations) ==\n", name.c_str(), sc.totalStations());
    std::printf("%-6s %-12s %4s %-15s | %8s %8s %8s %8s %8s | %6s | %5s %5s %5s | %6s %6s %6s\n",
                "seed", "segment", "n", "recommended", "rms_grid", "rms_jnt", "rms_hi", "rms_card",
                "rms_rec",
                "ratio", "b_in", "E_in", "c_in", "b_d2", "E_d2", "c_d2");
    std::vector<double> b_d2s, e_d2s, c_d2s;
    int seg_n = 0, b_in = 0, e_in = 0, c_in = 0, card_segments = 0;
    double worst_ratio = 0;
    for (unsigned seed : args.seeds) {
      CruiseConfig c = compasscal_bench::simulatedCruise(sc, seed);
      if (lowest) c.compare.rule = ChoiceRule::kLowest;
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
        double d2[3] = {NAN, NAN, NAN};
        if (constant && R.choice.card_done && g < R.choice.card.segment.size() &&
            R.choice.card.segment[g].estimate.cov_ok) {
          const DeviationCard t = deviationCardFromPhysics(comp.soft_iron_start.data(),
                                                           comp.bf_start_nT, comp.br_start_nT,
                                                           comp.mounting_deg);
          const CardEstimate& e = R.choice.card.segment[g].estimate;
          d2[0] = chi2Pair(e, 1, 2, e.p[1] - t.bf_nT, e.p[2] - t.br_nT);
          d2[1] = chi2Pair(e, 3, 4, e.p[3] - t.soft_diag, e.p[4] - t.soft_off);
          d2[2] = std::pow((e.p[0] - t.constant_deg) / e.sd(0), 2);
          const bool bi = d2[0] < 5.991, ei = d2[1] < 5.991, ci = d2[2] < 1.96 * 1.96;
          b_d2s.push_back(d2[0]);
          e_d2s.push_back(d2[1]);
          c_d2s.push_back(d2[2]);
          ++card_segments;
          b_in += bi;
          e_in += ei;
          c_in += ci;
          in[0] = bi ? "yes" : "NO";
          in[1] = ei ? "yes" : "NO";
          in[2] = ci ? "yes" : "NO";
        }
        std::printf(
            "%-6u %-12s %4d %-15s | %8.2f %8.2f %8.2f %8.2f %8.2f | %6.3f | %5s %5s %5s | %6.1f %6.1f "
            "%6.1f\n",
            seed, seg.c_str(), c.segments[g].last_station - c.segments[g].first_station + 1,
            R.choice.recommended.size() > g ? R.choice.recommended[g].c_str() : "", rms("grid"),
            rms("joint"), rms("hard_iron"),
            R.choice.card_done ? modelRmsDeg(R, static_cast<int>(g), "deviation_card") : NAN,
            rms("recommended"), ratio, in[0].c_str(),
            in[1].c_str(), in[2].c_str(), d2[0], d2[1], d2[2]);
      }
      std::fflush(stdout);
    }
    std::printf("%s: %d segments, worst rms_rec/rms_grid %.3f", name.c_str(), seg_n, worst_ratio);
    if (card_segments > 0)
      std::printf("; card inside its 95%% region in %d segments: b %.3f, E %.3f, c %.3f",
                  card_segments, double(b_in) / card_segments, double(e_in) / card_segments,
                  double(c_in) / card_segments);
    if (card_segments > 0)
      std::printf("; median d^2 / chi^2 median: b %.2f, E %.2f, c %.2f",
                  medianRatio(b_d2s, 1.386), medianRatio(e_d2s, 1.386), medianRatio(c_d2s, 0.455));
    std::printf("\n");
  }
  return 0;
}
