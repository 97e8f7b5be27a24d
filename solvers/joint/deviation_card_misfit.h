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

struct DeviationCardMisfitCore {
  std::vector<const VirtualCast*> casts;
  double noise_scale = 1;
  double H = 1;  ///< Earth's horizontal field, nT (physical card)
  bool five_term = false;
  std::array<double, 5> scale{{1, 1, 1, 1, 1}};
  std::vector<HeadingTable> tables;
  DistinctReadings readings;  ///< each rotated once per evaluation

  void init(const std::vector<const VirtualCast*>& c, double H_nT, double noise, bool five,
            const std::array<double, 5>& parameter_scale) {
    casts = c;
    H = H_nT > 0 ? H_nT : 1.0;
    noise_scale = noise;
    five_term = five;
    scale = parameter_scale;
    tables.clear();
    for (const auto* v : casts) tables.emplace_back(*v);
    readings.build(casts, tables);
  }

  template <typename T>
  bool operator()(const T* x, T* r) const {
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
      const std::size_t U = readings.cos_t.size();
      if (U > 0 && !field.valid) return false;  // the card cannot give the readings
      rot_c.resize(U);
      rot_s.resize(U);
      for (std::size_t u = 0; u < U; ++u)
        field.rotation(readings.cos_t[u], readings.sin_t[u], &rot_c[u], &rot_s[u]);
    }
    for (std::size_t v = 0; v < casts.size(); ++v) {
      const VirtualCast& cast = *casts[v];
      T re, im;
      if (moments) {
        basis.apply(cast.moments.data(), kMomentOrder, cast.drift, &re, &im);
      } else {
        // sum_j w_j exp(-i C_card,j), then exp(-ic) and the drift
        const HeadingTable& t = tables[v];
        T sr = T(0.0), si = T(0.0);
        for (std::size_t j = 0; j < cast.weight.size(); ++j) {
          T cj, sj;
          if (five_term) {
            const double c1 = t.cos_t[j], s1 = t.sin_t[j];
            const double c2 = c1 * c1 - s1 * s1, s2 = 2 * s1 * c1;
            const T e = (p[1] * c1 + p[2] * s1 + p[3] * c2 + p[4] * s2) * kDegToRad;
            cj = cos(e);
            sj = sin(e);
          } else {
            cj = rot_c[readings.index[v][j]];
            sj = rot_s[readings.index[v][j]];
          }
          const Complex& w = cast.weight[j];
          sr = sr + w.real() * cj + w.imag() * sj;
          si = si + w.imag() * cj - w.real() * sj;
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
