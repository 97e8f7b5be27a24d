// compasscal: the deviation card of a magnetic compass as physics
// (docs/design.md §11).
//
// The compass measures the horizontal field in its own axes (forward f,
// starboard s):
//
//     M = (I + S) h + b,        h = H (cos theta, -sin theta)
//
// with theta the compass's true heading (deg clockwise from magnetic north),
// H the Earth's horizontal field (nT), S a 2x2 soft-iron matrix
// (dimensionless), b the hard-iron field (nT); it reads
// theta_M = atan2(-M_s, M_f).  The package (the ADCP's beams) points
// mounting_deg clockwise of the compass's forward axis.
//
// What a heading record can identify: write I + S = r R(phi) + E_raw with
// R(phi) a rotation and E_raw symmetric and trace-free.  The scale r (from
// the trace of S) multiplies h and, divided into b, turns no heading; the
// rotation phi (the antisymmetric part of S) turns every heading by the same
// angle, indistinguishable from the mounting offset.  What remains is
//
//     C(theta_M) = c + C_card(theta_M; b*/H, E*)
//
// with c the total constant (mounting + phi), b* = b / r (nT) and
// E* = [[sd, so], [so, -sd]] = E_raw R(-phi) / r the symmetric trace-free
// soft iron: five parameters per compass.  To first order
// C ~ c + (b*_s cos theta_M + b*_f sin theta_M)/H + so cos 2theta_M + sd sin 2theta_M
// (the classic card A + B sin + C cos + D sin 2 + E cos 2 with D = sd, E = so
// in radians).
#pragma once

#include <cmath>

namespace compasscal {

/// The card's identifiable parameters (see above).  Angles in degrees,
/// fields in nT, soft iron dimensionless.
struct DeviationCard {
  double constant_deg = 0;  ///< c: mounting offset + antisymmetric soft iron
  double bf_nT = 0;         ///< b*_f: hard iron, forward (divided by r)
  double br_nT = 0;         ///< b*_s: hard iron, starboard
  double soft_diag = 0;     ///< sd = (E*_ff - E*_ss)/2 ~ the sin 2theta term (rad)
  double soft_off = 0;      ///< so = E*_fs = E*_sf ~ the cos 2theta term (rad)
};

/// The identifiable card of a compass with soft iron S (row-major
/// {S_ff, S_fs, S_sf, S_ss}, forward/starboard axes, mapping h to M), hard
/// iron (bf, br) nT and mounting offset (deg).  Requires det(I + S) > 0.
DeviationCard deviationCardFromPhysics(const double soft_iron[4], double bf_nT, double br_nT,
                                       double mounting_deg);

/// The parts of deviationCardRotation that depend on the card alone (not on
/// the reading): computed once per card, used for every reading.  bf, br in
/// units of H (b*/H); sd, so dimensionless.
template <typename T>
struct DeviationCardField {
  T sd, so;
  T wf, ws;   ///< w = (I - E) b/H
  T kappa;    ///< (I + E)(I - E) = kappa I
  T ww;       ///< |w|^2
  bool valid; ///< false where the compass would not cover 360 deg

  DeviationCardField(const T& bf, const T& br, const T& sd_in, const T& so_in)
      : sd(sd_in),
        so(so_in),
        wf(bf - sd_in * bf - so_in * br),
        ws(br - so_in * bf + sd_in * br),
        kappa(T(1.0) - sd_in * sd_in - so_in * so_in),
        ww(wf * wf + ws * ws),
        valid((kappa > T(0.0)) && (ww < kappa * kappa)) {}

  /// cos and sin of C_card at the measured heading theta_M (its cosine and
  /// sine); requires valid.
  void rotation(double cos_m, double sin_m, T* cos_c, T* sin_c) const {
    using std::sqrt;
    // u: the unit reading in (f, s); v = (I - E) u
    const double uf = cos_m, us = -sin_m;
    const T vf = uf - sd * uf - so * us, vs = us - so * uf + sd * us;
    // h/H = (lambda v - w)/kappa with |h| = H: lambda > 0 solves
    // lambda^2 |v|^2 - 2 lambda v.w + |w|^2 - kappa^2 = 0
    const T vv = vf * vf + vs * vs, vw = vf * wf + vs * ws;
    const T lambda = (vw + sqrt(vw * vw - vv * (ww - kappa * kappa))) / vv;
    const T gf = lambda * vf - wf, gs = lambda * vs - ws;  // along h
    const T g = sqrt(gf * gf + gs * gs);
    // e^{i theta} = (g_f - i g_s)/|g|, e^{iC} = e^{i theta} e^{-i theta_M}
    *cos_c = (gf * cos_m - gs * sin_m) / g;
    *sin_c = (-gf * sin_m - gs * cos_m) / g;
  }
};

/// The card's heading error without its constant: cos and sin of
/// C_card = theta - theta_M at the measured heading theta_M (given by its
/// cosine and sine), exactly (no harmonic expansion).  bf, br in units of H
/// (b*/H); sd, so dimensionless.  Returns false where the field model
/// cannot give this reading (|(I - E) b/H| >= 1 - sd^2 - so^2: the compass
/// would not cover 360 deg).  Templated so that Ceres' Jets differentiate
/// it.  For many readings of one card, DeviationCardField once and its
/// rotation per reading give the same numbers.
template <typename T>
bool deviationCardRotation(double cos_m, double sin_m, const T& bf, const T& br, const T& sd,
                           const T& so, T* cos_c, T* sin_c) {
  const DeviationCardField<T> field(bf, br, sd, so);
  if (!field.valid) return false;
  field.rotation(cos_m, sin_m, cos_c, sin_c);
  return true;
}

/// The first harmonic (a, b), deg, of the card's C_card(theta_M) =
/// a cos theta_M + b sin theta_M + ... by a `points`-point quadrature of the
/// exact rotation over the measured heading (a = (1/pi) int C cos,
/// b = (1/pi) int C sin; the constant c adds none).  bf, br in units of H;
/// sd, so dimensionless.  False where the card cannot give every reading.
/// Templated for Ceres' Jets (the heading-oscillation evidence of the card's
/// walk, docs/design.md §11).
template <typename T>
bool deviationCardFirstHarmonic(const T& bf, const T& br, const T& sd, const T& so, T* a_deg,
                                T* b_deg, int points = 72) {
  using std::atan2;
  const DeviationCardField<T> field(bf, br, sd, so);
  if (!field.valid) return false;
  T sa = T(0.0), sb = T(0.0);
  for (int i = 0; i < points; ++i) {
    const double th = 2 * 3.14159265358979323846 * i / points;
    const double cm = std::cos(th), sm = std::sin(th);
    T cc, sc;
    field.rotation(cm, sm, &cc, &sc);
    const T c = atan2(sc, cc) * (180.0 / 3.14159265358979323846);
    sa += c * cm;
    sb += c * sm;
  }
  *a_deg = sa * (2.0 / points);
  *b_deg = sb * (2.0 / points);
  return true;
}

}  // namespace compasscal
