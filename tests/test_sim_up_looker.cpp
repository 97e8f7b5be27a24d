// Tests of the simulator's up-looking head: geometry, physics against the
// down head (the simulator's ocean shear, seen by both heads), compass
// mounting offset, its own compass error, that adding it leaves the rest of
// the cruise unchanged, and the raw-file route (simulate --format pd0).
#include <gtest/gtest.h>

#include "compasscal/app/cruise_config.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include <yaml-cpp/yaml.h>
#include <GeographicLib/Geodesic.hpp>

#include "compasscal/io/cnv_writer.h"
#include "compasscal/core/conventions.h"
#include "compasscal/io/ctd_cnv.h"
#include "compasscal/io/pd0_cast.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/core/pressure_depth.h"
#include "compasscal/simulate/scenario.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/simulate/simulator.h"
#include "compasscal/io/truth_table.h"
#include "fixtures.h"

using namespace compasscal;

namespace {

constexpr double kH = 20000;  // nT

/// Scenario text: fixed field, one compass (down field bf/br, optional up
/// field), winch 1 m/s and 2 s ensembles so that package depths lie on a
/// 2 m grid and bins (8 m) of both heads meet exactly.
std::string scenarioText(int stations, double noise, const std::string& up_field,
                         bool up_looker, const std::string& ocean, double down_bf = 0,
                         double down_br = 0, double offset = -96) {
  return "scenario: up-looker\n"
         "seed: 21\n"
         "start_time: 2015-01-13T06:00:00Z\n"
         "track: [[27, -79.6], [27.5, -79.5]]\n"
         "magnetic: {horizontal_field_nT: " + std::to_string(kH) + ", declination_deg: -6.98}\n"
         "compasses:\n"
         "  - {name: C1, stations: " + std::to_string(stations) +
         ", spurious_field_nT: {forward: [" + std::to_string(down_bf) + ", " +
         std::to_string(down_bf) + "], starboard: [" + std::to_string(down_br) + ", " +
         std::to_string(down_br) + "]}" + (up_field.empty() ? "" : ", " + up_field) + "}\n"
         "cast: {depth_m: [400, 600], winch_rate_m_s: 1.0, ensemble_s: 2.0, bins: 16, bin_m: 8,\n"
         "       first_bin_m: 8, noise_m_s: " + std::to_string(noise) + ", dropout: " +
         (noise > 0 ? "0.02" : "0") + ", up_looker: " + (up_looker ? "true" : "false") +
         ", up_heading_offset_deg: " + std::to_string(offset) + ", ctd_clock_offset_s: 2.5}\n" +
         ocean;
}

SimulatedCruise simulate(const std::string& text) {
  return simulateCruise(scenarioFromYaml(YAML::Load(text), "up-looker", "."));
}

double at(const LadcpCast& c, const std::vector<double> LadcpCast::*f, std::size_t j, std::size_t b) {
  return (c.*f)[j * c.bins() + b];
}

/// Compare the shear the up head sees (up bin k minus down bin 0, same
/// ensemble) with the shear the down head sees between the same two depths
/// at an earlier ensemble of the downcast: the package velocity cancels in
/// both, so with no compass error they must agree (the simulator's ocean is
/// steady in depth structure; its tide is depth-uniform).  Returns the
/// differences (m/s) of u and v.
std::vector<double> shearMismatch(const LadcpCast& down, const LadcpCast& up, double D) {
  std::vector<double> out;
  const std::size_t nb = down.bins();
  // downcast: depth = 5 + 2 j exactly (winch 1 m/s, 2 s ensembles) until
  // the package reaches the bottom of the cast
  for (std::size_t j = 0; j < down.ensembles(); ++j) {
    if (std::fabs(down.depth[j] - (5.0 + 2.0 * j)) > 1e-9) break;
    for (std::size_t k = 0; k + 2 < nb; ++k) {
      // up bin k at depth z - 8 (k + 1); down ensemble j2 = j - 4 (k + 2) has
      // its bin 0 there and its bin k + 2 at z + 8 (down bin 0 of ensemble j)
      if (j < 4 * (k + 2)) continue;
      const std::size_t j2 = j - 4 * (k + 2);
      EXPECT_NEAR(up.binDepth(j, k), down.binDepth(j2, 0), 1e-9);
      EXPECT_NEAR(down.binDepth(j, 0), down.binDepth(j2, k + 2), 1e-9);
      const Complex su(at(up, &LadcpCast::u, j, k) - at(down, &LadcpCast::u, j, 0),
                       at(up, &LadcpCast::v, j, k) - at(down, &LadcpCast::v, j, 0));
      const Complex sd(at(down, &LadcpCast::u, j2, 0) - at(down, &LadcpCast::u, j2, k + 2),
                       at(down, &LadcpCast::v, j2, 0) - at(down, &LadcpCast::v, j2, k + 2));
      // both heads' velocities to true north: the rotation cannot change the
      // agreement but states what is compared
      const Complex d = magneticToTrue(su, D) - magneticToTrue(sd, D);
      if (!std::isfinite(d.real()) || !std::isfinite(d.imag())) continue;
      out.push_back(d.real());
      out.push_back(d.imag());
    }
  }
  return out;
}

}  // namespace

