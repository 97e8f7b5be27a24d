#include "compasscal/core/deviation_card.h"

#include "compasscal/core/conventions.h"

namespace compasscal {

DeviationCard deviationCardFromPhysics(const double S[4], double bf_nT, double br_nT,
                                       double mounting_deg) {
  // I + S = r R(phi) + E_raw, R(phi) = [[cos, -sin], [sin, cos]]
  const double pff = 1 + S[0], pfs = S[1], psf = S[2], pss = 1 + S[3];
  const double alpha = 0.5 * (pff + pss), beta = 0.5 * (psf - pfs);
  const double r = std::hypot(alpha, beta), phi = std::atan2(beta, alpha);
  const double p = 0.5 * (pff - pss), q = 0.5 * (pfs + psf);  // E_raw = [[p, q], [q, -p]]
  // R(phi) turns every reading by -phi: C gains +phi; E* = E_raw R(-phi)/r
  const double c = std::cos(phi), s = std::sin(phi);
  DeviationCard card;
  card.constant_deg = mounting_deg + phi * kRadToDeg;
  card.bf_nT = bf_nT / r;
  card.br_nT = br_nT / r;
  card.soft_diag = (p * c - q * s) / r;
  card.soft_off = (p * s + q * c) / r;
  return card;
}

}  // namespace compasscal
