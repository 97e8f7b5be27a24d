// compasscal: heading-error models C(theta_M), all functions of the *measured*
// heading (docs/design.md §2).  C = theta_actual - theta_measured, degrees.
#pragma once

#include <string>

namespace compasscal {

/// Which model a correction follows.
enum class HeadingModelKind {
  kNone,       ///< C = 0
  kConstant,   ///< C = c
  kSinusoid,   ///< C = a cos(theta_M) + b sin(theta_M)         (paper §3.2)
  kHardIron,   ///< C = asin((b_r cos theta_M + b_f sin theta_M) / H)
  /// The full deviation card as physics (deviation_card.h): constant c plus
  /// the exact error of hard iron (b_f, b_r) nT and symmetric trace-free soft
  /// iron (soft_diag, soft_off) against H.
  kDeviationCard,
  /// The empirical five-term card
  /// C = c + a cos theta_M + b sin theta_M + a2 cos 2theta_M + b2 sin 2theta_M
  /// (the classic A + C cos + B sin + E cos 2 + D sin 2).
  kFiveTerm,
};

/// A heading correction as a function of measured heading.
///
/// Angles in degrees; fields in nT.  For kHardIron the spurious field
/// (forward b_f, starboard b_r, package coordinates) must be weaker than the
/// Earth's horizontal field H (|b| < H): otherwise the compass does not cover
/// 360° and no model can invert it; valid() is then false and correction()
/// returns NaN.
struct HeadingModel {
  HeadingModelKind kind = HeadingModelKind::kNone;
  double constant_deg = 0.0;  ///< kConstant: c
  double a_deg = 0.0;         ///< kSinusoid: cosine coefficient
  double b_deg = 0.0;         ///< kSinusoid: sine coefficient
  double bf_nT = 0.0;         ///< kHardIron: forward component
  double br_nT = 0.0;         ///< kHardIron: starboard component
  double H_nT = 0.0;          ///< kHardIron, kDeviationCard: Earth's horizontal field, > 0
  double soft_diag = 0.0;     ///< kDeviationCard: (S_ff - S_ss)/2, dimensionless
  double soft_off = 0.0;      ///< kDeviationCard: (S_fs + S_sf)/2, dimensionless
  double a2_deg = 0.0;        ///< kFiveTerm: cos 2theta_M coefficient
  double b2_deg = 0.0;        ///< kFiveTerm: sin 2theta_M coefficient

  static HeadingModel none() { return {}; }
  static HeadingModel constant(double c_deg);
  static HeadingModel sinusoid(double a_deg, double b_deg);
  static HeadingModel hardIron(double bf_nT, double br_nT, double H_nT);
  /// constant_deg c, hard iron (b_f, b_r) nT, soft iron (sd, so), H nT.
  static HeadingModel deviationCard(double c_deg, double bf_nT, double br_nT, double soft_diag,
                                    double soft_off, double H_nT);
  static HeadingModel fiveTerm(double c_deg, double a_deg, double b_deg, double a2_deg,
                               double b2_deg);

  /// false for a hard-iron field at least as strong as H (kHardIron), or a
  /// card whose field cannot give every reading (kDeviationCard).
  bool valid() const;
  /// C(theta_M) in degrees for a measured heading in degrees (any value).
  double correction(double measured_heading_deg) const;
  /// Short description for reports, e.g. "sinusoid a=12.0 b=-3.5 deg".
  std::string describe() const;
};

/// First Fourier harmonic (a, b) in degrees of a model's C over uniformly
/// sampled measured headings: a = (1/pi) ∫ C cos, b = (1/pi) ∫ C sin.  This is
/// what a perfect sinusoid fit of the model finds.  samples >= 16.
void firstHarmonic(const HeadingModel& model, double* a_deg, double* b_deg,
                   int samples = 720);

/// The mean and the first two Fourier harmonics of a model's C over
/// uniformly sampled measured headings, deg: C ~ c0 + a cos θ + b sin θ +
/// a2 cos 2θ + b2 sin 2θ + higher orders (exact for the constant, the
/// sinusoid and the five-term card).  samples >= 16.
struct FourierTerms {
  double c0_deg = 0, a_deg = 0, b_deg = 0, a2_deg = 0, b2_deg = 0;
};
FourierTerms fourierTerms(const HeadingModel& model, int samples = 720);

/// Amplitude (deg, >= 0) and phase (deg, [0, 360)) of a sinusoid:
/// a cos θ + b sin θ = amp cos(θ - phase).
void amplitudePhase(double a_deg, double b_deg, double* amp_deg,
                    double* phase_deg);

}  // namespace compasscal
