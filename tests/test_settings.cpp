// Typed settings: every option an enum with a name table, validated by the
// library itself (IsValid), not only by the YAML parser.
#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/raw_station.h"
#include "compasscal/io/yaml_fields.h"
#include "compasscal/solvers/hard_iron_fit.h"
#include "compasscal/solvers/hard_iron_walk.h"
#include "compasscal/solvers/joint_fit.h"
#include "fixtures.h"

using namespace compasscal;

namespace {
template <class E>
void expectRoundTrip(std::initializer_list<const char*> names) {
  std::size_t n = 0;
  for (const char* name : names) {
    E v{};
    ASSERT_TRUE(parseEnum(name, &v)) << name;
    EXPECT_STREQ(enumName(v), name);
    EXPECT_TRUE(enumValid(v));
    ++n;
  }
  EXPECT_EQ(enumNames(E{}).size(), n);
  E v{};
  EXPECT_FALSE(parseEnum("no-such-name", &v));
  EXPECT_FALSE(enumValid(static_cast<E>(99)));
  EXPECT_STREQ(enumName(static_cast<E>(99)), "?");
}
}  // namespace

TEST(Settings, EveryOptionHasANameTable) {
  expectRoundTrip<RobustLoss>({"none", "huber", "cauchy"});
  expectRoundTrip<WalkStep>({"day", "station"});
  expectRoundTrip<JointStart>({"grid", "zero"});
  expectRoundTrip<CovarianceMethod>({"tridiagonal", "ceres"});
  expectRoundTrip<LadcpHead>({"down", "up", "both"});
  expectRoundTrip<LadcpFormat>({"netcdf", "pd0"});
  expectRoundTrip<SadcpFormat>({"codas_netcdf", "codas_mat"});
  expectRoundTrip<NavigationSource>({"sadcp", "ctd", "ctd_header", "csv"});
  expectRoundTrip<UpCompass>({"own", "down"});
  EXPECT_EQ(enumChoices<RobustLoss>(), "none, huber or cauchy");
  EXPECT_EQ(enumChoices<WalkStep>(), "day or station");
}

TEST(Settings, JointFitSettingsValidatedByTheLibrary) {
  std::string why;
  EXPECT_TRUE(JointFitSettings().IsValid(&why)) << why;
  JointFitSettings s;
  s.loss = static_cast<RobustLoss>(7);  // e.g. a value cast from a bad integer
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_EQ(why, "loss must be none, huber or cauchy");
  // the fit refuses it instead of silently fitting plain least squares
  EXPECT_THROW(fitJointSinusoid({}, s), std::invalid_argument);
  s = JointFitSettings();
  s.auto_q = false;  // a fixed step (the default chooses it by its evidence)
  s.q_deg = 0;
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_EQ(why, "q_deg must be > 0");
  s.auto_q = true;  // q chosen among the candidates: q_deg unused ...
  EXPECT_TRUE(s.IsValid(&why)) << why;
  s.q_candidates_deg.clear();  // ... but there must be some
  EXPECT_FALSE(s.IsValid(&why));
  s = JointFitSettings();
  s.function_tolerance = 1;
  EXPECT_FALSE(s.IsValid(nullptr));
  s = JointFitSettings();
  s.covariance = static_cast<CovarianceMethod>(5);
  EXPECT_THROW(fitJointConstant({}, s), std::invalid_argument);
}

TEST(Settings, HardIronSettingsInNanotesla) {
  std::string why;
  EXPECT_TRUE(HardIronFitSettings().IsValid(&why)) << why;
  HardIronFitSettings h;
  h.loss_scale_cm_s = -1;
  EXPECT_FALSE(h.IsValid(&why));
  EXPECT_THROW(fitHardIron({}, 1, {0}, {0}, h), std::invalid_argument);
  HardIronWalkSettings w;
  EXPECT_TRUE(w.IsValid(&why)) << why;
  EXPECT_DOUBLE_EQ(w.zero_prior_nT, 50000);
  w.zero_prior_nT = 0;
  EXPECT_FALSE(w.IsValid(&why));
  EXPECT_EQ(why, "zero_prior_nT must be > 0");
  EXPECT_THROW(fitHardIronWalk({}, w), std::invalid_argument);
  w = HardIronWalkSettings();
  w.drift_nT_per_day = -5;
  EXPECT_FALSE(w.IsValid(&why));
  // a station without the Earth's field cannot enter the walk
  HardIronWalkStation st;
  st.H_nT = 0;
  EXPECT_THROW(fitHardIronWalk({st}, HardIronWalkSettings()), std::invalid_argument);
}

TEST(Settings, RawStationOptionsValidated) {
  RawStationOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.head = static_cast<LadcpHead>(3);
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "head must be down, up or both");
  EXPECT_THROW(loadRawStation(RawStationSpec(), o), std::invalid_argument);
  o = RawStationOptions();
  o.max_lag_s = 0;
  EXPECT_FALSE(o.IsValid(&why));
}

TEST(Settings, ConfigNamesAreTheTablesAndTheImplicitSegmentIsAll) {
  const std::string dir = compasscal_test::tempFolder("settings");
  std::ofstream(dir + "/sadcp.nc") << "x";
  std::ofstream(dir + "/sta_001.nc") << "x";
  const std::string inputs = "inputs: {ladcp: {files: \"sta_*.nc\"}, sadcp: {file: sadcp.nc}}\n";
  const CruiseConfig c = cruiseConfigFromText(
      inputs + "model: {joint: {loss: cauchy, step: station, start: zero, covariance: ceres}}\n",
      "t.yaml", dir);
  EXPECT_EQ(c.joint.loss, RobustLoss::kCauchy);
  EXPECT_EQ(c.joint.step, WalkStep::kStation);
  EXPECT_EQ(c.joint.start, JointStart::kZero);
  EXPECT_EQ(c.joint.covariance, CovarianceMethod::kCeres);
  // the walk follows the joint fit's step and covariance method
  EXPECT_EQ(c.hard_iron_walk.step, WalkStep::kStation);
  EXPECT_EQ(c.hard_iron_walk.covariance, CovarianceMethod::kCeres);
  EXPECT_EQ(c.segmentCount(), 1);
  EXPECT_EQ(c.segmentName(0), "all");
  try {
    cruiseConfigFromText(inputs + "model: {joint: {loss: Huber}}\n", "t.yaml", dir);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("model.joint.loss"), std::string::npos) << m;
    EXPECT_NE(m.find("none, huber or cauchy"), std::string::npos) << m;
    EXPECT_NE(m.find("'Huber'"), std::string::npos) << m;
  }
}
