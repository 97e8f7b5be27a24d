// Internal to solvers/joint: the exact hard-iron rotation of a virtual cast,
// shared by the per-segment and the per-station (random-walk) physical fits.
#pragma once

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <ceres/jet.h>

#include "compasscal/reduce/virtual_cast.h"
#include "compasscal/solvers/station_headings.h"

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

/// One distinct reading u of a cast with the summed weight W of the cast's
/// contributors at that reading: a heading model turns them alike, so
/// sum_j w_j exp(-i C(theta_j)) = sum_u W_u exp(-i C(theta_u)).
struct ReadingTerm {
  std::uint32_t u;
  Complex w;
};

/// One station's headings prepared for the physical misfits
/// (station_headings.h): per cast its contributors' cosines and sines, the
/// station's distinct readings, and per cast its terms (ReadingTerm, in the
/// order of their first contributor; PD0 headings are quantised to 0.01
/// deg, so a cast holds fewer distinct readings than contributors).
struct StationHeadings {
  std::vector<const VirtualCast*> casts;  ///< the casts prepared
  std::vector<HeadingTable> tables;
  DistinctReadings readings;
  std::vector<std::vector<ReadingTerm>> terms;  ///< per cast
  explicit StationHeadings(const std::vector<const VirtualCast*>& c) : casts(c) {
    tables.reserve(c.size());
    for (const auto* v : c) tables.emplace_back(*v);
    readings.build(casts, tables);
    std::vector<std::int64_t> slot(readings.cos_t.size(), -1);
    terms.resize(casts.size());
    for (std::size_t v = 0; v < casts.size(); ++v) {
      std::vector<ReadingTerm>& t = terms[v];
      for (std::size_t j = 0; j < casts[v]->weight.size(); ++j) {
        const std::uint32_t u = readings.index[v][j];
        if (slot[u] < 0) {
          slot[u] = static_cast<std::int64_t>(t.size());
          t.push_back({u, Complex(0, 0)});
        }
        t[slot[u]].w += casts[v]->weight[j];
      }
      for (const ReadingTerm& e : t) slot[e.u] = -1;
    }
  }
};

/// The given preparation where it is of these casts, else a new one.
inline std::shared_ptr<const StationHeadings> headingsOf(
    const std::vector<const VirtualCast*>& casts,
    const std::shared_ptr<const StationHeadings>& given) {
  if (given && given->casts == casts) return given;
  return std::make_shared<const StationHeadings>(casts);
}

/// |sin C| from which a fitted field sits at the edge of the hard-iron
/// model's domain: a heading error within 5.7 deg of +-90 deg, where
/// dC/db = 1 / (H cos C) is ten times its value at C = 0 and unbounded
/// beyond.  A fit that ends there has its local (Gaussian) covariance
/// pinned by that one reading, not by the data (docs/design.md §4).
constexpr double kFieldDomainEdge = 0.995;

/// The largest |sin C| = |b_r cos t + b_f sin t| / H over a station's
/// distinct readings t of a field (b_f, b_r) in nT at H (nT, > 0): 1 at the
/// edge of the domain, where the compass would stop covering 360 deg.
inline double fieldEdgeRatio(const DistinctReadings& r, double bf_nT, double br_nT,
                             double H_nT) {
  double most = 0;
  for (std::size_t u = 0; u < r.cos_t.size(); ++u)
    most = std::max(most, std::fabs(br_nT * r.cos_t[u] + bf_nT * r.sin_t[u]) / H_nT);
  return most;
}

