// Google Benchmark timings of the reduction, the grid and the joint fit.
//   build/compasscal_benchmarks --benchmark_filter='Reduce|Grid|JointFit'
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include <yaml-cpp/yaml.h>

#include "compasscal/reduce/cast_reduction.h"
#include "compasscal/solvers/grid_search.h"
#include "compasscal/solvers/joint_fit.h"
#include "compasscal/core/navigation.h"
#include "compasscal/simulate/scenario.h"
#include "compasscal/simulate/simulator.h"

using namespace compasscal;

namespace {
const SimulatedCruise& oneStation() {
  static SimulatedCruise sim = [] {
    const char* text =
        "scenario: bench\nseed: 1\nstart_time: 2001-05-01T00:00:00Z\n"
        "track: [[50, -30], [51, -31]]\n"
        "magnetic: {horizontal_field_nT: 18000, declination_deg: -12}\n"
        "compasses:\n  - {name: A, stations: 1, spurious_field_nT: {forward: [5000, 5000], "
        "starboard: [2000, 2000]}}\n"
        "cast: {depth_m: [3000, 3000], ensemble_s: 1.0, bins: 20}\n";
    return simulateCruise(scenarioFromYaml(YAML::Load(text), "bench", "."));
  }();
  return sim;
}
}  // namespace

static void BM_ReduceStation(benchmark::State& state) {
  const SimulatedCruise& sim = oneStation();
  const Navigation& nav = sim.navigation;
  for (auto _ : state) {
    auto r = reduceStation(sim.stations[0].cast, -12, nav, sim.sadcp, ReductionSettings());
    benchmark::DoNotOptimize(r.ok);
  }
  state.SetItemsProcessed(state.iterations() * sim.stations[0].cast.ensembles());
  state.counters["ensembles"] = static_cast<double>(sim.stations[0].cast.ensembles());
}
BENCHMARK(BM_ReduceStation)->Unit(benchmark::kMillisecond);

static void BM_GridStation(benchmark::State& state) {
  const SimulatedCruise& sim = oneStation();
  const Navigation& nav = sim.navigation;
  const auto r = reduceStation(sim.stations[0].cast, -12, nav, sim.sadcp, ReductionSettings());
  std::vector<const VirtualCast*> casts{&r.cast[0], &r.cast[1], &r.cast[2]};
  for (auto _ : state) {
    auto g = stationErrorGrid(casts, 80, 4);
    benchmark::DoNotOptimize(g.error.data());
  }
}
BENCHMARK(BM_GridStation)->Unit(benchmark::kMillisecond);

static void BM_JointFit(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::mt19937 gen(2);
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(0, 360);
  std::vector<VirtualCast> casts(2 * n);
  std::vector<JointStation> st(n);
  for (int k = 0; k < n; ++k) {
    const double theta0 = U(gen);
    for (int v = 0; v < 2; ++v) {
      VirtualCast& vc = casts[2 * k + v];
      for (int j = 0; j < 16; ++j) {
        vc.heading_deg.push_back(theta0 + 90 * v + 25 * N(gen));
        vc.weight.push_back(0.5 * unitAlongBearing(U(gen) * 0.1) / 16.0);
      }
      vc.compress();
      // a slowly varying, bounded truth: the same problem at every size
      vc.sadcp = vc.evaluateSinusoid(10 + 5 * std::sin(k / 80.0), -5) +
                 Complex(N(gen), N(gen)) * 0.01;
      vc.sadcp_sigma = 0.01;
    }
    st[k].time_days = 0.2 * k;
    st[k].casts.push_back(&casts[2 * k]);
    st[k].casts.push_back(&casts[2 * k + 1]);
  }
  JointFitSettings s;
  s.start = JointStart::kZero;
  for (auto _ : state) {
    auto r = fitJointSinusoid(st, s);
    benchmark::DoNotOptimize(r.final_cost);
    state.counters["iterations"] = r.iterations;
  }
  state.SetItemsProcessed(state.iterations() * n);
}
// one fit per repetition, three repetitions: the median is the figure
BENCHMARK(BM_JointFit)->Arg(100)->Arg(1000)->Arg(10000)->Arg(100000)
    ->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3)
    ->ReportAggregatesOnly(true);
