// Student's t 95% point against the published table and against the t
// density integrated numerically (a second implementation).
#include <gtest/gtest.h>

#include <cmath>

#include "compasscal/core/student_t.h"

namespace compasscal {
namespace {

/// P(|T| <= t) for nu degrees of freedom: Simpson's rule over the density
/// Gamma((nu+1)/2) / (sqrt(nu pi) Gamma(nu/2)) (1 + x^2/nu)^(-(nu+1)/2).
double centralProbability(double t, double nu) {
  const double c = std::exp(std::lgamma((nu + 1) / 2) - std::lgamma(nu / 2)) / std::sqrt(nu * M_PI);
  auto pdf = [&](double x) { return c * std::pow(1 + x * x / nu, -(nu + 1) / 2); };
  const int n = 20000;  // even
  const double h = t / n;
  double s = pdf(0) + pdf(t);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4 : 2) * pdf(i * h);
  return 2 * s * h / 3;
}

TEST(StudentT, PublishedTable) {
  // Abramowitz & Stegun (1964) Table 26.10, two-sided 5%
  EXPECT_NEAR(studentT975(1), 12.706205, 1e-6);
  EXPECT_NEAR(studentT975(3), 3.182446, 1e-6);
  EXPECT_NEAR(studentT975(10), 2.228139, 2e-4);
  EXPECT_NEAR(studentT975(12), 2.178813, 2e-4);
  EXPECT_NEAR(studentT975(20), 2.085963, 1e-4);
  EXPECT_NEAR(studentT975(30), 2.042272, 1e-4);
  EXPECT_NEAR(studentT975(60), 2.000298, 1e-4);
  EXPECT_NEAR(studentT975(120), 1.979930, 1e-4);
  EXPECT_NEAR(studentT975(1e9), 1.959964, 1e-6);
}

TEST(StudentT, CoversNinetyFivePercentOfTheDensity) {
  for (int nu = 1; nu <= 40; ++nu)
    EXPECT_NEAR(centralProbability(studentT975(nu), nu), 0.95, 1e-4) << nu;
}

TEST(StudentT, NoDegreeOfFreedomNoLimit) {
  EXPECT_TRUE(std::isinf(studentT975(0)));
  EXPECT_TRUE(std::isinf(studentT975(-3)));
  EXPECT_TRUE(std::isinf(studentT975(NAN)));
}

}  // namespace
}  // namespace compasscal