/// A segment's stations against the edge of the domain: how many a field
/// reaches it at (kFieldDomainEdge), of how many, and the largest |sin C|.
struct FieldEdgeCount {
  int at_edge = 0, stations = 0;
  double most = 0;
  /// One station: its distinct readings, its field (nT) and H (nT, > 0).
  void add(const DistinctReadings& r, double bf_nT, double br_nT, double H_nT) {
    const double e = fieldEdgeRatio(r, bf_nT, br_nT, H_nT);
    ++stations;
    most = std::max(most, e);
    at_edge += e >= kFieldDomainEdge;
  }
  /// Why a field at the edge has no ellipse.
  std::string note() const {
    char ratio[32];
    std::snprintf(ratio, sizeof ratio, "%.5f", most);
    return "not identifiable: the field reached the edge of the model's domain at " +
           std::to_string(at_edge) + " of the segment's " + std::to_string(stations) +
           " stations (|sin C| " + ratio +
           " at a reading, a heading error of 90 deg, as far as a spurious field can turn the "
           "compass), where its Gaussian ellipse does not hold";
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

/// The sum over a cast's terms S = sum_u W_u exp(-i C_u) added to
/// (*sr, *si), with its derivatives by K parameters x added to dsr[k], dsi[k]:
/// from each distinct reading's cos C_u, sin C_u and dC_u/dx_k (g[u K + k]),
/// d exp(-iC)/dx = -i exp(-iC) dC/dx.  The value is summed in the order of
/// the functors' evaluate (sr + W_r cos C + W_i sin C), so it is bit for
/// bit theirs.  The analytic Jacobians of the physical misfits.
template <int K>
void rotatedSum(const std::vector<ReadingTerm>& terms, const double* cos_c, const double* sin_c,
                const double* g, double* sr, double* si, double* dsr, double* dsi) {
  double re = *sr, im = *si;
  double dre[K] = {}, dim[K] = {};
  for (const ReadingTerm& t : terms) {
    const std::uint32_t u = t.u;
    const double cj = cos_c[u], sj = sin_c[u];
    const double wr = t.w.real(), wi = t.w.imag();
    re = re + wr * cj + wi * sj;
    im = im + wi * cj - wr * sj;
    const double tr = wr * cj + wi * sj, ti = wi * cj - wr * sj;
    const double* gu = g + static_cast<std::size_t>(u) * K;
    for (int k = 0; k < K; ++k) {
      dre[k] += gu[k] * ti;
      dim[k] -= gu[k] * tr;
    }
  }
  *sr = re;
  *si = im;
  for (int k = 0; k < K; ++k) {
    dsr[k] += dre[k];
    dsi[k] += dim[k];
  }
}

/// Per-thread scratch of the analytic misfits (no allocation per
/// evaluation): n doubles, the k-th of a few buffers of this thread.
inline double* misfitScratch(int k, std::size_t n) {
  thread_local std::vector<double> buffer[3];
  if (buffer[k].size() < n) buffer[k].resize(n);
  return buffer[k].data();
}

/// A residual Jet from its value and its derivatives by the K parameters:
/// r.v = sum_k dr/dx_k x_k.v (the chain rule for any seeding of x).
template <int N, int K>
void setJet(double value, const double* d, const ceres::Jet<double, N>* x,
            ceres::Jet<double, N>* r) {
  r->a = value;
  r->v.setZero();
  for (int k = 0; k < K; ++k) r->v += d[k] * x[k].v;
}

/// The misfit of one station's virtual casts under a hard-iron field
/// x = (b_f, b_r) in nT: r_v = (V_v - S_v) / (noise * sigma_v), (u, v) per
/// cast.  The Ceres functor of both physical fits.
struct HardIronMisfitCore {
  std::vector<const VirtualCast*> casts;
  double noise_scale = 1;
  double H = 1;  ///< Earth's horizontal field, nT
  std::shared_ptr<const StationHeadings> headings;
  const DistinctReadings* distinct = nullptr;  ///< headings->readings
  /// prepared: the station's headings if already prepared (null: here)
  void init(const std::vector<const VirtualCast*>& c, double H_nT, double noise,
            const std::shared_ptr<const StationHeadings>& prepared = nullptr) {
    casts = c;
    H = H_nT;
    noise_scale = noise;
    headings = headingsOf(casts, prepared);
    distinct = &headings->readings;
  }
  template <typename T>
  bool operator()(const T* x, T* r) const {
    return evaluate(x, r);
  }
  /// Ceres' Jets: the Jacobian analytically (rotatedSum), the same residuals.
  template <int N>
  bool operator()(const ceres::Jet<double, N>* x, ceres::Jet<double, N>* r) const {
    const double bf = x[0].a / H, br = x[1].a / H;
    const std::size_t U = distinct->cos_t.size();
    // per distinct reading: sin C, cos C and dC/dx = (sin t, cos t) / (H cos C)
    double* sin_c = misfitScratch(0, U);
    double* cos_c = misfitScratch(1, U);
    double* g = misfitScratch(2, 2 * U);
    for (std::size_t u = 0; u < U; ++u) {
      sin_c[u] = br * distinct->cos_t[u] + bf * distinct->sin_t[u];
      const double one_minus = 1.0 - sin_c[u] * sin_c[u];
      if (!(one_minus > 0.0)) return false;  // the compass would not cover 360 deg
      cos_c[u] = std::sqrt(one_minus);
      g[2 * u] = distinct->sin_t[u] / (H * cos_c[u]);
      g[2 * u + 1] = distinct->cos_t[u] / (H * cos_c[u]);
    }
    for (std::size_t v = 0; v < casts.size(); ++v) {
      const VirtualCast& c = *casts[v];
      double re = c.drift.real(), im = c.drift.imag();
      double dre[2] = {0, 0}, dim[2] = {0, 0};
      rotatedSum<2>(headings->terms[v], cos_c, sin_c, g, &re, &im, dre, dim);
      const double w = 1.0 / (noise_scale * c.sadcp_sigma);
      const double dr[2] = {dre[0] * w, dre[1] * w}, di[2] = {dim[0] * w, dim[1] * w};
      setJet<N, 2>((re - c.sadcp.real()) * w, dr, x, &r[2 * v]);
      setJet<N, 2>((im - c.sadcp.imag()) * w, di, x, &r[2 * v + 1]);
    }
    return true;
  }
  /// The residuals in any scalar type (the Jets: automatic derivatives, the
  /// check of the analytic ones).
  template <typename T>
  bool evaluate(const T* x, T* r) const {
    using std::sqrt;
    const T bf = x[0] / H, br = x[1] / H;
    // sin C and cos C of each distinct reading, as hardIronCast computes them
    const std::size_t U = distinct->cos_t.size();
    std::vector<T> sin_c(U), cos_c(U);
    for (std::size_t u = 0; u < U; ++u) {
      sin_c[u] = br * distinct->cos_t[u] + bf * distinct->sin_t[u];
      const T one_minus = T(1.0) - sin_c[u] * sin_c[u];
      if (!(one_minus > T(0.0))) return false;  // the compass would not cover 360 deg
      cos_c[u] = sqrt(one_minus);
    }
    for (std::size_t v = 0; v < casts.size(); ++v) {
      const VirtualCast& c = *casts[v];
      T re = T(c.drift.real()), im = T(c.drift.imag());
      for (const ReadingTerm& t : headings->terms[v]) {
        const T& s = sin_c[t.u];
        const T& cc = cos_c[t.u];
        const Complex& wj = t.w;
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
