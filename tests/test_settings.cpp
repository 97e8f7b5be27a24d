// Typed settings: every option an enum with a name table, validated by the
// library itself (IsValid), not only by the YAML parser.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <stdexcept>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/raw_station.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/app/station_source.h"
#include "compasscal/io/yaml_fields.h"
#include "compasscal/solvers/dual_head_fit.h"
#include "compasscal/solvers/hard_iron_fit.h"
#include "compasscal/solvers/hard_iron_walk.h"
#include "compasscal/solvers/joint_fit.h"
#include "compasscal/solvers/model_comparison.h"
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
  s.oscillation_sigma_factors = {0.5, 0.0};  // a factor on sigmas must be > 0
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_EQ(why, "oscillation_sigma_factors: candidates must be > 0");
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
  o = RawStationOptions();
  o.lag_auto = false;
  o.lag_s = -50400;  // a clock 14 h off
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.lag_s = 1e308;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "lag_s must be within +-86400 s");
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

namespace {
/// Each case: one field set to a bad value; IsValid refuses it naming the
/// field, and a default object is valid.
template <class S>
void expectEachRefused(const std::vector<std::pair<std::function<void(S*)>, std::string>>& cases) {
  std::string why;
  EXPECT_TRUE(S().IsValid(&why)) << why;
  for (const auto& c : cases) {
    S s;
    c.first(&s);
    EXPECT_FALSE(s.IsValid(&why)) << c.second;
    EXPECT_NE(why.find(c.second), std::string::npos) << "'" << why << "' should name " << c.second;
    EXPECT_FALSE(s.IsValid(nullptr));  // no reason asked for
  }
}
}  // namespace

TEST(Settings, GridSettingsValidatedByTheLibrary) {
  using G = GridSettings;
  expectEachRefused<G>({
      {[](G* g) { g->step_deg = 0; }, "step_deg"},
      {[](G* g) { g->step_deg = -4; }, "step_deg"},
      {[](G* g) { g->step_deg = NAN; }, "step_deg"},
      {[](G* g) { g->range_deg = 0; }, "range_deg"},
      {[](G* g) { g->range_deg = 171; }, "range_deg"},
      {[](G* g) { g->range_deg = NAN; }, "range_deg"},
      {[](G* g) { g->step_deg = 0.3; }, "401 x 401"},  // 80 / 0.3 > 200
      {[](G* g) { g->running_mean = 0; }, "running_mean"},
  });
  G edge;  // the limits themselves are allowed
  edge.range_deg = 170;
  edge.step_deg = 0.85;
  edge.running_mean = 1;
  EXPECT_TRUE(edge.IsValid(nullptr));
}

TEST(Settings, ReductionSettingsValidatedByTheLibrary) {
  using R = ReductionSettings;
  expectEachRefused<R>({
      {[](R* r) { r->depth_cell_m = 0.4; }, "depth_cell_m"},
      {[](R* r) { r->depth_cell_m = 101; }, "depth_cell_m"},
      {[](R* r) { r->depth_cell_m = NAN; }, "depth_cell_m"},
      {[](R* r) { r->reference_bin_first = 0; }, "reference bins"},
      {[](R* r) { r->reference_bin_last = 1; }, "reference bins"},  // last < first (2)
      {[](R* r) { r->reference_bin_last = 256; }, "reference bins"},
      {[](R* r) { r->layer_top_m = -1; }, "layer"},
      {[](R* r) { r->layer_bottom_m = 30; }, "layer"},  // bottom = top
      {[](R* r) { r->layer_bottom_m = 12001; }, "layer"},
      {[](R* r) { r->down_window_s = 0; }, "down_window_s"},
      {[](R* r) { r->up_window_s = -1; }, "up_window_s"},
      {[](R* r) { r->sadcp_sigma_floor = 0; }, "sadcp_sigma_floor"},
      {[](R* r) { r->sadcp_time_slack_s = -1; }, "sadcp_time_slack_s"},
      {[](R* r) { r->sadcp_max_distance_km = 0; }, "sadcp_max_distance_km"},
      {[](R* r) { r->nav_max_gap_s = 0; }, "nav_max_gap_s"},
      {[](R* r) { r->min_ensembles = 1; }, "min_ensembles"},
      {[](R* r) { r->min_layer_coverage = 0; }, "min_layer_coverage"},
      {[](R* r) { r->min_layer_coverage = 1.5; }, "min_layer_coverage"},
      {[](R* r) { r->oscillation_window_s = 0; }, "oscillation_window_s"},
      {[](R* r) { r->oscillation_min_flow_ms = -0.1; }, "oscillation_min_flow_ms"},
  });
}

