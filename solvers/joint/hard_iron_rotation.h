// Internal to solvers/joint: the exact hard-iron rotation of a virtual cast,
// shared by the per-segment and the per-station (random-walk) physical fits.
#pragma once

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <cstring>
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

/// The distinct readings of a station's virtual casts: the casts share
/// ensembles (the mean cast holds the down and up casts' ones), and a
/// heading model's rotation depends on the reading alone, so the functors
/// below evaluate it once per distinct reading.  cos_t/sin_t: the distinct
/// readings; index[v][j]: cast v's contributor j among them.
struct DistinctReadings {
  std::vector<double> cos_t, sin_t;
  std::vector<std::vector<std::uint32_t>> index;

  void build(const std::vector<const VirtualCast*>& casts,
             const std::vector<HeadingTable>& tables) {
    // every contributor's heading with its place, sorted by heading: equal
    // headings side by side (cheaper than a hash map of doubles)
    struct Place {
      double heading;
      std::uint32_t cast, j;
    };
    std::vector<Place> all;
    index.assign(casts.size(), {});
    for (std::size_t v = 0; v < casts.size(); ++v) {
      const std::size_t n = casts[v]->weight.size();
      index[v].resize(n);
      for (std::size_t j = 0; j < n; ++j)
        all.push_back({casts[v]->heading_deg[j], static_cast<std::uint32_t>(v),
                       static_cast<std::uint32_t>(j)});
    }
    cos_t.clear();
    sin_t.clear();
    // a NaN heading (none is expected) is a reading of its own, kept out of the sort
    const auto nan_begin = std::partition(all.begin(), all.end(),
                                          [](const Place& p) { return p.heading == p.heading; });
    for (auto it = nan_begin; it != all.end(); ++it) {
      cos_t.push_back(tables[it->cast].cos_t[it->j]);
      sin_t.push_back(tables[it->cast].sin_t[it->j]);
      index[it->cast][it->j] = static_cast<std::uint32_t>(cos_t.size() - 1);
    }
    all.erase(nan_begin, all.end());
    std::sort(all.begin(), all.end(),
              [](const Place& a, const Place& b) { return a.heading < b.heading; });
    for (std::size_t k = 0; k < all.size(); ++k) {
      const Place& p = all[k];
      // bit for bit equal (0 and -0 compare equal but their sines differ in sign)
      if (k == 0 || std::memcmp(&all[k - 1].heading, &p.heading, sizeof(double)) != 0) {
        cos_t.push_back(tables[p.cast].cos_t[p.j]);
        sin_t.push_back(tables[p.cast].sin_t[p.j]);
      }
      index[p.cast][p.j] = static_cast<std::uint32_t>(cos_t.size() - 1);
    }
  }
};

