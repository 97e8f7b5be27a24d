// Internal to solvers/joint: the misfit of one station's virtual casts under
// a deviation card, shared by the per-segment and the per-station (random
// walk) card fits (docs/design.md §11).
//
// Parameters in fitted units x_i; physical p_i = scale_i x_i:
//   physical card:  p = (c deg, b_f nT, b_r nT, sd, so), every contributing
//                   ensemble rotated exactly (deviation_card.h);
//   five-term card: p = (c, a, b, a2, b2) deg, through the Fourier moments
//                   (FiveTermBasis), by the direct sum where they do not
//                   reach the orders needed.
// r_v = (V_v - S_v) / (noise * sigma_v), (u, v) per cast.
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "compasscal/core/deviation_card.h"
#include "compasscal/reduce/virtual_cast.h"
#include "hard_iron_rotation.h"

namespace compasscal {

/// The physical card's rotation at one reading and its derivatives by hand:
/// dC/dq for q = (b_f/H, b_r/H, sd, so), the arguments of
/// DeviationCardField.  With e^{i theta} = (g_f - i g_s)/|g| (as
/// DeviationCardField::rotation), dC = (g_s dg_f - g_f dg_s)/|g|^2,
/// g = lambda v - w, and lambda's derivative from its quadratic
/// F = |v|^2 lambda^2 - 2 (v.w) lambda + |w|^2 - kappa^2 = 0:
/// dlambda = -dF / (2 sqrt(disc)).  Checked against Ceres' Jets
/// (tests/test_distinct_readings.cpp).
struct CardRotationDerivative {
  double bf, br, sd, so;
  DeviationCardField<double> field;
  CardRotationDerivative(double bf_H, double br_H, double sd_in, double so_in)
      : bf(bf_H), br(br_H), sd(sd_in), so(so_in), field(bf_H, br_H, sd_in, so_in) {}

  /// cos C, sin C and dC/dq[4] at the reading (cos, sin of theta_M);
  /// requires field.valid.
  void rotation(double cos_m, double sin_m, double* cos_c, double* sin_c, double* dC) const {
    const double wf = field.wf, ws = field.ws, kappa = field.kappa, ww = field.ww;
    const double uf = cos_m, us = -sin_m;
    const double vf = uf - sd * uf - so * us, vs = us - so * uf + sd * us;
    const double vv = vf * vf + vs * vs, vw = vf * wf + vs * ws;
    const double root = std::sqrt(vw * vw - vv * (ww - kappa * kappa));
    const double lambda = (vw + root) / vv;
    const double gf = lambda * vf - wf, gs = lambda * vs - ws;
    const double g2 = gf * gf + gs * gs, g = std::sqrt(g2);
    *cos_c = (gf * cos_m - gs * sin_m) / g;
    *sin_c = (-gf * sin_m - gs * cos_m) / g;
    // d/dq of v, w, kappa for q = (bf, br, sd, so); v and kappa do not
    // depend on the hard iron (the zero terms left out)
    const double dwf[4] = {1 - sd, -so, -bf, -br}, dws[4] = {-so, 1 + sd, br, -bf};
    const double l2 = lambda * lambda, inv_2root = 0.5 / root, inv_g2 = 1.0 / g2;
    auto dC_of = [&](double dvf, double dvs, double dwf_k, double dws_k, double dkappa) {
      const double dvv = 2 * (vf * dvf + vs * dvs);
      const double dvw = dvf * wf + vf * dwf_k + dvs * ws + vs * dws_k;
      const double dww = 2 * (wf * dwf_k + ws * dws_k);
      const double dF = dvv * l2 - 2 * dvw * lambda + dww - 2 * kappa * dkappa;
      const double dlambda = -dF * inv_2root;
      const double dgf = dlambda * vf + lambda * dvf - dwf_k;
      const double dgs = dlambda * vs + lambda * dvs - dws_k;
      return (gs * dgf - gf * dgs) * inv_g2;
    };
    for (int k = 0; k < 2; ++k) {  // b_f, b_r: only w moves
      const double dvw = vf * dwf[k] + vs * dws[k];
      const double dww = 2 * (wf * dwf[k] + ws * dws[k]);
      const double dlambda = (2 * dvw * lambda - dww) * inv_2root;
      const double dgf = dlambda * vf - dwf[k], dgs = dlambda * vs - dws[k];
      dC[k] = (gs * dgf - gf * dgs) * inv_g2;
    }
    dC[2] = dC_of(-uf, us, dwf[2], dws[2], -2 * sd);
    dC[3] = dC_of(-us, -uf, dwf[3], dws[3], -2 * so);
  }
};

struct DeviationCardMisfitCore {
  std::vector<const VirtualCast*> casts;
  double noise_scale = 1;
  double H = 1;  ///< Earth's horizontal field, nT (physical card)
  bool five_term = false;
  std::array<double, 5> scale{{1, 1, 1, 1, 1}};
  /// the contributors' cosines and sines, each distinct reading rotated
  /// once per evaluation (the five-term card's direct sum uses the former)
  std::shared_ptr<const StationHeadings> headings;
  const DistinctReadings* distinct = nullptr;  ///< headings->readings

  /// prepared: the station's headings if already prepared (null: here)
  void init(const std::vector<const VirtualCast*>& c, double H_nT, double noise, bool five,
            const std::array<double, 5>& parameter_scale,
            const std::shared_ptr<const StationHeadings>& prepared = nullptr) {
    casts = c;
    H = H_nT > 0 ? H_nT : 1.0;
    noise_scale = noise;
    five_term = five;
    scale = parameter_scale;
    headings = headingsOf(casts, prepared);
    distinct = &headings->readings;
  }

  template <typename T>
  bool operator()(const T* x, T* r) const {
    return evaluate(x, r);
  }

