// The benchmarks' run of a simulated scenario: one seed, one compass segment
// per simulated compass, in station order.
#pragma once

#include "compasscal/app/cruise_config.h"
#include "compasscal/simulate/scenario.h"

namespace compasscal_bench {

inline compasscal::CruiseConfig simulatedCruise(const compasscal::Scenario& sc, unsigned seed) {
  compasscal::CruiseConfig c;
  c.simulate = true;
  c.scenario = sc;
  c.scenario.seed = seed;
  int first = 1;
  for (const auto& comp : sc.compasses) {
    c.segments.push_back({comp.name, first, first + comp.stations - 1});
    first += comp.stations;
  }
  return c;
}

}  // namespace compasscal_bench