TEST(SimUpLooker, GeometryAndSideLobes) {
  const SimulatedCruise c = simulate(scenarioText(1, 0.0, "", true, ""));
  const SimulatedStation& st = c.stations[0];
  ASSERT_TRUE(st.has_up);
  const LadcpCast& up = st.up;
  EXPECT_FALSE(up.looks_down);
  EXPECT_EQ(up.head, "up");
  EXPECT_EQ(up.time, st.cast.time);
  EXPECT_EQ(up.depth, st.cast.depth);
  EXPECT_EQ(up.bin_distance, st.cast.bin_distance);
  std::size_t cut = 0;
  for (std::size_t j = 0; j < up.ensembles(); ++j)
    for (std::size_t b = 0; b < up.bins(); ++b) {
      const double zb = up.binDepth(j, b);
      EXPECT_NEAR(zb, up.depth[j] - up.bin_distance[b], 1e-12);
      // bins within (1 - cos 20 deg) of the surface distance are lost to
      // the surface echo; all others are good (no dropout here)
      const bool lost = zb < (1 - std::cos(20 * kDegToRad)) * up.depth[j];
      EXPECT_EQ(std::isfinite(at(up, &LadcpCast::u, j, b)), !lost) << j << " " << b;
      cut += lost;
    }
  EXPECT_GT(cut, 100u);
  ASSERT_EQ(c.truth.size(), 1u);
  EXPECT_TRUE(c.truth[0].has_up);
  EXPECT_EQ(c.truth[0].up_a_deg, 0.0);
}

TEST(SimUpLooker, HeadingDifferenceIsTheMountingOffset) {
  for (double offset : {-96.0, 0.0, 137.5}) {
    const SimulatedCruise c = simulate(scenarioText(2, 0.03, "", true, "", 0, 0, offset));
    for (const SimulatedStation& st : c.stations) {
      ASSERT_EQ(st.up.ensembles(), st.cast.ensembles());
      double worst = 0;
      for (std::size_t j = 0; j < st.cast.ensembles(); ++j)
        worst = std::max(worst, std::fabs(wrap180(st.up.heading[j] - st.cast.heading[j] - offset)));
      EXPECT_LT(worst, 1e-9) << "offset " << offset;
    }
  }
}

TEST(SimUpLooker, UniformOceanBothHeadsSeeTheSameFlow) {
  // depth-uniform ocean: the flow past the package is the same at every bin,
  // above and below, so both heads record the same velocities
  const SimulatedCruise c = simulate(scenarioText(
      2, 0.0, "", true, "ocean: {surface_sd_m_s: 0, tide_m_s: 0.03}\n", 0, 0, -96));
  for (const SimulatedStation& st : c.stations) {
    double worst = 0, biggest = 0;
    std::size_t n = 0;
    for (std::size_t j = 0; j < st.cast.ensembles(); ++j)
      for (std::size_t b = 0; b < st.cast.bins(); ++b) {
        const double uu = at(st.up, &LadcpCast::u, j, b);
        if (!std::isfinite(uu)) continue;
        for (std::size_t b2 = 0; b2 < st.cast.bins(); b2 += 5) {
          worst = std::max(worst, std::fabs(uu - at(st.cast, &LadcpCast::u, j, b2)));
          worst = std::max(worst, std::fabs(at(st.up, &LadcpCast::v, j, b) -
                                            at(st.cast, &LadcpCast::v, j, b2)));
          worst = std::max(worst, std::fabs(at(st.up, &LadcpCast::w, j, b) -
                                            at(st.cast, &LadcpCast::w, j, b2)));
        }
        biggest = std::max(biggest, std::hypot(uu, at(st.up, &LadcpCast::v, j, b)));
        ++n;
      }
    EXPECT_GT(n, 1000u);
    EXPECT_GT(biggest, 0.05);  // a real flow past the package, not zeros
    EXPECT_LT(worst, 1e-9);
  }
}

