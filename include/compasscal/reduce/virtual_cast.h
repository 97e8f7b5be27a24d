// compasscal: a virtual cast reduced to a function of the heading correction.
//
// After the shear-method processing (cast_reduction.h), the LADCP velocity of
// virtual cast v averaged over the SADCP layer is linear in the rotated data:
//
//     V_v(p) = D_v + sum_j exp(-i C(theta_j; p)) c_vj                 (docs/design.md §3)
//
// D_v (m/s) does not depend on the heading; c_vj (m/s, complex) is ensemble
// j's contribution.  The Fourier moments M_n = sum_j c_vj exp(i n theta_j)
// evaluate the sinusoid model exactly (Jacobi-Anger) at a cost independent of
// the number of ensembles.
#pragma once

#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "compasscal/core/conventions.h"
#include "compasscal/core/heading_model.h"

namespace compasscal {

/// Highest Fourier order kept.  With the power series of J_n(A)/A^n used in
/// evaluateSinusoid, the compressed evaluation is exact to better than 1e-12
/// relative for amplitudes A = hypot(a, b) up to 170°; the five-term card
/// (evaluateFiveTerm) needs the first harmonic's orders plus twice the
/// second's (40: a 60° first and an 8° second harmonic).
constexpr int kMomentOrder = 40;

/// Which window of the cast (paper §3): first minutes, last minutes, whole.
enum class CastWindow { kDown = 0, kUp = 1, kMean = 2 };
const char* windowName(CastWindow w);
/// "down", "up" or "mean" to CastWindow; throws std::invalid_argument.
CastWindow windowFromName(const std::string& name);

/// One virtual cast of one station: the reduced LADCP side and the SADCP side.
struct VirtualCast {
  CastWindow window = CastWindow::kMean;
  double t_start = 0, t_end = 0;   ///< window, UTC s since 1970
  Complex drift;                   ///< D_v = ship displacement / duration, m/s
  std::vector<double> heading_deg; ///< measured heading theta_j of contributors
  std::vector<Complex> weight;     ///< c_vj, m/s (declination folded in)
  std::vector<Complex> moments;    ///< M_n, n = -N..N at index n + N
  /// The last second_count contributors come from a second head of a
  /// dual-head LADCP (each at its own measured heading), the others from
  /// the primary (down) head; 0 for one head.
  std::size_t second_count = 0;

  Complex sadcp;                   ///< S_v, m/s (true north)
  double sadcp_sigma = 0;          ///< sigma_v, m/s: standard error + floor
  int sadcp_profiles = 0;          ///< SADCP profiles averaged
  /// The depths both sides are compared over (docs/design.md §3): the
  /// extent of the used SADCP profiles' spans of the comparison layer, m,
  /// and the profiles' mean share of the layer, 0-1 (1 where every profile
  /// covers the whole layer, or where no profile is used).
  double sadcp_top_m = 0, sadcp_bottom_m = 0;
  double sadcp_layer_share = 1;

