#include "compasscal/report/tool_exports.h"

#include <cmath>

namespace compasscal {

ToolExports toolExports(double c, double a, double b) {
  ToolExports e;
  e.ldeo_hdg_offset_deg = c;
  e.ladcpproc_offset_deg = -c;
  e.ladcpproc_cos_deg = -a;
  e.ladcpproc_sin_deg = -b;
  e.codas_angle_0_deg = -c;
  e.codas_angle_cos_H_deg = -a;
  e.codas_angle_sin_H_deg = -b;
  return e;
}

double ladcpprocCorrectedHeading(double theta, const ToolExports& e) {
  const double t = theta * kDegToRad;
  const double bias =
      e.ladcpproc_offset_deg + e.ladcpproc_cos_deg * std::cos(t) + e.ladcpproc_sin_deg * std::sin(t);
  return wrap360(theta - bias);
}

Complex codasRotate(Complex w, double heading_deg, const ToolExports& e) {
  const double h = heading_deg * kDegToRad;
  const double angle = e.codas_angle_0_deg + e.codas_angle_cos_H_deg * std::cos(h) +
                       e.codas_angle_sin_H_deg * std::sin(h);
  return w * std::polar(1.0, angle * kDegToRad);  // counterclockwise
}

Complex ldeoRotate(Complex w, const ToolExports& e) {
  return w * std::polar(1.0, -e.ldeo_hdg_offset_deg * kDegToRad);  // clockwise
}

}  // namespace compasscal