TEST(SimUpLooker, ShearAgreesWithTheDownHeadWhereBinsMeet) {
  // noise-free: exact agreement; perfect compasses on both heads
  {
    const SimulatedCruise c = simulate(scenarioText(2, 0.0, "", true, ""));
    for (const SimulatedStation& st : c.stations) {
      const std::vector<double> d = shearMismatch(st.cast, st.up, -6.98);
      ASSERT_GT(d.size(), 2000u);
      double worst = 0;
      for (double x : d) worst = std::max(worst, std::fabs(x));
      EXPECT_LT(worst, 1e-9);
    }
  }
  // with ping noise sigma per component: four independent noisy values in
  // each comparison, so the mismatch has sd 2 sigma and mean 0
  const double sigma = 0.03;
  const SimulatedCruise c = simulate(scenarioText(3, sigma, "", true, ""));
  double s1 = 0, s2 = 0;
  std::size_t n = 0;
  for (const SimulatedStation& st : c.stations)
    for (double x : shearMismatch(st.cast, st.up, -6.98)) {
      s1 += x;
      s2 += x * x;
      ++n;
    }
  ASSERT_GT(n, 5000u);
  const double mean = s1 / n, sd = std::sqrt(s2 / n - mean * mean);
  std::cout << "[up-looker shear] " << n << " comparisons: mean " << mean * 1e3 << " mm/s, sd "
            << sd * 1e3 << " mm/s (expected 2 sigma = " << 2 * sigma * 1e3 << ")\n";
  EXPECT_LT(std::fabs(mean), 5 * 2 * sigma / std::sqrt(static_cast<double>(n)));
  EXPECT_NEAR(sd, 2 * sigma, 0.1 * 2 * sigma);
}

