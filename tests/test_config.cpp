#include <gtest/gtest.h>

#include <fstream>

#include "compasscal/app/cruise_config.h"
#include "compasscal/io/yaml_fields.h"
#include "fixtures.h"

using namespace compasscal;

namespace {
std::string folder() {
  static std::string d = [] {
    std::string f = compasscal_test::tempFolder("cfg");
    std::ofstream(f + "/sadcp.nc") << "x";
    std::ofstream(f + "/sta_001.nc") << "x";
    return f;
  }();
  return d;
}
const std::string kInputs =
    "inputs: {ladcp: {files: \"sta_*.nc\"}, sadcp: {file: sadcp.nc}}\n";

std::string errorOf(const std::string& text) {
  try {
    cruiseConfigFromText(text, "test.yaml", folder());
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(CruiseConfig, DefaultsAndValues) {
  const CruiseConfig c = cruiseConfigFromText(
      "cruise: kn9710\n" + kInputs +
          "virtual_casts: {down_minutes: 15, sadcp_layer_m: [40, 250], fit: [mean]}\n"
          "segments:\n  - {name: a, stations: [1, 74]}\n  - {name: b, stations: [75, 124]}\n"
          "model: {grid: {step_deg: 2, range_deg: 60, running_mean: 7}}\n",
      "test.yaml", folder());
  EXPECT_EQ(c.cruise, "kn9710");
  EXPECT_DOUBLE_EQ(c.reduction.down_window_s, 900);
  EXPECT_DOUBLE_EQ(c.reduction.up_window_s, 1200);
  EXPECT_DOUBLE_EQ(c.reduction.layer_top_m, 40);
  ASSERT_EQ(c.fit_casts.size(), 1u);
  EXPECT_EQ(c.segmentOf(80), 1);
  EXPECT_EQ(c.segmentOf(200), -1);
  EXPECT_DOUBLE_EQ(c.grid.step_deg, 2);
  EXPECT_EQ(c.grid.running_mean, 7);
  EXPECT_EQ(c.ladcp_files.size(), 1u);
  EXPECT_EQ(c.output_folder, folder() + "/out/kn9710");
}

TEST(CruiseConfig, AutoSettings) {
  const CruiseConfig c = cruiseConfigFromText(
      kInputs + "model: {joint: {q_deg: auto}, hard_iron: {walk_nT_per_sqrt_day: auto}}\n",
      "test.yaml", folder());
  EXPECT_TRUE(c.joint.auto_q);
  EXPECT_TRUE(c.hard_iron_walk.walk_auto);
  // the defaults: both chosen by their evidence
  const CruiseConfig d = cruiseConfigFromText(kInputs, "test.yaml", folder());
  EXPECT_TRUE(d.joint.auto_q);
  EXPECT_TRUE(d.hard_iron_walk.walk_auto);
  EXPECT_TRUE(d.joint.heading_oscillation);
  EXPECT_TRUE(d.hard_iron_walk.heading_oscillation);
  EXPECT_DOUBLE_EQ(d.joint.drift_prior, 20);
  // the oscillation evidence's level by its evidence among factors sqrt 2
  // apart (since 2026-12-24), unless candidate factors are given
  EXPECT_EQ(d.joint.oscillation_sigma_factors, (std::vector<double>{0.354, 0.5, 0.707, 1, 1.41, 2}));
  EXPECT_EQ(d.hard_iron_walk.oscillation_sigma_factors, d.joint.oscillation_sigma_factors);
  const CruiseConfig o = cruiseConfigFromText(
      kInputs + "model: {joint: {oscillation_sigma_factors: [0.5, 0.71, 1]}}\n", "test.yaml",
      folder());
  EXPECT_EQ(o.joint.oscillation_sigma_factors, (std::vector<double>{0.5, 0.71, 1}));
  EXPECT_EQ(o.hard_iron_walk.oscillation_sigma_factors, o.joint.oscillation_sigma_factors);
  // their scatter about the fit a floor in the covariance (since
  // 2026-12-25), in the hard-iron walk too, unless switched off
  EXPECT_TRUE(d.joint.oscillation_scatter_floor);
  EXPECT_TRUE(d.hard_iron_walk.oscillation_scatter_floor);
  const CruiseConfig nf = cruiseConfigFromText(
      kInputs + "model: {joint: {oscillation_scatter_floor: false}}\n", "test.yaml", folder());
  EXPECT_FALSE(nf.joint.oscillation_scatter_floor);
  EXPECT_FALSE(nf.hard_iron_walk.oscillation_scatter_floor);
  // a number fixes the step
  const CruiseConfig f = cruiseConfigFromText(
      kInputs + "model: {joint: {q_deg: 3}, hard_iron: {walk_nT_per_sqrt_day: 300}}\n",
      "test.yaml", folder());
  EXPECT_FALSE(f.joint.auto_q);
  EXPECT_DOUBLE_EQ(f.joint.q_deg, 3);
  EXPECT_FALSE(f.hard_iron_walk.walk_auto);
  EXPECT_DOUBLE_EQ(f.hard_iron_walk.walk_nT_per_sqrt_day, 300);
  // with a fixed step there is no evidence to choose a factor: the stated sigmas
  EXPECT_EQ(f.joint.oscillation_sigma_factors, std::vector<double>{1.0});
}

TEST(CruiseConfig, ErrorsNameTheKey) {
  EXPECT_NE(errorOf(kInputs + "colour: red\n").find("unknown key 'colour'"), std::string::npos);
  EXPECT_NE(errorOf(kInputs + "model: {grid: {stepdeg: 4}}\n").find("'model.grid.stepdeg'"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "virtual_casts: {down_minutes: -5}\n")
                .find("virtual_casts.down_minutes"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "virtual_casts: {down_minutes: soon}\n").find("expected a number"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "segments:\n  - {name: a, stations: [10, 5]}\n").find("empty segment"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "segments:\n  - {name: a, stations: [1, 10]}\n"
                              "  - {name: b, stations: [10, 20]}\n")
                .find("overlaps"),
            std::string::npos);
  EXPECT_NE(errorOf("inputs: {ladcp: {files: \"none_*.nc\"}, sadcp: {file: sadcp.nc}}\n")
                .find("no file matches"),
            std::string::npos);
  EXPECT_NE(errorOf("inputs: {ladcp: {files: \"sta_*.nc\"}, sadcp: {file: missing.nc}}\n")
                .find("inputs.sadcp.file"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "model: {grid: {running_mean: 0}}\n").find("running_mean"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "virtual_casts: {fit: [sideways]}\n").find("virtual_casts.fit"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "cruise: [1, 2\n").find("YAML error"), std::string::npos);
  EXPECT_NE(errorOf(kInputs + "model: {hard_iron: {walk_nT_per_sqrt_day: -1}}\n")
                .find("model.hard_iron.walk_nT_per_sqrt_day"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "model: {joint: {loss: square}}\n").find("model.joint.loss"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "model: {joint: {q_deg: -3}}\n").find("model.joint.q_deg"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "model: {joint: {oscillation_sigma_factors: [0.5, 0]}}\n")
                .find("model.joint.oscillation_sigma_factors"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "model: {joint: {oscillation_sigma_factors: []}}\n")
                .find("model.joint.oscillation_sigma_factors"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "model: {joint: {q_deg: 2, oscillation_sigma_factors: [0.5, 1]}}\n")
                .find("needs q_deg: auto"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "model: {joint: {function_tolerance: 0}}\n")
                .find("model.joint.function_tolerance"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "model: {joint: {covariance: exact}}\n").find("model.joint.covariance"),
            std::string::npos);
  EXPECT_NE(errorOf(kInputs + "magnetic: {model_path: /no/such/folder}\n").find("magnetic.model_path"),
            std::string::npos);
}

TEST(CruiseConfig, ShippedConfigsParse) {
  REQUIRE_SHARED();
  EXPECT_NO_THROW(readCruiseConfig(compasscal_test::sourceDir() + "/configs/demo.yaml"));
  for (const char* s : {"sim_kn9611", "sim_kn9705", "sim_kn9710", "sim_kn9710_200"}) {
    const Scenario sc = readScenario(compasscal_test::sourceDir() + "/configs/" + s + ".yaml");
    EXPECT_GT(sc.totalStations(), 100) << s;
  }
  EXPECT_EQ(readScenario(compasscal_test::sourceDir() + "/configs/sim_kn9710_200.yaml")
                .totalStations(),
            200);
  const Scenario k = readScenario(compasscal_test::sourceDir() + "/configs/sim_kn9710.yaml");
  ASSERT_EQ(k.compasses.size(), 3u);
  EXPECT_EQ(k.compasses[0].stations, 74);
  EXPECT_EQ(k.compasses[1].stations, 50);
  EXPECT_EQ(k.compasses[2].stations, 36);
}
