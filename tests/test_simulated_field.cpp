// The simulator's spurious field that walks (spurious_field_nT:
// walk_nT_per_sqrt_day): the truth's steps between stations, less the
// ramp's, have the standard deviation q sqrt(dt) that the key names
// (a closed form), and without the key the field is the ramp exactly.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>

#include "compasscal/simulate/scenario.h"
#include "compasscal/simulate/simulator.h"

using namespace compasscal;

namespace {

Scenario walkingFieldScenario(const std::string& walk) {
  const std::string text =
      "scenario: walking\nseed: 11\nstart_time: 2001-05-01T00:00:00Z\n"
      "station_interval_h: 3\ntrack: [[50, -30], [52, -32]]\n"
      "magnetic: {horizontal_field_nT: 18000, declination_deg: -12.5}\n"
      "compasses:\n"
      "  - {name: C1, stations: 80, spurious_field_nT: {forward: [3000, 5000], "
      "starboard: [-2000, -1000]" + walk + "}}\n"
      "cast: {depth_m: [300, 400], ensemble_s: 4.0}\n";
  return scenarioFromYaml(YAML::Load(text), "walking", ".");
}

}  // namespace

TEST(SimulatedField, WalkStepsHaveTheStatedSpreadAndWithoutOneTheRampIsExact) {
  const double q = 400;  // nT per sqrt(day)
  const SimulatedCruise walking = simulateCruise(walkingFieldScenario(", walk_nT_per_sqrt_day: 400"));
  const SimulatedCruise ramp = simulateCruise(walkingFieldScenario(""));
  ASSERT_EQ(walking.truth.size(), 80u);
  ASSERT_EQ(ramp.truth.size(), 80u);
  double sum2 = 0;
  int n = 0;
  for (std::size_t k = 0; k < 80; ++k) {
    const double f = k / 79.0;
    EXPECT_NEAR(ramp.truth[k].bf_nT, 3000 + 2000 * f, 1e-9) << k;
    EXPECT_NEAR(ramp.truth[k].br_nT, -2000 + 1000 * f, 1e-9) << k;
    if (k == 0) {
      EXPECT_NEAR(walking.truth[0].bf_nT, 3000, 1e-9);  // the walk starts at the ramp
      continue;
    }
    const double dt_days = (walking.truth[k].time - walking.truth[k - 1].time) / 86400.0;
    ASSERT_GT(dt_days, 0);
    const double dbf = (walking.truth[k].bf_nT - ramp.truth[k].bf_nT) -
                       (walking.truth[k - 1].bf_nT - ramp.truth[k - 1].bf_nT);
    const double dbr = (walking.truth[k].br_nT - ramp.truth[k].br_nT) -
                       (walking.truth[k - 1].br_nT - ramp.truth[k - 1].br_nT);
    sum2 += (dbf * dbf + dbr * dbr) / dt_days;
    n += 2;
  }
  // 158 normal steps: the sample sd within 15% of q (its own sd is 6%)
  EXPECT_NEAR(std::sqrt(sum2 / n), q, 0.15 * q);
  EXPECT_THROW(walkingFieldScenario(", walk_nT_per_sqrt_day: -1"), std::exception);
}
