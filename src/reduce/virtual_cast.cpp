#include "compasscal/reduce/virtual_cast.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace compasscal {

const char* windowName(CastWindow w) {
  switch (w) {
    case CastWindow::kDown: return "down";
    case CastWindow::kUp: return "up";
    case CastWindow::kMean: return "mean";
  }
  return "?";
}

CastWindow windowFromName(const std::string& name) {
  if (name == "down") return CastWindow::kDown;
  if (name == "up") return CastWindow::kUp;
  if (name == "mean") return CastWindow::kMean;
  throw std::invalid_argument("unknown virtual cast '" + name +
                              "' (expected down, up or mean)");
}

void VirtualCast::compress() {
  const int N = kMomentOrder;
  moments.assign(2 * N + 1, Complex(0, 0));
  for (std::size_t j = 0; j < weight.size(); ++j) {
    const double th = heading_deg[j] * kDegToRad;
    const Complex e1 = std::polar(1.0, th);
    Complex ep = weight[j];  // c e^{i n th}, n = 0, 1, ...
    Complex em = weight[j];  // c e^{-i n th}
    moments[N] += weight[j];
    for (int n = 1; n <= N; ++n) {
      ep *= e1;
      em *= std::conj(e1);
      moments[N + n] += ep;
      moments[N - n] += em;
    }
  }
}

Complex VirtualCast::evaluate(const HeadingModel& model) const {
  Complex v = drift;
  for (std::size_t j = 0; j < weight.size(); ++j)
    v += applyHeadingCorrection(weight[j], model.correction(heading_deg[j]));
  return v;
}

Complex VirtualCast::evaluateHeads(const HeadingModel& primary,
                                   const HeadingModel& second) const {
  const std::size_t first_second = weight.size() - std::min(second_count, weight.size());
  Complex v = drift;
  for (std::size_t j = 0; j < weight.size(); ++j) {
    const HeadingModel& m = j < first_second ? primary : second;
    v += applyHeadingCorrection(weight[j], m.correction(heading_deg[j]));
  }
  return v;
}

std::vector<Complex> VirtualCast::headMoments(int head) const {
  const std::size_t first_second = weight.size() - std::min(second_count, weight.size());
  VirtualCast part;
  const std::size_t lo = head == 0 ? 0 : first_second;
  const std::size_t hi = head == 0 ? first_second : weight.size();
  part.heading_deg.assign(heading_deg.begin() + lo, heading_deg.begin() + hi);
  part.weight.assign(weight.begin() + lo, weight.begin() + hi);
  part.compress();
  return part.moments;
}

Complex VirtualCast::evaluateSinusoid(double a_deg, double b_deg) const {
  if (moments.size() != 2 * kMomentOrder + 1)
    throw std::logic_error("VirtualCast::evaluateSinusoid before compress()");
  const double a = a_deg * kDegToRad, b = b_deg * kDegToRad;
  int order, terms;
  sinusoidSeriesLength(a * a + b * b, &order, &terms);
  SinusoidBasis<double> basis;
  basis.build(a, b, order, terms);
  double re, im;
  basis.apply(moments.data(), kMomentOrder, drift, &re, &im);
  return {re, im};
}

void sinusoidSeriesLength(double s, int* order, int* terms) {
  // |J_m(A)| <= (A/2)^m / m!: stop when that is below 1e-17 of the leading term
  const double A = std::sqrt(std::max(s, 0.0));
  int m = 1;
  double bound = A / 2;
  while (m < kMomentOrder && bound > 1e-17) {
    ++m;
    bound *= (A / 2) / m;
  }
  *order = m;
  // power series of f_0 (the slowest): terms (s/4)^k / (k!)^2 below 1e-17
  int k = 0;
  double t = 1;
  while (k < 40 && (t > 1e-17 || k < 2)) {
    ++k;
    t *= (s / 4) / (double(k) * k);
  }
  *terms = k + 1;
}

Complex VirtualCast::evaluateFiveTerm(double c_deg, double a_deg, double b_deg, double a2_deg,
                                      double b2_deg) const {
  if (moments.size() != 2 * kMomentOrder + 1)
    throw std::logic_error("VirtualCast::evaluateFiveTerm before compress()");
  FiveTermBasis<double> basis;
  if (!basis.build(c_deg * kDegToRad, a_deg * kDegToRad, b_deg * kDegToRad, a2_deg * kDegToRad,
                   b2_deg * kDegToRad))
    return evaluate(HeadingModel::fiveTerm(c_deg, a_deg, b_deg, a2_deg, b2_deg));
  double re, im;
  basis.apply(moments.data(), kMomentOrder, drift, &re, &im);
  return {re, im};
}

Complex VirtualCast::evaluateConstant(double c_deg) const {
  return drift + applyHeadingCorrection(totalWeight(), c_deg);
}

Complex VirtualCast::totalWeight() const {
  if (moments.size() == 2 * kMomentOrder + 1) return moments[kMomentOrder];
  Complex s(0, 0);
  for (const Complex& c : weight) s += c;
  return s;
}

void addFirstOrderInformation(const VirtualCast& cast, double F[3]) {
  if (!(cast.sadcp_sigma > 0)) return;
  Complex da(0, 0), db(0, 0);  // -i times these: dV/da, dV/db per radian
  if (cast.moments.size() == 2 * kMomentOrder + 1) {
    // from the first moments M_{+-1} = sum_j c_vj e^{+-i theta_j} (compress)
    const Complex& mp = cast.moments[kMomentOrder + 1];
    const Complex& mm = cast.moments[kMomentOrder - 1];
    da = 0.5 * (mp + mm);
    db = (mp - mm) / Complex(0, 2);
  } else {
    const std::size_t n = std::min(cast.heading_deg.size(), cast.weight.size());
    for (std::size_t j = 0; j < n; ++j) {
      const double th = cast.heading_deg[j] * kDegToRad;
      da += cast.weight[j] * std::cos(th);
      db += cast.weight[j] * std::sin(th);
    }
  }
  const double w = kDegToRad * kDegToRad / (cast.sadcp_sigma * cast.sadcp_sigma);
  F[0] += std::norm(da) * w;
  F[1] += (da.real() * db.real() + da.imag() * db.imag()) * w;
  F[2] += std::norm(db) * w;
}

double firstOrderSigmaDeg(const double F[3]) {
  const double tr = F[0] + F[2], det = F[0] * F[2] - F[1] * F[1];
  const double lmin = 0.5 * (tr - std::sqrt(std::max(0.0, tr * tr - 4 * det)));
  return lmin > 1e-12 * std::max(tr, 1e-300) ? 1.0 / std::sqrt(lmin) : INFINITY;
}

}  // namespace compasscal