TEST(Settings, ComparisonSettingsValidatedByTheLibrary) {
  using C = ComparisonSettings;
  expectEachRefused<C>({
      {[](C* c) { c->folds = 1; }, "folds"},
      {[](C* c) { c->loss_scale_cm_s = 0; }, "loss_scale_cm_s"},
      {[](C* c) { c->threads = -1; }, "threads"},
  });
  C c;
  c.folds = 1;
  EXPECT_THROW(compareModels({}, 1, {}, c), std::invalid_argument);
}

// The stages refuse bad settings set in code, before any station is read.
TEST(Settings, StagesRefuseInvalidSettingsBeforeReading) {
  CruiseConfig c;
  EXPECT_NO_THROW(requireValidStageSettings(c));
  c.grid.step_deg = 0;
  try {
    requireValidStageSettings(c);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "CruiseConfig: GridSettings: step_deg must be > 0");
  }
  c = CruiseConfig();
  c.reduction.min_ensembles = 0;
  EXPECT_THROW(requireValidStageSettings(c), std::invalid_argument);
  c = CruiseConfig();
  c.compare.loss_scale_cm_s = -5;
  EXPECT_THROW(requireValidStageSettings(c), std::invalid_argument);
  // the config as a whole (issue 11 item 3): formats and settings that only
  // the YAML parser checked, so that a config made in code could carry an
  // out-of-range value into the run (a format fell back to netCDF)
  auto why = [](const CruiseConfig& config) {
    std::string reason;
    EXPECT_FALSE(config.IsValid(&reason));
    return reason;
  };
  EXPECT_TRUE(CruiseConfig().IsValid(nullptr));
  c = CruiseConfig();
  c.ladcp_format = static_cast<LadcpFormat>(7);
  EXPECT_EQ(why(c), "ladcp_format must be netcdf or pd0");
  c = CruiseConfig();
  c.sadcp_format = static_cast<SadcpFormat>(7);
  EXPECT_EQ(why(c), "sadcp_format must be codas_netcdf or codas_mat");
  c = CruiseConfig();
  c.navigation = static_cast<NavigationSource>(9);
  EXPECT_EQ(why(c), "navigation must be sadcp, ctd, ctd_header or csv");
  c = CruiseConfig();
  c.raw.ctd_time = static_cast<CnvTimeReference>(9);
  EXPECT_EQ(why(c), "RawStationOptions: ctd_time must be auto, start_time, system_utc or nmea_utc");
  c = CruiseConfig();
  c.constant.scan_step_deg = 0;
  EXPECT_EQ(why(c), "ConstantSettings: scan_step_deg must be in [0.01, 45] deg");
  c = CruiseConfig();
  c.segments = {{"A", 5, 3}};
  EXPECT_EQ(why(c), "segment 'A': first station after its last");
  c = CruiseConfig();
  c.joint.loss = static_cast<RobustLoss>(9);
  EXPECT_EQ(why(c).rfind("JointFitSettings: ", 0), 0u);
  c.joint_enabled = false;  // a fit switched off is not checked
  EXPECT_TRUE(c.IsValid(nullptr));
  c = CruiseConfig();
  c.hard_iron_walk.walk_auto = false;
  c.hard_iron_walk.walk_nT_per_sqrt_day = 0;  // the walk switched off
  EXPECT_TRUE(c.IsValid(nullptr));
  c = CruiseConfig();
  c.ladcp_format = static_cast<LadcpFormat>(7);
  EXPECT_THROW(openStationSource(c, nullptr), std::invalid_argument);  // before any file
  // the dual-head fit checks its own settings
  DualHeadSettings d;
  std::string reason;
  EXPECT_TRUE(d.IsValid(&reason)) << reason;
  d.comparison_min_pairs = 0;
  EXPECT_FALSE(d.IsValid(&reason));
  EXPECT_EQ(reason, "comparison_min_pairs must be >= 1");
  EXPECT_THROW(fitDualHead({}, 1, d), std::invalid_argument);
  d = DualHeadSettings();
  d.joint.q_deg = -1;
  d.joint.auto_q = false;
  EXPECT_FALSE(d.IsValid(&reason));
  EXPECT_EQ(reason, "joint: q_deg must be > 0");
}

TEST(Settings, SimulationOutputIsTyped) {
  expectRoundTrip<SimulationFormat>({"netcdf", "pd0"});
  expectRoundTrip<SimulatedPd0Frame>({"beam", "earth"});
  std::string why;
  EXPECT_TRUE(SimulationOutput().IsValid(&why)) << why;
  SimulationOutput o;
  o.format = static_cast<SimulationFormat>(5);
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "format must be netcdf or pd0");
  EXPECT_THROW(writeSimulation(SimulatedCruise(), Scenario(), "/nonexistent/never", o),
               std::invalid_argument);
  o = SimulationOutput();
  o.frame = static_cast<SimulatedPd0Frame>(2);
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "coordinates must be beam or earth");
}
