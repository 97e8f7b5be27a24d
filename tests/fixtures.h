// Shared test fixtures: small scenarios and paths.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <exception>
#include <fstream>
#include <functional>
#include <string>
#include <system_error>
#include <vector>
#include <sys/stat.h>
#include <unistd.h>

#include <yaml-cpp/yaml.h>

#include "compasscal/app/cruise_config.h"
#include "compasscal/simulate/scenario.h"
#include "compasscal/io/yaml_fields.h"

namespace compasscal_test {

inline std::string sourceDir() { return COMPASSCAL_SOURCE_DIR; }
inline std::string sharedData() { return sourceDir() + "/../shared/data"; }
inline bool haveShared() {
  struct stat st;
  return ::stat(sharedData().c_str(), &st) == 0;
}
#define REQUIRE_SHARED()                                                       \
  if (!compasscal_test::haveShared())                                          \
  GTEST_SKIP() << "../shared/data is absent (a fresh clone without the "      \
                  "project's shared folder); CI always has it"

/// The temporary folders this test process made, removed when it ends
/// (each test runs in a process of its own under ctest), unless
/// COMPASSCAL_KEEP_TEST_FILES is set: left behind, a whole suite's came to
/// several GB of /tmp per run, and repeated runs filled the disk.
struct TempFolders {
  std::vector<std::string> paths;
  ~TempFolders() {
    if (std::getenv("COMPASSCAL_KEEP_TEST_FILES")) return;
    std::error_code ec;
    for (const std::string& p : paths) std::filesystem::remove_all(p, ec);
  }
};
inline TempFolders& tempFolders() {
  static TempFolders folders;
  return folders;
}

/// A fresh temporary folder, removed when the test process ends.
inline std::string tempFolder(const std::string& tag) {
  std::string t = "/tmp/compasscal_test_" + tag + "_XXXXXX";
  char* p = ::mkdtemp(t.data());
  if (!p) return std::string("/tmp");
  tempFolders().paths.push_back(p);
  return p;
}

/// The message of the exception f throws; "(no error)" if it throws none.
inline std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

/// A small scenario with a fixed Earth field (no model files needed).
/// field_nT: spurious field magnitude split into forward/starboard.
inline compasscal::Scenario smallScenario(int stations, double bf_nT, double br_nT,
                                          unsigned seed = 7, double noise = 0.03,
                                          const std::string& extra = "") {
  const std::string text =
      "scenario: small\n"
      "seed: " + std::to_string(seed) + "\n"
      "start_time: 2001-05-01T00:00:00Z\n"
      "station_interval_h: 3\n"
      "track: [[50, -30], [52, -32]]\n"
      "magnetic: {horizontal_field_nT: 18000, declination_deg: -12.5}\n"
      "compasses:\n"
      "  - {name: C1, stations: " + std::to_string(stations) +
      ", spurious_field_nT: {forward: [" + std::to_string(bf_nT) + ", " + std::to_string(bf_nT) +
      "], starboard: [" + std::to_string(br_nT) + ", " + std::to_string(br_nT) + "]}}\n"
      "cast: {depth_m: [600, 1200], ensemble_s: 2.0, noise_m_s: " + std::to_string(noise) +
      ", dropout: 0.02}\n"
      "sadcp: {noise_m_s: " + std::to_string(noise / 3) + "}\n" + extra;
  return compasscal::scenarioFromYaml(YAML::Load(text), "small-scenario", ".");
}

/// A run without the deviation cards and the model choice (the recommended
/// model is then the joint sinusoid): for tests of other stages, which the
/// cards' cross-validation would only slow down.
inline void withoutModelChoice(compasscal::CruiseConfig* c) {
  c->card.enabled = false;
  c->compare.enabled = false;
}

/// A cruise config that simulates a small cruise in memory (six stations
/// of one compass with a fixed field; no model files).
inline void writeSmallSimulatedConfig(const std::string& path, const std::string& cruise,
                                      int seed) {
  std::ofstream f(path);
  f << "cruise: " << cruise << "\n"
    << "inputs:\n  simulate:\n    scenario: " << cruise << "\n    seed: " << seed << "\n"
    << "    start_time: 2001-05-01T00:00:00Z\n    station_interval_h: 3\n"
    << "    track: [[50, -30], [52, -32]]\n"
    << "    magnetic: {horizontal_field_nT: 18000, declination_deg: -12.5}\n"
    << "    compasses:\n      - {name: C1, stations: 6, spurious_field_nT: "
       "{forward: [4000, 4000], starboard: [-2000, -2000]}}\n"
    << "    cast: {depth_m: [600, 1000], ensemble_s: 2.0}\n";
}

}  // namespace compasscal_test