/// V = D + sum_j c_j exp(-i C_j) with sin C_j = s_j = (b_r cos t_j + b_f sin t_j)
/// and cos C_j = sqrt(1 - s_j^2); bf, br in units of H (b / H), (bf0, br0)
/// for the primary head's contributors and (bf1, br1) for the second head's
/// (the last c.second_count; docs/design.md §14).  Returns false when
/// |s_j| >= 1 (the compass would not cover 360 deg there).
template <typename T>
bool hardIronCastHeads(const VirtualCast& c, const HeadingTable& t, const T& bf0, const T& br0,
                       const T& bf1, const T& br1, T* re, T* im) {
  using std::sqrt;
  const std::size_t n = c.weight.size();
  const std::size_t first_second = n - std::min(c.second_count, n);
  T sr = T(c.drift.real()), si = T(c.drift.imag());
  for (std::size_t j = 0; j < n; ++j) {
    const bool second = j >= first_second;
    const T s = (second ? br1 : br0) * t.cos_t[j] + (second ? bf1 : bf0) * t.sin_t[j];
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

/// The same with one field for every contributor.
template <typename T>
bool hardIronCast(const VirtualCast& c, const HeadingTable& t, const T& bf, const T& br, T* re,
                  T* im) {
  return hardIronCastHeads(c, t, bf, br, bf, br, re, im);
}

/// The misfit of one station's virtual casts under a hard-iron field
/// x = (b_f, b_r) in nT: r_v = (V_v - S_v) / (noise * sigma_v), (u, v) per
/// cast.  The Ceres functor of both physical fits.
struct HardIronMisfitCore {
  std::vector<const VirtualCast*> casts;
  double noise_scale = 1;
  double H = 1;  ///< Earth's horizontal field, nT
  std::vector<HeadingTable> tables;
  DistinctReadings readings;
  void init(const std::vector<const VirtualCast*>& c, double H_nT, double noise) {
    casts = c;
    H = H_nT;
    noise_scale = noise;
    tables.clear();
    for (const auto* v : casts) tables.emplace_back(*v);
    readings.build(casts, tables);
  }
  template <typename T>
  bool operator()(const T* x, T* r) const {
    using std::sqrt;
    const T bf = x[0] / H, br = x[1] / H;
    // sin C and cos C of each distinct reading, as hardIronCast computes them
    const std::size_t U = readings.cos_t.size();
    std::vector<T> sin_c(U), cos_c(U);
    for (std::size_t u = 0; u < U; ++u) {
      sin_c[u] = br * readings.cos_t[u] + bf * readings.sin_t[u];
      const T one_minus = T(1.0) - sin_c[u] * sin_c[u];
      if (!(one_minus > T(0.0))) return false;  // the compass would not cover 360 deg
      cos_c[u] = sqrt(one_minus);
    }
    for (std::size_t v = 0; v < casts.size(); ++v) {
      const VirtualCast& c = *casts[v];
      const std::vector<std::uint32_t>& index = readings.index[v];
      T re = T(c.drift.real()), im = T(c.drift.imag());
      for (std::size_t j = 0; j < c.weight.size(); ++j) {
        const T& s = sin_c[index[j]];
        const T& cc = cos_c[index[j]];
        const Complex& wj = c.weight[j];
        re = re + wj.real() * cc + wj.imag() * s;
        im = im + wj.imag() * cc - wj.real() * s;
      }
      const double w = 1.0 / (noise_scale * c.sadcp_sigma);
      r[2 * v] = (re - c.sadcp.real()) * w;
      r[2 * v + 1] = (im - c.sadcp.imag()) * w;
    }
    return true;
  }
};

/// g(k^2) = c_1(k) / k, the first-harmonic amplitude of the exact hard-iron
/// error asin(k sin x) over its small-field value k (k = |b|/H < 1):
///   g = sum_n [(2n)! / (4^n (n!)^2 (2n+1))] [C(2n+1, n) / 4^n] k^(2n)
///     = 1 + k^2/8 + ...
/// (the Taylor series of asin times the first harmonic of sin^(2n+1)), by
/// Horner's rule in k^2; 80 terms: to 1e-6 relative up to k = 0.95.
template <typename T>
T firstHarmonicGain(const T& k2) {
  constexpr int kTerms = 80;
  static const std::vector<double> coef = [] {
    std::vector<double> c(kTerms);
    double asin_c = 1.0, sin_c = 1.0;  // n = 0
    for (int n = 0; n < kTerms; ++n) {
      if (n > 0) {
        // (2n)!/(4^n (n!)^2) and C(2n+1, n)/4^n, each from its predecessor
        asin_c *= (2.0 * n - 1) / (2.0 * n);
        sin_c *= (2.0 * n + 1) * (2.0 * n) / (4.0 * n * (n + 1));
      }
      c[n] = asin_c / (2.0 * n + 1) * sin_c;
    }
    return c;
  }();
  T g = T(coef[kTerms - 1]);
  for (int n = kTerms - 2; n >= 0; --n) g = g * k2 + coef[n];
  return g;
}

/// The first harmonic (a, b) in degrees of the hard-iron error of a field
/// (b_f, b_r) nT against H nT: a = g b_r/H, b = g b_f/H (radians), g as
/// above; how the hard-iron fit uses evidence about (a, b), such as the
/// heading-oscillation evidence.
template <typename T>
void hardIronFirstHarmonic(const T& bf_nT, const T& br_nT, double H_nT, T* a_deg, T* b_deg) {
  const T bf = bf_nT / H_nT, br = br_nT / H_nT;
  const T g = firstHarmonicGain(bf * bf + br * br) * kRadToDeg;
  *a_deg = g * br;
  *b_deg = g * bf;
}

}  // namespace compasscal