  /// Ceres' Jets: the physical card's Jacobian analytically
  /// (CardRotationDerivative, rotatedSum); the five-term card by its Jets.
  template <int N>
  bool operator()(const ceres::Jet<double, N>* x, ceres::Jet<double, N>* r) const {
    if (five_term) return evaluate(x, r);
    double p[5];
    for (int i = 0; i < 5; ++i) p[i] = x[i].a * scale[i];
    const double c = p[0] * kDegToRad;
    const double cos_c = std::cos(c), sin_c = std::sin(c);
    const CardRotationDerivative card(p[1] / H, p[2] / H, p[3], p[4]);
    const std::size_t U = distinct->cos_t.size();
    if (U > 0 && !card.field.valid) return false;  // the card cannot give the readings
    // dq/dx: q = (p1/H, p2/H, p3, p4), p = scale x
    const double dq[4] = {scale[1] / H, scale[2] / H, scale[3], scale[4]};
    double* rot_c = misfitScratch(0, U);
    double* rot_s = misfitScratch(1, U);
    double* g = misfitScratch(2, 4 * U);
    for (std::size_t u = 0; u < U; ++u) {
      double* gu = &g[4 * u];
      card.rotation(distinct->cos_t[u], distinct->sin_t[u], &rot_c[u], &rot_s[u], gu);
      for (int k = 0; k < 4; ++k) gu[k] *= dq[k];
    }
    const double dc = scale[0] * kDegToRad;
    for (std::size_t v = 0; v < casts.size(); ++v) {
      const VirtualCast& cast = *casts[v];
      double sr = 0, si = 0, dsr[4] = {0, 0, 0, 0}, dsi[4] = {0, 0, 0, 0};
      rotatedSum<4>(headings->terms[v], rot_c, rot_s, g, &sr, &si, dsr, dsi);
      const double re = cast.drift.real() + cos_c * sr + sin_c * si;
      const double im = cast.drift.imag() + cos_c * si - sin_c * sr;
      const double w = 1.0 / (noise_scale * cast.sadcp_sigma);
      double dre[5], dim[5];
      dre[0] = (-sin_c * sr + cos_c * si) * dc * w;
      dim[0] = (-cos_c * sr - sin_c * si) * dc * w;
      for (int k = 0; k < 4; ++k) {
        dre[k + 1] = (cos_c * dsr[k] + sin_c * dsi[k]) * w;
        dim[k + 1] = (cos_c * dsi[k] - sin_c * dsr[k]) * w;
      }
      setJet<N, 5>((re - cast.sadcp.real()) * w, dre, x, &r[2 * v]);
      setJet<N, 5>((im - cast.sadcp.imag()) * w, dim, x, &r[2 * v + 1]);
    }
    return true;
  }

  /// The residuals in any scalar type (the Jets: automatic derivatives, the
  /// check of the analytic ones).
  template <typename T>
  bool evaluate(const T* x, T* r) const {
    using std::cos;
    using std::sin;
    T p[5];
    for (int i = 0; i < 5; ++i) p[i] = x[i] * scale[i];
    const T c = p[0] * kDegToRad;
    FiveTermBasis<T> basis;
    const bool moments =
        five_term && basis.build(c, p[1] * kDegToRad, p[2] * kDegToRad, p[3] * kDegToRad,
                                 p[4] * kDegToRad);
    const T cos_c = cos(c), sin_c = sin(c);
    // the physical card: its field terms once, each distinct reading's
    // rotation once
    const DeviationCardField<T> field(p[1] / H, p[2] / H, p[3], p[4]);
    std::vector<T> rot_c, rot_s;
    if (!five_term) {
      const std::size_t U = distinct->cos_t.size();
      if (U > 0 && !field.valid) return false;  // the card cannot give the readings
      rot_c.resize(U);
      rot_s.resize(U);
      for (std::size_t u = 0; u < U; ++u)
        field.rotation(distinct->cos_t[u], distinct->sin_t[u], &rot_c[u], &rot_s[u]);
    }
    for (std::size_t v = 0; v < casts.size(); ++v) {
      const VirtualCast& cast = *casts[v];
      T re, im;
      if (moments) {
        basis.apply(cast.moments.data(), kMomentOrder, cast.drift, &re, &im);
      } else {
        // sum_j w_j exp(-i C_card,j), then exp(-ic) and the drift
        // (the physical card: per distinct reading of the cast, ReadingTerm)
        const HeadingTable& t = headings->tables[v];
        T sr = T(0.0), si = T(0.0);
        auto add = [&](const Complex& w, const T& cj, const T& sj) {
          sr = sr + w.real() * cj + w.imag() * sj;
          si = si + w.imag() * cj - w.real() * sj;
        };
        if (five_term) {
          for (std::size_t j = 0; j < cast.weight.size(); ++j) {
            const double c1 = t.cos_t[j], s1 = t.sin_t[j];
            const double c2 = c1 * c1 - s1 * s1, s2 = 2 * s1 * c1;
            const T e = (p[1] * c1 + p[2] * s1 + p[3] * c2 + p[4] * s2) * kDegToRad;
            add(cast.weight[j], cos(e), sin(e));
          }
        } else {
          for (const ReadingTerm& e : headings->terms[v]) add(e.w, rot_c[e.u], rot_s[e.u]);
        }
        re = cast.drift.real() + cos_c * sr + sin_c * si;
        im = cast.drift.imag() + cos_c * si - sin_c * sr;
      }
      const double w = 1.0 / (noise_scale * cast.sadcp_sigma);
      r[2 * v] = (re - cast.sadcp.real()) * w;
      r[2 * v + 1] = (im - cast.sadcp.imag()) * w;
    }
    return true;
  }
};

}  // namespace compasscal
