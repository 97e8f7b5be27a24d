#include <gtest/gtest.h>

#include <cmath>

#include "compasscal/core/heading_model.h"
#include "compasscal/report/tool_exports.h"

using namespace compasscal;

// Each tool, used as its documentation says, must do what our correction
// does: turn the heading to the actual one and the velocity by exp(-iC).
TEST(ToolExports, EveryConventionReproducesTheCorrection) {
  const double a = 12.5, b = -31.0, c = 4.0;
  const ToolExports e = toolExports(0.0, a, b);
  const ToolExports k = toolExports(c, 0.0, 0.0);
  const HeadingModel m = HeadingModel::sinusoid(a, b);
  for (double th = 0; th < 360; th += 17.5) {
    const double C = m.correction(th);
    EXPECT_NEAR(wrap180(ladcpprocCorrectedHeading(th, e) - (th + C)), 0, 1e-12);
    const Complex w = 0.8 * unitAlongBearing(th + 40);
    EXPECT_NEAR(std::abs(codasRotate(w, th, e) - applyHeadingCorrection(w, C)), 0, 1e-14);
    // the constant: LDEO_IX turns clockwise by hdg_offset
    EXPECT_NEAR(std::abs(ldeoRotate(w, k) - applyHeadingCorrection(w, c)), 0, 1e-14);
    EXPECT_NEAR(wrap180(ladcpprocCorrectedHeading(th, k) - (th + c)), 0, 1e-12);
  }
  // a clockwise turn: the bearing grows by C
  EXPECT_NEAR(bearingDeg(ldeoRotate(unitAlongBearing(10), k)), 14.0, 1e-12);
}
