// Pressure -> depth (UNESCO 1983, Fofonoff & Millard) against published and
// independently derived values.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

#include "compasscal/io/ctd_cnv.h"
#include "compasscal/core/pressure_depth.h"

namespace compasscal {
namespace {

TEST(PressureDepth, UnescoTechPaper44CheckValue) {
  // UNESCO Tech. Pap. Mar. Sci. 44 (1983), depth check value.
  EXPECT_NEAR(depthFromPressureUnesco1983(10000.0, 30.0), 9712.653, 0.0005);
}

TEST(PressureDepth, ZeroPressureIsZeroDepthAndNaNPropagates) {
  EXPECT_DOUBLE_EQ(depthFromPressureUnesco1983(0.0, 45.0), 0.0);
  EXPECT_TRUE(std::isnan(depthFromPressureUnesco1983(std::nan(""), 45.0)));
}

TEST(PressureDepth, HandDerivedValueAtEquator) {
  // p = 1000 dbar, lat 0 (x = 0), worked by hand:
  //   numerator = 9.72659*1000 - 2.2512e-5*1e6 + 2.279e-10*1e9 - 1.82e-15*1e12
  //             = 9726.59 - 22.512 + 0.2279 - 0.00182 = 9704.30408
  //   g = 9.780318 + 1.092e-6*1000 = 9.781410
  //   z = 9704.30408 / 9.781410 = 992.117096 m
  EXPECT_NEAR(depthFromPressureUnesco1983(1000.0, 0.0), 9704.30408 / 9.781410, 1e-9);
  EXPECT_NEAR(depthFromPressureUnesco1983(1000.0, 0.0), 992.1171, 1e-4);
}

TEST(PressureDepth, HandDerivedValueAtPole) {
  // p = 1000 dbar, lat 90 (x = 1): g = 9.780318*(1 + 5.2788e-3 + 2.36e-5)
  //   + 1.092e-3 = 9.780318*1.0053024 + 0.001092 = 9.833269... ;
  // z = 9704.30408 / g.
  const double g = 9.780318 * 1.0053024 + 1.092e-3;
  EXPECT_NEAR(gravityUnesco1983(90.0, 1000.0), g, 1e-12);
  EXPECT_NEAR(depthFromPressureUnesco1983(1000.0, 90.0), 9704.30408 / g, 1e-9);
  EXPECT_NEAR(depthFromPressureUnesco1983(1000.0, -90.0), 9704.30408 / g, 1e-9);
}

TEST(PressureDepth, GravityAt45Degrees) {
  // x = sin^2(45) = 0.5: 9.780318 * (1 + 0.5*(5.2788e-3 + 0.5*2.36e-5))
  EXPECT_NEAR(gravityUnesco1983(45.0, 0.0), 9.780318 * (1 + 0.5 * (5.2788e-3 + 1.18e-5)), 1e-12);
}

TEST(PressureDepth, VectorVersionMatchesScalar) {
  const std::vector<double> p{0.0, 10.0, 500.0, std::nan(""), 6000.0};
  const auto z = depthFromPressureUnesco1983(p, 26.9945);
  ASSERT_EQ(z.size(), p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (std::isnan(p[i])) EXPECT_TRUE(std::isnan(z[i]));
    else EXPECT_DOUBLE_EQ(z[i], depthFromPressureUnesco1983(p[i], 26.9945));
  }
}

TEST(PressureDepth, BadLatitudeThrows) {
  EXPECT_THROW(depthFromPressureUnesco1983(100.0, 91.0), std::invalid_argument);
  EXPECT_THROW(depthFromPressureUnesco1983(100.0, std::nan("")), std::invalid_argument);
  EXPECT_THROW(depthFromPressureUnesco1983(std::vector<double>{1.0}, -95.0), std::invalid_argument);
}

// Sea-Bird's own software wrote depSM ("Depth [salt water, m]") next to prDM
// in the binned WS1501 profile, at the NMEA latitude of the header: an
// independent implementation of the same formula, printed to 1 mm.
TEST(PressureDepth, MatchesSeabirdDepSMOnRealProfile) {
  const std::string path = COMPASSCAL_SOURCE_DIR "/../shared/data/ladcp/WS1501_profile_004.cnv";
  if (!std::ifstream(path)) GTEST_SKIP() << "real data not found: " << path;
  const CtdCast c = readCtdCnv(path);
  ASSERT_FALSE(c.depth_m.empty());
  ASSERT_TRUE(std::isfinite(c.lat));
  std::size_t n = 0;
  double worst = 0;
  for (std::size_t i = 0; i < c.scans(); ++i) {
    if (!std::isfinite(c.pressure_dbar[i]) || !std::isfinite(c.depth_m[i])) continue;
    const double z = depthFromPressureUnesco1983(c.pressure_dbar[i], c.lat);
    worst = std::max(worst, std::fabs(z - c.depth_m[i]));
    ++n;
  }
  EXPECT_EQ(n, 637u);
  // 0.0005 m print rounding, plus depSM and prDM being bin averages of
  // per-scan values (depth of the mean pressure != mean of the depths).
  EXPECT_LE(worst, 0.001);
  // Hand-read end points: prDM 4.000 -> depSM 3.974; prDM 640.000 -> 634.811.
  EXPECT_NEAR(depthFromPressureUnesco1983(4.0, c.lat), 3.974, 0.0006);
  EXPECT_NEAR(depthFromPressureUnesco1983(640.0, c.lat), 634.811, 0.0006);
}

}  // namespace
}  // namespace compasscal
