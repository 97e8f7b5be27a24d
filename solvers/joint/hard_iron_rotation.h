// Internal to solvers/joint: the exact hard-iron rotation of a virtual cast,
// shared by the per-segment and the per-station (random-walk) physical fits.
#pragma once

#include <cmath>
#include <vector>

#include "compasscal/reduce/virtual_cast.h"

namespace compasscal {

/// cos and sin of every contributing ensemble's measured heading.
struct HeadingTable {
  std::vector<double> cos_t, sin_t;
  explicit HeadingTable(const VirtualCast& c) {
    for (double h : c.heading_deg) {
      cos_t.push_back(std::cos(h * kDegToRad));
      sin_t.push_back(std::sin(h * kDegToRad));
    }
  }
};

/// V = D + sum_j c_j exp(-i C_j) with sin C_j = s_j = (b_r cos t_j + b_f sin t_j)
/// and cos C_j = sqrt(1 - s_j^2); bf, br in units of H (b / H).  Returns false
/// when |s_j| >= 1 (the compass would not cover 360 deg there).
template <typename T>
bool hardIronCast(const VirtualCast& c, const HeadingTable& t, const T& bf, const T& br, T* re,
                  T* im) {
  using std::sqrt;
  T sr = T(c.drift.real()), si = T(c.drift.imag());
  for (std::size_t j = 0; j < c.weight.size(); ++j) {
    const T s = br * t.cos_t[j] + bf * t.sin_t[j];
    const T one_minus = T(1.0) - s * s;
    if (!(one_minus > T(0.0))) return false;
    const T cc = sqrt(one_minus);
    const Complex& w = c.weight[j];
    sr = sr + w.real() * cc + w.imag() * s;
    si = si + w.imag() * cc - w.real() * s;
  }
  *re = sr;
  *im = si;
  return true;
}

/// The misfit of one station's virtual casts under a hard-iron field
/// x = (b_f, b_r) in nT: r_v = (V_v - S_v) / (noise * sigma_v), (u, v) per
/// cast.  The Ceres functor of both physical fits.
struct HardIronMisfitCore {
  std::vector<const VirtualCast*> casts;
  double noise_scale = 1;
  double H = 1;  ///< Earth's horizontal field, nT
  std::vector<HeadingTable> tables;
  void init(const std::vector<const VirtualCast*>& c, double H_nT, double noise) {
    casts = c;
    H = H_nT;
    noise_scale = noise;
    tables.clear();
    for (const auto* v : casts) tables.emplace_back(*v);
  }
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const T bf = x[0] / H, br = x[1] / H;
    for (std::size_t v = 0; v < casts.size(); ++v) {
      const VirtualCast& c = *casts[v];
      T re, im;
      if (!hardIronCast(c, tables[v], bf, br, &re, &im)) return false;
      const double w = 1.0 / (noise_scale * c.sadcp_sigma);
      r[2 * v] = (re - c.sadcp.real()) * w;
      r[2 * v + 1] = (im - c.sadcp.imag()) * w;
    }
    return true;
  }
};

}  // namespace compasscal