  /// Fill moments from heading_deg and weight.
  void compress();
  /// V_v for an arbitrary model by the direct sum over ensembles, m/s.
  Complex evaluate(const HeadingModel& model) const;
  /// V_v with the primary head's contributors turned by primary and the
  /// second head's by second (per-head compass models), direct sum, m/s.
  Complex evaluateHeads(const HeadingModel& primary, const HeadingModel& second) const;
  /// The Fourier moments of one head's contributors only (head 0: primary,
  /// 1: second), n = -N..N at index n + N, as `moments`.
  std::vector<Complex> headMoments(int head) const;
  /// V_v for C = a cos θ + b sin θ through the moments, m/s (a, b in degrees).
  Complex evaluateSinusoid(double a_deg, double b_deg) const;
  /// V_v for the five-term card C = c + a cos θ + b sin θ + a2 cos 2θ +
  /// b2 sin 2θ (degrees) through the moments (FiveTermBasis); by the direct
  /// sum where the moments do not reach the orders it needs.  m/s.
  Complex evaluateFiveTerm(double c_deg, double a_deg, double b_deg, double a2_deg,
                           double b2_deg) const;
  /// V_v for a constant correction c (degrees): D + exp(-ic) M_0, exact.
  Complex evaluateConstant(double c_deg) const;
  /// Sum of the weights, M_0 = sum_j c_vj (m/s).
  Complex totalWeight() const;
};

/// The SADCP comparison's first-order information about the sinusoid's
/// (a, b) at a = b = 0 from one virtual cast, added to F (aa, ab, bb; per
/// deg^2, unit noise: sigma_v as stated): Re(J^H J) / sigma_v^2 with
/// J = dV/d(a, b) = -i (sum_j c_vj cos theta_j, sum_j c_vj sin theta_j) per
/// radian.  A kiting cast gives one direction; a cast spinning uniformly
/// gives almost nothing, since its mean sees the first harmonic only
/// through J_0(A), the amplitude to second order (docs/design.md §3).
/// Casts without SADCP (sigma_v <= 0) add nothing.
void addFirstOrderInformation(const VirtualCast& cast, double F[3]);

/// 1 / sqrt of the smallest eigenvalue of F (aa, ab, bb; per deg^2), in
/// deg: the first-order sigma along the worst-determined direction;
/// INFINITY where F is singular.
double firstOrderSigmaDeg(const double F[3]);

/// How many Fourier orders and power-series terms the sinusoid evaluation
/// needs for s = a^2 + b^2 (radians^2) to reach double precision; never more
/// than kMomentOrder orders.  s in [0, (170 deg)^2].
void sinusoidSeriesLength(double s, int* order, int* terms);

/// The factors of the Jacobi-Anger evaluation of the sinusoid model:
///   V = D + sum_{m>=0} (-i)^m f_m(s) [ conj(z)^m M_m + z^m M_-m ]
/// with z = a + i b (radians), s = |z|^2 and f_m(s) = J_m(|z|)/|z|^m as a
/// power series: smooth in (a, b), so Ceres' Jets can differentiate it.  Built
/// once per (a, b) and applied to any number of virtual casts.
template <typename T>
struct SinusoidBasis {
  int order = 0;
  T f[kMomentOrder + 1];
  T zr[kMomentOrder + 1], zi[kMomentOrder + 1];  // z^m

  /// a_rad, b_rad in radians; order <= kMomentOrder, terms >= 1.
  void build(const T& a_rad, const T& b_rad, int order_, int terms) {
    order = order_;
    const T s = a_rad * a_rad + b_rad * b_rad;
    zr[0] = T(1.0);
    zi[0] = T(0.0);
    double inv_fact_m = 1.0;  // 1 / (2^m m!)
    for (int m = 0; m <= order; ++m) {
      if (m > 0) {
        inv_fact_m /= (2.0 * m);
        zr[m] = zr[m - 1] * a_rad - zi[m - 1] * b_rad;
        zi[m] = zr[m - 1] * b_rad + zi[m - 1] * a_rad;
      }
      // f_m(s) = sum_k (-s/4)^k / (2^m k! (m+k)!)
      T term = T(inv_fact_m);
      T sum = term;
      for (int k = 0; k < terms; ++k) {
        term = term * (-s / 4.0) / double((k + 1) * (m + k + 1));
        sum = sum + term;
      }
      f[m] = sum;
    }
  }

  /// V = D + sum over the moments M[n + N], n = -N..N (N >= order).
  void apply(const Complex* M, int N, const Complex& D, T* re, T* im) const {
    T sum_re = T(D.real());
    T sum_im = T(D.imag());
    for (int m = 0; m <= order; ++m) {
      const Complex& Mp = M[N + m];
      const Complex& Mm = M[N - m];
      // conj(z)^m * Mp
      T cr = zr[m] * Mp.real() + zi[m] * Mp.imag();
      T ci = zr[m] * Mp.imag() - zi[m] * Mp.real();
      if (m > 0) {  // + z^m * Mm
        cr = cr + zr[m] * Mm.real() - zi[m] * Mm.imag();
        ci = ci + zr[m] * Mm.imag() + zi[m] * Mm.real();
      }
      switch (m % 4) {  // times (-i)^m
        case 0: sum_re = sum_re + f[m] * cr; sum_im = sum_im + f[m] * ci; break;
        case 1: sum_re = sum_re + f[m] * ci; sum_im = sum_im - f[m] * cr; break;
        case 2: sum_re = sum_re - f[m] * cr; sum_im = sum_im - f[m] * ci; break;
        default: sum_re = sum_re - f[m] * ci; sum_im = sum_im + f[m] * cr; break;
      }
    }
    *re = sum_re;
    *im = sum_im;
  }
};

/// The five-term card through the moments: exp(-iC(θ)) with
/// C = c + a cos θ + b sin θ + a2 cos 2θ + b2 sin 2θ is
///   exp(-ic) sum_k gamma_k e^{ikθ},  gamma_k = sum_{m + 2n = k} alpha_m beta_n,
/// where alpha_m are the Jacobi-Anger coefficients of exp(-i(a cos θ + b sin θ))
/// (SinusoidBasis: alpha_m = (-i)^|m| f_|m| conj(z)^m for m >= 0, z^|m| for
/// m < 0) and beta_n those of the second harmonic in 2θ; then
///   V = D + exp(-ic) sum_k gamma_k M_k.
/// Smooth in the parameters (Ceres' Jets differentiate it).
template <typename T>
struct FiveTermBasis {
  T gr[2 * kMomentOrder + 1], gi[2 * kMomentOrder + 1];  // gamma_k at k + kMomentOrder
  int order = 0;                                        // |k| <= order
  T cos_c, sin_c;

