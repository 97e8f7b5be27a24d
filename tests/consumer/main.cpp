// A program built against an installed compasscal (tests/install_consumer.sh):
// a hard-iron heading model and the convention that applies a correction, from
// the installed headers and libraries.  Exits non-zero on a wrong answer.
#include <cmath>
#include <cstdio>

#include "compasscal/core/conventions.h"
#include "compasscal/core/heading_model.h"

int main() {
  using compasscal::HeadingModel;
  // A forward spurious field of 5000 nT against H = 20000 nT: at a measured
  // heading of 90 deg the correction is asin(5000/20000) = 14.4775 deg.
  const HeadingModel model = HeadingModel::hardIron(5000.0, 0.0, 20000.0);
  const double c_deg = model.correction(90.0);
  // A current of 1 m/s toward north, corrected by C: w * exp(-i C).
  const compasscal::Complex w =
      compasscal::applyHeadingCorrection({0.0, 1.0}, c_deg);
  std::printf("consumer: C(90) = %.4f deg, corrected bearing %.4f deg\n",
              c_deg, compasscal::bearingDeg(w));
  const double expected = std::asin(0.25) * compasscal::kRadToDeg;
  const bool ok = std::abs(c_deg - expected) < 1e-9 &&
                  std::abs(compasscal::bearingDeg(w) - expected) < 1e-9;
  return ok ? 0 : 1;
}
