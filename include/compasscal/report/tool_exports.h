// compasscal: the fitted corrections in the sign conventions of the tools
// oceanographers already use (docs/design.md §1).  Our convention: C = theta_actual
// - theta_measured, w_true = w_measured * exp(-iC) (a clockwise turn by C).
//
//  * LDEO_IX: p.hdg_offset (deg), a heading-independent rotation of the
//    velocities, positive clockwise: hdg_offset = c.
//  * Thurnherr's LADCPproc -c offset,cos,sin: a heading bias subtracted from
//    the measured heading, bias(theta) = offset + cos*cos(theta) +
//    sin*sin(theta), theta_corrected = theta - bias: so bias = -C.
//  * CODAS rotate (rotate.cnt): angle = angle_0 + angle_cos_H cos(H) +
//    angle_sin_H sin(H), the transducer's forward axis counterclockwise of the
//    heading reference, i.e. velocities are turned counterclockwise by angle:
//    angle = -C (H being the heading the correction is a function of).
#pragma once

#include "compasscal/core/conventions.h"

namespace compasscal {

/// One correction, C(theta) = c + a cos(theta) + b sin(theta) (deg), in
/// every tool's terms.
struct ToolExports {
  double ldeo_hdg_offset_deg = 0;  ///< LDEO_IX p.hdg_offset (the constant part)
  double ladcpproc_offset_deg = 0, ladcpproc_cos_deg = 0, ladcpproc_sin_deg = 0;
  double codas_angle_0_deg = 0, codas_angle_cos_H_deg = 0, codas_angle_sin_H_deg = 0;
};

/// Express C = c + a cos + b sin (deg) in the tools' conventions.
ToolExports toolExports(double c_deg, double a_deg, double b_deg);

/// LADCPproc's documented use of -c: the corrected heading (deg).
double ladcpprocCorrectedHeading(double measured_deg, const ToolExports& e);
/// CODAS rotate's documented use: the velocity turned counterclockwise by
/// angle(heading) (deg).
Complex codasRotate(Complex w, double heading_deg, const ToolExports& e);
/// LDEO_IX's documented use of hdg_offset: the velocity turned clockwise.
Complex ldeoRotate(Complex w, const ToolExports& e);

}  // namespace compasscal
