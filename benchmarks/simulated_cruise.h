// The benchmarks' run of a simulated scenario: one seed, one compass segment
// per simulated compass, in station order; and the study programs' common
// arguments.
#pragma once

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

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

/// An argument of digits only: a seed.
inline bool isSeed(const std::string& a) {
  return !a.empty() && a.find_first_not_of("0123456789") == std::string::npos;
}

/// The studies' command line: [configs folder] [scenario names...] [seeds...].
struct StudyArguments {
  std::string folder = "configs";
  std::vector<std::string> names;
  std::vector<unsigned> seeds;
};

/// argv[1] the folder, then names and seeds in any order; the defaults for
/// whichever is not given.
inline StudyArguments studyArguments(int argc, char** argv, std::vector<std::string> default_names,
                                     std::vector<unsigned> default_seeds) {
  StudyArguments a;
  if (argc > 1) a.folder = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (isSeed(arg))
      a.seeds.push_back(static_cast<unsigned>(std::stoul(arg)));
    else
      a.names.push_back(arg);
  }
  if (a.seeds.empty()) a.seeds = std::move(default_seeds);
  if (a.names.empty()) a.names = std::move(default_names);
  return a;
}

/// The scenario folder/name.yaml into *sc; false (said on stderr as
/// "program: reason") if it cannot be read.
inline bool readStudyScenario(const char* program, const std::string& folder,
                              const std::string& name, compasscal::Scenario* sc) {
  try {
    *sc = compasscal::readScenario(folder + "/" + name + ".yaml");
    return true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return false;
  }
}

}  // namespace compasscal_bench