TEST(SimUpLooker, OwnCompassErrorAndTruth) {
  const double bf = 3000, br = -2000;
  const std::string up_field = "up_spurious_field_nT: {forward: [" + std::to_string(bf) + ", " +
                               std::to_string(bf) + "], starboard: [" + std::to_string(br) +
                               ", " + std::to_string(br) + "]}";
  const SimulatedCruise c = simulate(scenarioText(1, 0.0, up_field, true, ""));
  const SimulatedStation& st = c.stations[0];
  // the down compass is perfect: its heading is the package's actual heading
  double worst = 0, spread = 0;
  for (std::size_t j = 0; j < st.cast.ensembles(); ++j) {
    const double expect = compassReading(wrap360(st.cast.heading[j] - 96.0), bf, br, kH);
    worst = std::max(worst, std::fabs(wrap180(st.up.heading[j] - expect)));
    spread = std::max(spread, std::fabs(wrap180(st.up.heading[j] - st.cast.heading[j] + 96.0)));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(spread, 5.0);  // a 3600 nT field in 20000 nT: ~10 deg errors
  const TruthRow& t = c.truth[0];
  EXPECT_TRUE(t.has_up);
  EXPECT_DOUBLE_EQ(t.up_bf_nT, bf);
  EXPECT_DOUBLE_EQ(t.up_br_nT, br);
  // first harmonic of a weak hard-iron error: C = theta_A - theta_M ~
  // (bf sin theta + br cos theta) / H, so a ~ br / H, b ~ bf / H (rad); the
  // physics-derived truth agrees to second order in the field
  EXPECT_NEAR(t.up_a_deg, br / kH * kRadToDeg, 0.1);
  EXPECT_NEAR(t.up_b_deg, bf / kH * kRadToDeg, 0.1);
  // the up head's earth velocities are wrong by its compass error C, the
  // convention w_true = w_measured exp(-i C): compare with the (perfect) down
  // head in a depth-uniform ocean
  const SimulatedCruise u = simulate(scenarioText(
      1, 0.0, up_field, true, "ocean: {surface_sd_m_s: 0, tide_m_s: 0}\n"));
  const SimulatedStation& s2 = u.stations[0];
  double worst_w = 0;
  for (std::size_t j = 0; j < s2.cast.ensembles(); ++j) {
    const double C = wrap180((s2.cast.heading[j] - 96.0) - s2.up.heading[j]);
    for (std::size_t b = 0; b < s2.cast.bins(); ++b) {
      const Complex wu(at(s2.up, &LadcpCast::u, j, b), at(s2.up, &LadcpCast::v, j, b));
      const Complex wd(at(s2.cast, &LadcpCast::u, j, b), at(s2.cast, &LadcpCast::v, j, b));
      if (!std::isfinite(wu.real())) continue;
      worst_w = std::max(worst_w, std::abs(applyHeadingCorrection(wu, C) - wd));
    }
  }
  EXPECT_LT(worst_w, 1e-9);
}

// The up head's compass with soft iron (scenario key up_spurious_field_nT
// with up_soft_iron): its heading is the card's reading of the package's
// up-head heading, and its truth the first harmonic of that error; without
// a field the key is refused.
TEST(SimUpLooker, OwnCompassSoftIron) {
  const double bf = 1500, br = -1000;
  const double S[4] = {0.08, 0.03, -0.01, -0.07};
  const std::string up = "up_spurious_field_nT: {forward: [1500, 1500], starboard: [-1000, -1000]}, "
                         "up_soft_iron: {start: [0.08, 0.03, -0.01, -0.07]}";
  const SimulatedCruise c = simulate(scenarioText(1, 0.0, up, true, ""));
  const SimulatedStation& st = c.stations[0];
  double worst = 0;
  for (std::size_t j = 0; j < st.cast.ensembles(); ++j) {
    const double expect = cardCompassReading(wrap360(st.cast.heading[j] - 96.0), S, bf, br, kH, 0);
    worst = std::max(worst, std::fabs(wrap180(st.up.heading[j] - expect)));
  }
  EXPECT_LT(worst, 1e-9);
  // the truth's first harmonic: the hard iron's (br/H, bf/H) to first
  // order; the soft iron adds to it only at second order (its own term is
  // the second harmonic)
  const TruthRow& t = c.truth[0];
  EXPECT_NEAR(t.up_a_deg, br / kH * kRadToDeg, 0.3);
  EXPECT_NEAR(t.up_b_deg, bf / kH * kRadToDeg, 0.3);
  // and the soft iron alone gives a second harmonic of its symmetric
  // trace-free part, |(0.075, 0.01)| rad = 4.3 deg, to first order: the
  // error swings over the circle by twice that amplitude
  double lo = 1e9, hi = -1e9;
  for (int k = 0; k < 3600; ++k) {
    const double act = 0.1 * k, e = wrap180(act - cardCompassReading(act, S, 0, 0, kH, 0));
    lo = std::min(lo, e);
    hi = std::max(hi, e);
  }
  EXPECT_NEAR(0.5 * (hi - lo), std::hypot(0.075, 0.01) * kRadToDeg, 0.4);
  EXPECT_THROW(simulate(scenarioText(1, 0.0, "up_soft_iron: {start: [0.05, 0, 0, 0]}", true, "")),
               std::exception);
}

TEST(SimUpLooker, AddingTheUpHeadChangesNothingElse) {
  const SimulatedCruise a = simulate(scenarioText(3, 0.03, "", false, "", 1500, -800));
  const SimulatedCruise b = simulate(scenarioText(3, 0.03, "", true, "", 1500, -800));
  ASSERT_EQ(a.stations.size(), b.stations.size());
  for (std::size_t i = 0; i < a.stations.size(); ++i) {
    const LadcpCast &x = a.stations[i].cast, &y = b.stations[i].cast;
    EXPECT_FALSE(a.stations[i].has_up);
    EXPECT_TRUE(b.stations[i].has_up);
    EXPECT_EQ(x.time, y.time);
    EXPECT_EQ(x.heading, y.heading);
    EXPECT_EQ(x.pitch, y.pitch);
    ASSERT_EQ(x.u.size(), y.u.size());
    for (std::size_t k = 0; k < x.u.size(); ++k) {
      ASSERT_EQ(std::isnan(x.u[k]), std::isnan(y.u[k]));
      if (!std::isnan(x.u[k])) {
        ASSERT_EQ(x.u[k], y.u[k]);
      }
    }
    EXPECT_EQ(a.truth[i].a_deg, b.truth[i].a_deg);
  }
  EXPECT_EQ(a.sadcp.u, b.sadcp.u);
}

TEST(SimUpLooker, ScenarioKeys) {
  const Scenario s = scenarioFromYaml(
      YAML::Load(scenarioText(1, 0.03, "up_spurious_field_nT: {forward: [100, 200], starboard: [-5, 5]}",
                              true, "")),
      "keys", ".");
  EXPECT_TRUE(s.up_looker);
  EXPECT_DOUBLE_EQ(s.up_heading_offset_deg, -96);
  EXPECT_DOUBLE_EQ(s.ctd_clock_offset_s, 2.5);
  ASSERT_EQ(s.compasses.size(), 1u);
  EXPECT_TRUE(s.compasses[0].up_from_field);
  EXPECT_DOUBLE_EQ(s.compasses[0].up_bf_end_nT, 200);
  EXPECT_DOUBLE_EQ(s.compasses[0].up_br_start_nT, -5);
  const Scenario d = compasscal_test::smallScenario(2, 100, 100);
  EXPECT_FALSE(d.up_looker);
  EXPECT_DOUBLE_EQ(d.ctd_clock_offset_s, 0);
  EXPECT_FALSE(d.compasses[0].up_from_field);
  EXPECT_THROW(scenarioFromYaml(YAML::Load(scenarioText(1, 0.03, "up_spurious_field_nT: {fwd: [1, 1]}",
                                                         true, "")),
                                "bad", "."),
               std::exception);
}

TEST(SimUpLooker, RawRouteWritesInstrumentFiles) {
  const std::string folder = compasscal_test::tempFolder("raw_route");
  const std::string yaml = folder + "/scenario.yaml";
  {
    std::ofstream o(yaml);
    o << scenarioText(2, 0.03, "up_spurious_field_nT: {forward: [500, 500], starboard: [0, 0]}",
                      true, "");
  }
  const std::string out = folder + "/out";
  const std::string cmd = std::string(COMPASSCAL_BINARY) + " simulate " + yaml + " --out " + out +
                          " --format pd0 >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  struct stat sb;
  // a ready raw-route config: PD0 heads and CNV files by station pattern
  const CruiseConfig cfg = readCruiseConfig(out + "/cruise.yaml");
  EXPECT_EQ(cfg.ladcp_format, LadcpFormat::kPd0);
  ASSERT_EQ(cfg.raw_stations.size(), 2u);
  EXPECT_EQ(cfg.raw_stations[1].down, out + "/raw/STA_002_01m.000");
  EXPECT_EQ(cfg.raw_stations[1].ctd, out + "/raw/STA_002_time.cnv");
  EXPECT_EQ(::stat((out + "/raw/README.txt").c_str(), &sb), 0);
  EXPECT_EQ(::stat((out + "/sadcp.nc").c_str(), &sb), 0);
  const std::vector<TruthRow> truth = readTruthCsv(out + "/truth.csv");
  ASSERT_EQ(truth.size(), 2u);
  EXPECT_TRUE(truth[0].has_up);
  EXPECT_NEAR(truth[0].up_bf_nT, 500, 1e-9);
  // the same cruise in memory: the files hold its casts
  const SimulatedCruise sim = simulate(scenarioText(
      2, 0.03, "up_spurious_field_nT: {forward: [500, 500], starboard: [0, 0]}", true, ""));
  for (int n = 1; n <= 2; ++n) {
    char base[64];
    std::snprintf(base, sizeof base, "%s/raw/STA_%03d", out.c_str(), n);
    const LadcpCast m = pd0ToLadcpCast(readPd0File(std::string(base) + "_01m.000"));
    const LadcpCast s = pd0ToLadcpCast(readPd0File(std::string(base) + "_01s.000"));
    EXPECT_TRUE(m.looks_down);
    EXPECT_FALSE(s.looks_down);
    const SimulatedStation& st = sim.stations[n - 1];
    ASSERT_EQ(m.ensembles(), st.cast.ensembles());
    ASSERT_EQ(s.ensembles(), st.up.ensembles());
    EXPECT_NEAR(wrap180(s.heading[10] - st.up.heading[10]), 0.0, 0.005 + 1e-9);
    const CtdCast ctd = readCtdCnv(std::string(base) + "_time.cnv");
    // CTD clock = LADCP clock + 2.5 s, the record from kCtdMarginS before
    // the first ensemble; depth at the first scan = first ensemble's
    EXPECT_NEAR(ctd.time.front(), st.cast.time.front() + 2.5 - kCtdMarginS, 0.0005 + 1e-6);
    EXPECT_NEAR(depthFromPressureUnesco1983(ctd.pressure_dbar.front(), truth[n - 1].lat),
                st.cast.depth.front(), 1e-3);
    // the package depth at the LADCP ensembles back from the CTD: undo the
    // clock offset, interpolate the 1 Hz depths; exact on the straight parts
    // of the depth-time curve, within half a second of winch at its corners
    std::size_t i = 0, close = 0;
    double worst = 0;
    for (std::size_t j = 0; j < st.cast.ensembles(); ++j) {
      const double t = st.cast.time[j] + 2.5;
      while (i + 2 < ctd.scans() && ctd.time[i + 1] < t) ++i;
      const double f = (t - ctd.time[i]) / (ctd.time[i + 1] - ctd.time[i]);
      const double z0 = depthFromPressureUnesco1983(ctd.pressure_dbar[i], truth[n - 1].lat);
      const double z1 = depthFromPressureUnesco1983(ctd.pressure_dbar[i + 1], truth[n - 1].lat);
      const double err = std::fabs(z0 + std::clamp(f, 0.0, 1.0) * (z1 - z0) - st.cast.depth[j]);
      worst = std::max(worst, err);
      close += err < 2e-3;
    }
    EXPECT_LT(worst, 0.5);
    EXPECT_GT(close, st.cast.ensembles() - 6);
    // and the velocities of both heads, as in the writer's round trip
    double du = 0;
    for (std::size_t k = 0; k < st.cast.u.size(); ++k) {
      if (std::isfinite(st.cast.u[k])) du = std::max(du, std::fabs(m.u[k] - st.cast.u[k]));
      if (std::isfinite(st.up.v[k])) du = std::max(du, std::fabs(s.v[k] - st.up.v[k]));
    }
    EXPECT_LT(du, 1.25e-3);
  }
  std::system(("rm -rf " + folder).c_str());
}

// The SADCP's transducer misalignment (sadcp.misalignment_deg): with no
// ocean and no noise, the SADCP sees only its own error, the ship's
// velocity relative to still water turned by the misalignment and the
// ship's velocity added back: S = V (1 - e^{i phi}) (closed form), V the
// ship's velocity from the profiles' positions.  Zero misalignment gives an
// SADCP of exactly zero; |phi| > 10 deg is refused.
TEST(SimSadcp, MisalignmentTurnsTheVelocityRelativeToTheShip) {
  Scenario s = compasscal_test::smallScenario(2, 3000, -1000);
  s.barotropic_sd_ms = s.surface_sd_ms = s.tide_ms = 0;
  s.sadcp_noise_ms = 0;
  const SimulatedCruise still = simulateCruise(s);
  for (std::size_t i = 0; i < still.sadcp.u.size(); ++i) {
    ASSERT_EQ(still.sadcp.u[i], 0.0);
    ASSERT_EQ(still.sadcp.v[i], 0.0);
  }
  s.sadcp_misalignment_deg = 2.0;
  const SimulatedCruise turned = simulateCruise(s);
  const SadcpProfiles& p = turned.sadcp;
  const auto& g = GeographicLib::Geodesic::WGS84();
  std::size_t a = 0;
  int checked = 0;
  for (std::size_t k = 1; k <= p.profiles(); ++k) {
    if (k < p.profiles() && p.time[k] - p.time[k - 1] < 600) continue;  // one station's window
    const std::size_t b = k - 1;
    double s12 = 0, azi1 = 0, azi2 = 0;
    g.Inverse(p.lat[a], p.lon[a], p.lat[b], p.lon[b], s12, azi1, azi2);
    const double dt = p.time[b] - p.time[a];
    const Complex V = std::polar(s12 / dt, (90.0 - azi1) * kDegToRad);  // east + i north
    Complex mean(0, 0);
    for (std::size_t j = a * p.cells; j < (b + 1) * p.cells; ++j) mean += Complex(p.u[j], p.v[j]);
    mean /= static_cast<double>((b + 1 - a) * p.cells);
    const Complex expected = V * (1.0 - std::polar(1.0, 2.0 * kDegToRad));
    EXPECT_GT(std::abs(expected), 0.002) << "the ship should drift";
    EXPECT_LT(std::abs(mean - expected), 0.15 * std::abs(expected)) << mean << " vs " << expected;
    ++checked;
    a = k;
  }
  EXPECT_EQ(checked, 2);
  std::string text = "scenario: x\nseed: 1\nstart_time: 2001-05-01T00:00:00Z\nstation_interval_h: 3\n"
                     "track: [[50, -30], [52, -32]]\nmagnetic: {horizontal_field_nT: 18000, declination_deg: 0}\n"
                     "compasses: [{name: C1, stations: 1, spurious_field_nT: {forward: [0, 0], starboard: [0, 0]}}]\n"
                     "sadcp: {misalignment_deg: 11}\n";
  EXPECT_THROW(scenarioFromYaml(YAML::Load(text), "bad", "."), std::runtime_error);
}
