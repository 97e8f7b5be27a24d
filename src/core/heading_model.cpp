#include "compasscal/core/heading_model.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "compasscal/core/conventions.h"
#include "compasscal/core/deviation_card.h"

namespace compasscal {

namespace {
/// A model of the kind with its constant term (deg); the other terms zero.
HeadingModel ofKind(HeadingModelKind kind, double c_deg = 0) {
  HeadingModel m;
  m.kind = kind;
  m.constant_deg = c_deg;
  return m;
}
}  // namespace

HeadingModel HeadingModel::constant(double c_deg) {
  return ofKind(HeadingModelKind::kConstant, c_deg);
}

HeadingModel HeadingModel::sinusoid(double a_deg, double b_deg) {
  HeadingModel m = ofKind(HeadingModelKind::kSinusoid);
  m.a_deg = a_deg;
  m.b_deg = b_deg;
  return m;
}

HeadingModel HeadingModel::hardIron(double bf_nT, double br_nT, double H_nT) {
  HeadingModel m = ofKind(HeadingModelKind::kHardIron);
  m.bf_nT = bf_nT;
  m.br_nT = br_nT;
  m.H_nT = H_nT;
  return m;
}

HeadingModel HeadingModel::deviationCard(double c_deg, double bf_nT, double br_nT,
                                         double soft_diag, double soft_off, double H_nT) {
  HeadingModel m = hardIron(bf_nT, br_nT, H_nT);
  m.kind = HeadingModelKind::kDeviationCard;
  m.constant_deg = c_deg;
  m.soft_diag = soft_diag;
  m.soft_off = soft_off;
  return m;
}

HeadingModel HeadingModel::fiveTerm(double c_deg, double a_deg, double b_deg, double a2_deg,
                                    double b2_deg) {
  HeadingModel m = sinusoid(a_deg, b_deg);
  m.kind = HeadingModelKind::kFiveTerm;
  m.constant_deg = c_deg;
  m.a2_deg = a2_deg;
  m.b2_deg = b2_deg;
  return m;
}

bool HeadingModel::valid() const {
  if (kind == HeadingModelKind::kDeviationCard) {
    double c, s;
    return H_nT > 0 && deviationCardRotation(1.0, 0.0, bf_nT / H_nT, br_nT / H_nT, soft_diag,
                                             soft_off, &c, &s);
  }
  if (kind != HeadingModelKind::kHardIron) return true;
  return H_nT > 0 && std::hypot(bf_nT, br_nT) < H_nT;
}

namespace {

/// The trigonometry of one measured heading a correction needs: its
/// cosine and sine, and those of twice it (the five-term card's).
struct HeadingTrig {
  double cos_t = 0, sin_t = 0, cos_2t = 0, sin_2t = 0;
};

HeadingTrig trigOf(double theta_rad, bool twice) {
  HeadingTrig t;
  t.cos_t = std::cos(theta_rad);
  t.sin_t = std::sin(theta_rad);
  if (twice) {
    t.cos_2t = std::cos(2 * theta_rad);
    t.sin_2t = std::sin(2 * theta_rad);
  }
  return t;
}

/// C in degrees at a heading given by its trigonometry (trigOf).
double correctionAt(const HeadingModel& m, const HeadingTrig& t) {
  switch (m.kind) {
    case HeadingModelKind::kNone:
      return 0.0;
    case HeadingModelKind::kConstant:
      return m.constant_deg;
    case HeadingModelKind::kSinusoid:
      return m.a_deg * t.cos_t + m.b_deg * t.sin_t;
    case HeadingModelKind::kHardIron: {
      if (!m.valid()) return std::numeric_limits<double>::quiet_NaN();
      const double s = (m.br_nT * t.cos_t + m.bf_nT * t.sin_t) / m.H_nT;
      return std::asin(s) * kRadToDeg;
    }
    case HeadingModelKind::kDeviationCard: {
      double c, s;
      if (!(m.H_nT > 0) || !deviationCardRotation(t.cos_t, t.sin_t, m.bf_nT / m.H_nT,
                                                  m.br_nT / m.H_nT, m.soft_diag, m.soft_off,
                                                  &c, &s))
        return std::numeric_limits<double>::quiet_NaN();
      return m.constant_deg + std::atan2(s, c) * kRadToDeg;
    }
    case HeadingModelKind::kFiveTerm:
      return m.constant_deg + m.a_deg * t.cos_t + m.b_deg * t.sin_t + m.a2_deg * t.cos_2t +
             m.b2_deg * t.sin_2t;
  }
  return 0.0;
}

/// The trigonometry of `samples` uniformly spaced headings 360 k / samples
/// deg (with twice each); the 720 of every model's harmonics computed once.
const std::vector<HeadingTrig>& sampledHeadings(int samples, std::vector<HeadingTrig>* own) {
  auto make = [](int n) {
    std::vector<HeadingTrig> t(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) t[static_cast<std::size_t>(k)] = trigOf(360.0 * k / n * kDegToRad, true);
    return t;
  };
  static const std::vector<HeadingTrig> k720 = make(720);
  if (samples == 720) return k720;
  *own = make(samples);
  return *own;
}

}  // namespace

double HeadingModel::correction(double theta_deg) const {
  return correctionAt(*this, trigOf(theta_deg * kDegToRad, kind == HeadingModelKind::kFiveTerm));
}

std::string HeadingModel::describe() const {
  char buf[160];
  switch (kind) {
    case HeadingModelKind::kNone:
      return "none";
    case HeadingModelKind::kConstant:
      std::snprintf(buf, sizeof buf, "constant %.3f deg", constant_deg);
      return buf;
    case HeadingModelKind::kSinusoid:
      std::snprintf(buf, sizeof buf, "sinusoid a=%.3f b=%.3f deg", a_deg, b_deg);
      return buf;
    case HeadingModelKind::kHardIron:
      std::snprintf(buf, sizeof buf, "hard iron bf=%.1f br=%.1f nT H=%.1f nT",
                    bf_nT, br_nT, H_nT);
      return buf;
    case HeadingModelKind::kDeviationCard:
      std::snprintf(buf, sizeof buf,
                    "deviation card c=%.3f deg bf=%.1f br=%.1f nT sd=%.4f so=%.4f H=%.1f nT",
                    constant_deg, bf_nT, br_nT, soft_diag, soft_off, H_nT);
      return buf;
    case HeadingModelKind::kFiveTerm:
      std::snprintf(buf, sizeof buf, "five-term card c=%.3f a=%.3f b=%.3f a2=%.3f b2=%.3f deg",
                    constant_deg, a_deg, b_deg, a2_deg, b2_deg);
      return buf;
  }
  return "?";
}

void firstHarmonic(const HeadingModel& model, double* a_deg, double* b_deg,
                   int samples) {
  if (samples < 16) samples = 16;
  double sa = 0, sb = 0;
  for (int k = 0; k < samples; ++k) {
    const double th = 360.0 * k / samples;
    const double c = model.correction(th);
    sa += c * std::cos(th * kDegToRad);
    sb += c * std::sin(th * kDegToRad);
  }
  *a_deg = 2.0 * sa / samples;
  *b_deg = 2.0 * sb / samples;
}

FourierTerms fourierTerms(const HeadingModel& model, int samples) {
  if (samples < 16) samples = 16;
  std::vector<HeadingTrig> own;
  const std::vector<HeadingTrig>& headings = sampledHeadings(samples, &own);
  FourierTerms f;
  for (const HeadingTrig& t : headings) {
    const double c = correctionAt(model, t);
    f.c0_deg += c / samples;
    f.a_deg += 2 * c * t.cos_t / samples;
    f.b_deg += 2 * c * t.sin_t / samples;
    f.a2_deg += 2 * c * t.cos_2t / samples;
    f.b2_deg += 2 * c * t.sin_2t / samples;
  }
  return f;
}

void amplitudePhase(double a_deg, double b_deg, double* amp_deg,
                    double* phase_deg) {
  *amp_deg = std::hypot(a_deg, b_deg);
  *phase_deg = wrap360(std::atan2(b_deg, a_deg) * kRadToDeg);
}

}  // namespace compasscal