  /// Radians.  false when the orders needed exceed kMomentOrder (then use
  /// the direct sum over ensembles).
  bool build(const T& c, const T& a, const T& b, const T& a2, const T& b2) {
    using std::cos;
    using std::sin;
    auto value = [](const T& x) { return toDouble(x); };
    const double s1 = value(a) * value(a) + value(b) * value(b);
    const double s2 = value(a2) * value(a2) + value(b2) * value(b2);
    int o1, t1, o2, t2;
    sinusoidSeriesLength(s1, &o1, &t1);
    sinusoidSeriesLength(s2, &o2, &t2);
    if (o1 + 2 * o2 > kMomentOrder) return false;
    order = o1 + 2 * o2;
    SinusoidBasis<T> B1, B2;
    B1.build(a, b, o1, t1);
    B2.build(a2, b2, o2, t2);
    for (int k = 0; k <= 2 * kMomentOrder; ++k) gr[k] = gi[k] = T(0.0);
    for (int m = -o1; m <= o1; ++m) {
      T ar, ai;
      coefficient(B1, m, &ar, &ai);
      for (int n = -o2; n <= o2; ++n) {
        T br, bi;
        coefficient(B2, n, &br, &bi);
        const int k = m + 2 * n + kMomentOrder;
        gr[k] = gr[k] + ar * br - ai * bi;
        gi[k] = gi[k] + ar * bi + ai * br;
      }
    }
    cos_c = cos(c);
    sin_c = sin(c);
    return true;
  }

  /// V = D + exp(-ic) sum_k gamma_k M_k over the moments M[n + N], n = -N..N.
  void apply(const Complex* M, int N, const Complex& D, T* re, T* im) const {
    T sr = T(0.0), si = T(0.0);
    for (int k = -order; k <= order; ++k) {
      const Complex& Mk = M[N + k];
      const T& g_r = gr[k + kMomentOrder];
      const T& g_i = gi[k + kMomentOrder];
      sr = sr + g_r * Mk.real() - g_i * Mk.imag();
      si = si + g_r * Mk.imag() + g_i * Mk.real();
    }
    // exp(-ic) (sr + i si)
    *re = D.real() + cos_c * sr + sin_c * si;
    *im = D.imag() + cos_c * si - sin_c * sr;
  }

 private:
  template <typename U>
  static double toDouble(const U& x) {
    if constexpr (std::is_arithmetic<U>::value) return static_cast<double>(x);
    else return x.a;  // a Ceres Jet's value
  }
  /// alpha_m of a SinusoidBasis: (-i)^|m| f_|m| (conj(z)^m for m >= 0, z^|m| for m < 0).
  static void coefficient(const SinusoidBasis<T>& B, int m, T* re, T* im) {
    const int k = m < 0 ? -m : m;
    const T r = B.f[k] * B.zr[k];
    const T i = m >= 0 ? T(-(B.f[k] * B.zi[k])) : T(B.f[k] * B.zi[k]);
    switch (k % 4) {  // times (-i)^k
      case 0: *re = r; *im = i; break;
      case 1: *re = i; *im = -r; break;
      case 2: *re = -r; *im = -i; break;
      default: *re = -i; *im = r; break;
    }
  }
};

}  // namespace compasscal
