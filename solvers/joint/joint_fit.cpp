// The only translation unit of the joint fit that includes Ceres.
#include "compasscal/solvers/joint_fit.h"

#include "compasscal/solvers/hard_iron_walk.h"
#include "compasscal/core/student_t.h"

#include "ceres_loss.h"
#include "fit_diagnostics.h"
#include "deviation_card_misfit.h"
#include "hard_iron_rotation.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <map>
#include <stdexcept>
#include <utility>

namespace compasscal {

namespace {

// ---- cost functions: small templated functors ---------------------------

/// What the data functors share: the station's casts (the caller's list,
/// which outlives the fit) and the noise scale.
struct CastsMisfit {
  const VirtualCast* const* casts = nullptr;
  std::size_t n_casts = 0;
  double noise_scale = 1;
  void setup(const JointStation& s, double noise) {
    casts = s.casts.data();
    n_casts = s.casts.size();
    noise_scale = noise;
  }
};

/// f_m(s) = J_m(sqrt s)/sqrt(s)^m by its power series (as SinusoidBasis).
double besselRatio(int m, double s, int terms) {
  double inv_fact_m = 1.0;  // 1 / (2^m m!)
  for (int i = 1; i <= m; ++i) inv_fact_m /= 2.0 * i;
  double term = inv_fact_m, sum = term;
  for (int k = 0; k < terms; ++k) {
    term *= (-s / 4.0) / double((k + 1) * (m + k + 1));
    sum += term;
  }
  return sum;
}

/// A model's first harmonic (a, b), deg, from its parameters: the sinusoid's
/// own, and the exact hard-iron one of a field in nT (hard_iron_rotation.h).
struct FirstHarmonicOfSinusoid {
  template <typename T>
  bool operator()(const T* x, T* a, T* b) const {
    *a = x[0];
    *b = x[1];
    return true;
  }
};

/// The first harmonic (a, b), deg, of a deviation card in its walk's fitted
/// units x (p_i = scale_i x_i, deviation_card_misfit.h): the five-term
/// card's own (a, b); the physical card's by quadrature of its exact
/// rotation (deviationCardFirstHarmonic).  False where the card cannot give
/// every reading.
struct FirstHarmonicOfCard {
  bool five_term = false;
  double H_nT = 1;
  std::array<double, 5> scale{{1, 1, 1, 1, 1}};
  template <typename T>
  bool operator()(const T* x, T* a, T* b) const {
    if (five_term) {
      *a = x[1] * scale[1];
      *b = x[2] * scale[2];
      return true;
    }
    return deviationCardFirstHarmonic(T(x[1] * scale[1] / H_nT), T(x[2] * scale[2] / H_nT),
                                      T(x[3] * scale[3]), T(x[4] * scale[4]), a, b);
  }
};

struct FirstHarmonicOfField {
  double H_nT = 1;
  template <typename T>
  bool operator()(const T* x, T* a, T* b) const {
    hardIronFirstHarmonic(x[0], x[1], H_nT, a, b);
    return true;
  }
};

/// Station misfit: for each virtual cast v,
///   r_v = (V_v(a, b) - S_v) / (s * sigma_v)      (2 residuals: u, v)
/// with V_v from the Fourier moments (no per-ensemble loop).  Parameters in
/// degrees.
struct StationMisfit : CastsMisfit {
  static FirstHarmonicOfSinusoid firstHarmonic(const JointStation&) { return {}; }
  /// Residuals: the same evaluation as the grid's, one basis for all casts.
  bool operator()(const double* x, double* r) const {
    const double a = x[0] * kDegToRad, b = x[1] * kDegToRad;
    int order, terms;
    sinusoidSeriesLength(a * a + b * b, &order, &terms);
    SinusoidBasis<double> basis;  // shared by the station's virtual casts
    basis.build(a, b, order, terms);
    for (std::size_t v = 0; v < n_casts; ++v) {
      const VirtualCast& c = *casts[v];
      double re, im;
      basis.apply(c.moments.data(), kMomentOrder, c.drift, &re, &im);
      const double w = 1.0 / (noise_scale * c.sadcp_sigma);
      r[2 * v] = (re - c.sadcp.real()) * w;
      r[2 * v + 1] = (im - c.sadcp.imag()) * w;
    }
    return true;
  }

  /// Residuals and their derivatives (what Ceres' autodiff asks for): the
  /// same sums as above with the derivatives written out, in plain
  /// arithmetic on (re, im) pairs.  With g_m = f_m(s) z^m (z = a + ib, s = |z|^2) the model is
  ///   V = D + sum_m (-i)^m [conj(g_m) M_m + g_m M_-m]
  /// and, from d f_m/ds = -f_{m+1}/2 (d[x^-m J_m(x)]/dx = -x^-m J_{m+1}),
  ///   dg_m/da = -a f_{m+1} z^m + m f_m z^(m-1),
  ///   dg_m/db = -b f_{m+1} z^m + i m f_m z^(m-1).
  template <int N>
  bool operator()(const ceres::Jet<double, N>* x, ceres::Jet<double, N>* r) const {
    const double a = x[0].a * kDegToRad, b = x[1].a * kDegToRad;
    int order, terms;
    sinusoidSeriesLength(a * a + b * b, &order, &terms);
    // f_m for m = 0..order+1: the two highest by their series, the rest by
    // the downward recurrence J_{m-1} + J_{m+1} = (2m/x) J_m, i.e.
    // f_{m-1} = 2m f_m - s f_{m+1} (stable downwards; equal to the series to
    // 3e-14 relative up to 170 deg); z^m by multiplication
    const double s = a * a + b * b;
    double fm[kMomentOrder + 2], zr_[kMomentOrder + 1], zi_[kMomentOrder + 1];
    fm[order + 1] = besselRatio(order + 1, s, terms);
    fm[order] = besselRatio(order, s, terms);
    for (int m = order; m >= 1; --m) fm[m - 1] = 2.0 * m * fm[m] - s * fm[m + 1];
    zr_[0] = 1.0;
    zi_[0] = 0.0;
    for (int m = 1; m <= order; ++m) {
      zr_[m] = zr_[m - 1] * a - zi_[m - 1] * b;
      zi_[m] = zr_[m - 1] * b + zi_[m - 1] * a;
    }
    // g, dg/da, dg/db per order as (re, im) pairs (plain arithmetic: no
    // complex-multiply library calls in the inner loop)
    double g[kMomentOrder + 1][6];
    for (int m = 0; m <= order; ++m) {
      const double f = fm[m];
      const double f_next = fm[m + 1];
      const double zr = zr_[m], zi = zi_[m];
      const double pr = m > 0 ? m * f * zr_[m - 1] : 0.0;  // m f z^(m-1)
      const double pi = m > 0 ? m * f * zi_[m - 1] : 0.0;
      g[m][0] = f * zr;
      g[m][1] = f * zi;
      g[m][2] = -a * f_next * zr + pr;
      g[m][3] = -a * f_next * zi + pi;
      g[m][4] = -b * f_next * zr - pi;  // i (pr + i pi) = -pi + i pr
      g[m][5] = -b * f_next * zi + pr;
    }
    // d(a, b)/dx: radians per degree times the parameters' own derivatives
    const Eigen::Matrix<double, N, 1> da = x[0].v * kDegToRad, db = x[1].v * kDegToRad;
    for (std::size_t v = 0; v < n_casts; ++v) {
      const VirtualCast& c = *casts[v];
      const Complex* M = c.moments.data() + kMomentOrder;  // M[n], n = -N..N
      double out[6] = {c.drift.real(), c.drift.imag(), 0, 0, 0, 0};
      for (int m = 0; m <= order; ++m) {
        const double Pr = M[m].real(), Pi = M[m].imag();
        const double Qr = m > 0 ? M[-m].real() : 0.0, Qi = m > 0 ? M[-m].imag() : 0.0;
        // conj(g) P + g Q = gr (Pr + Qr) + gi (Pi - Qi) + i [gr (Pi + Qi) + gi (Qr - Pr)]
        const double sr = Pr + Qr, di = Pi - Qi, si = Pi + Qi, dr = Qr - Pr;
        for (int k = 0; k < 3; ++k) {
          const double gr = g[m][2 * k], gi = g[m][2 * k + 1];
          const double re = gr * sr + gi * di, im = gr * si + gi * dr;
          switch (m % 4) {  // times (-i)^m
            case 0: out[2 * k] += re; out[2 * k + 1] += im; break;
            case 1: out[2 * k] += im; out[2 * k + 1] -= re; break;
            case 2: out[2 * k] -= re; out[2 * k + 1] -= im; break;
            default: out[2 * k] -= im; out[2 * k + 1] += re; break;
          }
        }
      }
      const Complex val(out[0], out[1]), dva(out[2], out[3]), dvb(out[4], out[5]);
      const double w = 1.0 / (noise_scale * c.sadcp_sigma);
      r[2 * v].a = (val.real() - c.sadcp.real()) * w;
      r[2 * v].v = (dva.real() * da + dvb.real() * db) * w;
      r[2 * v + 1].a = (val.imag() - c.sadcp.imag()) * w;
      r[2 * v + 1].v = (dva.imag() * da + dvb.imag() * db) * w;
    }
    return true;
  }
};

/// Constant-offset misfit: r_v = (D + exp(-ic) M_0 - S_v) / (s sigma_v).
struct ConstantMisfit : CastsMisfit {
  static FirstHarmonicOfSinusoid firstHarmonic(const JointStation&) { return {}; }  // unused (N = 1)
  template <typename T>
  bool operator()(const T* x, T* r) const {
    using std::cos;
    using std::sin;
    const T c = x[0] * kDegToRad;
    for (std::size_t v = 0; v < n_casts; ++v) {
      const VirtualCast& k = *casts[v];
      const Complex M = k.totalWeight();
      // exp(-ic) M = (cos c - i sin c)(Mr + i Mi)
      const T re = cos(c) * M.real() + sin(c) * M.imag() + k.drift.real();
      const T im = cos(c) * M.imag() - sin(c) * M.real() + k.drift.imag();
      const double w = 1.0 / (noise_scale * k.sadcp_sigma);
      r[v * 2] = (re - k.sadcp.real()) * w;
      r[v * 2 + 1] = (im - k.sadcp.imag()) * w;
    }
    return true;
  }
};

/// The robust loss of a station's heading-oscillation evidence, in its own
/// sigmas (docs/design.md §4, "Joint fit"); it is robust because a station whose flow
/// turned with the package (kiting while turning) gives confident but wrong
/// evidence.  Beside the station's SADCP comparison: Huber at 3, a bounded
/// pull that keeps the evidence in play where the two disagree.  A Cauchy
/// loss there (until 2026-12-15) all but dropped the evidence of spinning
/// stations whose SADCP comparison in weak flow was 30-40 degrees off
/// (kn9710 at 18 stations, seed 1032), so the SADCP's noise decided
/// (benchmarks/RESULTS.md, "Coverage study").  Where it is the station's
/// only data (no SADCP, §14): Cauchy at 2, which rejects a confidently
/// wrong station where nothing else speaks.
inline ceres::LossFunction* oscillationLoss(bool beside_sadcp) {
  if (beside_sadcp) return new ceres::HuberLoss(3.0);
  return new ceres::CauchyLoss(2.0);
}

/// The heading-oscillation evidence about the first harmonic (a, b) in
/// degrees: r = L^T ((a, b)(x) - x_osc), L L^T its information matrix
/// (Cholesky), with (a, b)(x) the model's first harmonic: x itself for the
/// sinusoid (FirstHarmonicOfSinusoid), the exact hard-iron one for a field
/// in nT (FirstHarmonicOfField).  A model with other parameters (the full
/// deviation card) supplies its own map.
template <typename FirstHarmonic>
struct OscillationEvidence {
  double xa, xb, l11, l21, l22;
  FirstHarmonic map;
  double inv_noise = 1;  ///< 1 / the fitted noise scale, where it is the fit's noise (no SADCP)
  template <typename T>
  bool operator()(const T* x, T* r) const {
    T a, b;
    if (!map(x, &a, &b)) return false;
    const T da = a - xa, db = b - xb;
    r[0] = inv_noise * (l11 * da + l21 * db);
    r[1] = inv_noise * l22 * db;
    return true;
  }
};

/// Hard-iron misfit with the station's own field (b_f, b_r) in nT, every
/// contributing ensemble rotated exactly (hard_iron_rotation.h).
struct HardIronStationMisfit : HardIronMisfitCore {
  void setup(const JointStation& s, double noise) { init(s.casts, s.H_nT, noise, s.headings); }
  static FirstHarmonicOfField firstHarmonic(const JointStation& s) { return {s.H_nT}; }
};

/// The deviation cards (deviation_card_misfit.h) with the station's own parameters.
struct DeviationCardStationMisfit : DeviationCardMisfitCore {
  static FirstHarmonicOfCard firstHarmonic(const JointStation& s) {
    return {s.card_five_term, s.H_nT > 0 ? s.H_nT : 1.0, s.card_scale};
  }
  void setup(const JointStation& s, double noise) {
    init(s.casts, s.H_nT, noise, s.card_five_term, s.card_scale, s.headings);
  }
};

/// Random-walk smoothness prior: r = (x_{k+1} - x_k) / (q sqrt(dt)).
template <int N>
/// With it, in the same residual block, the weak prior of x_{k+1} towards
/// zero, r = x_{k+1}/sigma_0 (one block fewer per station: Ceres' cost per
/// iteration is largely per block).
struct RandomWalkPrior {
  double inv_sigma, inv_sigma0;
  template <typename T>
  bool operator()(const T* x0, const T* x1, T* r) const {
    for (int i = 0; i < N; ++i) {
      r[i] = (x1[i] - x0[i]) * inv_sigma;
      r[N + i] = x1[i] * inv_sigma0;
    }
    return true;
  }
};

/// Random walk with a drift g per segment: r = (x_{k+1} - x_k - g dt)/(q sqrt(dt)).
template <int N>
/// (and the zero prior of x_{k+1}, as RandomWalkPrior)
struct DriftingWalkPrior {
  double inv_sigma, dt, inv_sigma0;
  template <typename T>
  bool operator()(const T* x0, const T* x1, const T* g, T* r) const {
    for (int i = 0; i < N; ++i) {
      r[i] = (x1[i] - x0[i] - g[i] * dt) * inv_sigma;
      r[N + i] = x1[i] * inv_sigma0;
    }
    return true;
  }
};

/// Weak prior towards zero: r = x / sigma_0.
template <int N>
struct ZeroPrior {
  double inv_sigma;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int i = 0; i < N; ++i) r[i] = x[i] * inv_sigma;
    return true;
  }
};

ceres::LossFunction* makeLoss(const JointFitSettings& s, double sigma_ms) {
  return makeCeresLoss(s.loss, s.loss_scale_cm_s, sigma_ms);
}

double minSigma(const std::vector<const VirtualCast*>& casts) {
  double m = INFINITY;
  for (const auto* c : casts) m = std::min(m, c->sadcp_sigma);
  return m;
}

/// The Gauss-Newton Hessian of one run of chained stations: block
/// tridiagonal in the stations (D_k = H_kk, U_k = H_{k,k+1}), bordered by the
/// run's drift g when it has one (B_k = H_{x_k,g}, G = H_gg).  Factored by
/// forward elimination S_k = D_k - U_{k-1}^T S_{k-1}^-1 U_{k-1} (the
/// Rauch-Tung-Striebel recursion), which gives, in O(n): log det H, solves
/// H dx = r, and the diagonal blocks of H^-1 (cov(g) = (G - B^T T^-1 B)^-1,
/// cov(x_k) = (T^-1)_kk + W_k cov(g) W_k^T with W = T^-1 B).
template <int N>
struct BlockChain {
  using M = Eigen::Matrix<double, N, N>;
  using V = Eigen::Matrix<double, N, 1>;
  std::vector<M> D, U, B;  // U[k] couples k and k+1 (the last unused); B if bordered
  M G = M::Zero();
  bool border = false;
  double logdet = 0;       // log det H after factor()
  M cov_g = M::Zero();     // cov(g) after factor() (bordered)

  void reset(std::size_t n, bool bordered) {
    border = bordered;
    D.assign(n, M::Zero());
    U.assign(n, M::Zero());
    B.assign(bordered ? n : 0, M::Zero());
    G.setZero();
  }

  /// false (block index in *bad, -1: the drift) where H is not positive definite.
  bool factor(int* bad) {
    const std::size_t n = D.size();
    Sinv.resize(n);
    Y.resize(border ? n : 0);
    W.resize(border ? n : 0);
    logdet = 0;
    for (std::size_t k = 0; k < n; ++k) {
      M S = D[k];
      if (k > 0) S -= U[k - 1].transpose() * Sinv[k - 1] * U[k - 1];
      const double det = S.determinant();
      if (!(std::isfinite(det) && det > 0)) {
        *bad = static_cast<int>(k);
        return false;
      }
      logdet += std::log(det);
      Sinv[k] = S.inverse();  // closed form for 1x1 and 2x2
      if (border) {
        Y[k] = B[k];
        if (k > 0) Y[k] -= U[k - 1].transpose() * (Sinv[k - 1] * Y[k - 1]);
      }
    }
    if (border) {
      for (std::size_t kk = n; kk-- > 0;)
        W[kk] = kk + 1 < n ? M(Sinv[kk] * (Y[kk] - U[kk] * W[kk + 1])) : M(Sinv[kk] * Y[kk]);
      M Sg = G;
      for (std::size_t k = 0; k < n; ++k) Sg -= B[k].transpose() * W[k];
      Sg = 0.5 * (Sg + Sg.transpose());
      const double det = Sg.determinant();
      if (!(std::isfinite(det) && det > 0)) {
        *bad = -1;
        return false;
      }
      logdet += std::log(det);
      cov_g = Sg.inverse();
    }
    return true;
  }

  /// Solve H (dx, dg) = (rx, rg) with the factorization.
  void solve(const std::vector<V>& rx, const V& rg, std::vector<V>* dx, V* dg) const {
    const std::size_t n = D.size();
    std::vector<V> y(n);
    for (std::size_t k = 0; k < n; ++k) {
      y[k] = rx[k];
      if (k > 0) y[k] -= U[k - 1].transpose() * (Sinv[k - 1] * y[k - 1]);
    }
    dx->resize(n);
    for (std::size_t kk = n; kk-- > 0;)
      (*dx)[kk] = kk + 1 < n ? V(Sinv[kk] * (y[kk] - U[kk] * (*dx)[kk + 1])) : V(Sinv[kk] * y[kk]);
    dg->setZero();
    if (!border) return;
    V r = rg;
    for (std::size_t k = 0; k < n; ++k) r -= B[k].transpose() * (*dx)[k];
    *dg = cov_g * r;
    for (std::size_t k = 0; k < n; ++k) (*dx)[k] -= W[k] * *dg;
  }

  /// The diagonal blocks of H^-1, by the backward sweep
  /// Sigma_k = S_k^-1 + S_k^-1 U_k Sigma_{k+1} U_k^T S_k^-1 (of T alone),
  /// then + W_k cov(g) W_k^T.
  void marginals(std::vector<M>* cov) const {
    const std::size_t n = D.size();
    cov->resize(n);
    M next = Sinv[n - 1];
    for (std::size_t kk = n; kk-- > 0;) {
      M sig = Sinv[kk];
      if (kk + 1 < n) sig += Sinv[kk] * U[kk] * next * U[kk].transpose() * Sinv[kk];
      next = sig;
      if (border) sig += W[kk] * cov_g * W[kk].transpose();
      (*cov)[kk] = sig;
    }
  }

 private:
  std::vector<M> Sinv, Y, W;
};

/// A maximal run of stations chained by the random walk (one compass
/// segment, stations consecutive in time).
struct ChainRun {
  std::size_t first = 0, last = 0;  // station indices, inclusive
  int segment = 0;
  int drift = -1;                   // index of its drift block, -1: none
};

/// The Ceres problem of one prior strength q, built once: the noise scale
/// enters through the data functors and the robust losses, which setNoise
/// updates in place, so the noise-level statistics, the final solve and the
/// covariances share one problem (no second construction).
template <int N, typename Misfit>
struct Problem {
  // the model's first harmonic, for the heading-oscillation evidence (N = 2)
  using Harmonic = decltype(Misfit::firstHarmonic(std::declval<JointStation>()));
  const std::vector<JointStation>& st;
  const JointFitSettings& s;
  std::vector<std::array<double, N>> x;
  std::deque<std::array<double, N>> drift;    // per segment with a drift term (stable addresses)
  std::vector<int> drift_segment;             // its segment index
  std::vector<std::array<double, N * N>> drift_cov;  // its covariance
  std::vector<bool> drift_cov_ok;
  ceres::Solver::Summary summary;
  double data_chi2 = 0;       // sum of squared data residuals (no loss)
  double p_eff = 0;           // trace of the (loss-weighted) data hat matrix
  int m_data = 0;
  /// The rows whose noise level is fitted: the SADCP misfits, or without
  /// any (docs/design.md §14) the heading-oscillation evidence, whose
  /// covariance (a Newey-West sandwich) is a model of its own and is scaled
  /// by the cruise's scatter about the walk as the SADCP's sigma_v is.
  int m_noise = 0;
  std::vector<std::array<double, N * N>> cov;  // covariance blocks at the current noise
  std::vector<bool> cov_ok;
  std::string cov_note;
  std::string method;         // how the covariance was computed
  double seconds_covariance = 0;
  double studentised = 1;     // factor on the covariance blocks (studentise)
  ceres::CRSMatrix stat_J;    // the last statistics()' Jacobian (loss applied) ...
  std::vector<double> stat_r; // ... and residuals, rows: data, oscillation, priors
  bool stat_valid = false;

  std::vector<ChainRun> runs;  // the chains of the random walk
  std::vector<int> run_of;     // station -> its run
  std::vector<bool> oscillation_used;  // station -> its heading-oscillation evidence is a block

  Problem(const std::vector<JointStation>& stations, const JointFitSettings& settings)
      : st(stations), s(settings) {
    run_of.assign(st.size(), 0);
    for (std::size_t k = 0; k < st.size(); ++k) {
      if (k == 0 || !chainedToPrevious(k)) runs.push_back({k, k, st[k].segment, -1});
      runs.back().last = k;
      run_of[k] = static_cast<int>(runs.size()) - 1;
    }
  }

  bool chainedToPrevious(std::size_t k) const { return k > 0 && st[k].segment == st[k - 1].segment; }
  double dtBefore(std::size_t k) const {
    return s.step == WalkStep::kStation ? 1.0
                                        : std::max(1e-3, st[k].time_days - st[k - 1].time_days);
  }

  /// Build the problem with the random-walk step q_run[r] in run r, at noise
  /// scale 1, starting at start.
  void build(const std::vector<double>& q_run, const std::vector<std::array<double, N>>& start) {
    x = start;
    stat_valid = false;
    ceres::Problem::Options po;
    problem = std::make_unique<ceres::Problem>(po);
    misfits.assign(st.size(), nullptr);
    losses.assign(st.size(), nullptr);
    data_blocks.assign(st.size(), nullptr);
    other_blocks.clear();
    osc_blocks.clear();
    osc_functors.clear();
    oscillation_used.assign(st.size(), false);
    drift.clear();
    drift_segment.clear();
    for (ChainRun& r : runs) r.drift = -1;
    m_data = 0;
    // one zero-prior cost function shared by every station (Ceres counts
    // the references)
    auto* zero = new ceres::AutoDiffCostFunction<ZeroPrior<N>, N, N>(
        new ZeroPrior<N>{1.0 / s.zero_prior_deg});
    std::map<std::pair<int, double>, ceres::CostFunction*> walks;  // by (run, dt)
    walk_plain.clear();
    walk_drifting.clear();
    for (std::size_t k = 0; k < st.size(); ++k) {
      // a station without SADCP has no data block (docs/design.md §14): its
      // LADCP-only evidence and the prior carry it
      if (!st[k].casts.empty()) {
      auto* f = new Misfit;
      f->setup(st[k], 1.0);
      misfits[k] = f;
      const int nres = 2 * static_cast<int>(st[k].casts.size());
      m_data += nres;
      auto* cost = new ceres::AutoDiffCostFunction<Misfit, ceres::DYNAMIC, N>(f, nres);
      if (s.loss != RobustLoss::kNone) {
        losses[k] = new ceres::LossFunctionWrapper(makeLoss(s, minSigma(st[k].casts)),
                                                   ceres::TAKE_OWNERSHIP);
      }
      data_blocks[k] = problem->AddResidualBlock(cost, losses[k], x[k].data());
      }
      const bool chained = chainedToPrevious(k);
      // the zero prior: in the walk's block when the station is chained to
      // the previous one, else on its own
      if (!chained) other_blocks.push_back(problem->AddResidualBlock(zero, nullptr, x[k].data()));
      if (N >= 2 && s.heading_oscillation && st[k].has_oscillation) {
        using Evidence = OscillationEvidence<Harmonic>;
        const double* I = st[k].osc_info;
        const double l11 = std::sqrt(I[0]);
        const double l21 = I[1] / l11;
        const double l22 = std::sqrt(std::max(I[2] - l21 * l21, 0.0));
        oscillation_used[k] = std::isfinite(l11) && l11 > 0 && std::isfinite(l22) && l22 > 0;
        if (oscillation_used[k]) {
          osc_functors.push_back(new Evidence{st[k].osc_a_deg, st[k].osc_b_deg, l11, l21, l22,
                                              Misfit::firstHarmonic(st[k])});
          osc_blocks.push_back(problem->AddResidualBlock(
              new ceres::AutoDiffCostFunction<Evidence, 2, N>(osc_functors.back()),
              oscillationLoss(!st[k].casts.empty()), x[k].data()));
        }
      }
      if (chained) {
        const double dt = dtBefore(k);
        const double w = 1.0 / (q_run[run_of[k]] * std::sqrt(dt));
        if (s.drift_prior > 0) {
          auto* f = new DriftingWalkPrior<N>{w, dt, 1.0 / s.zero_prior_deg};
          walk_drifting.push_back({f, run_of[k], dt});
          other_blocks.push_back(problem->AddResidualBlock(
              new ceres::AutoDiffCostFunction<DriftingWalkPrior<N>, 2 * N, N, N, N>(f), nullptr,
              x[k - 1].data(), x[k].data(), driftOf(k)));
        } else {
          // pairs of one run with the same time step share one cost function
          ceres::CostFunction*& walk = walks[{run_of[k], dt}];
          if (!walk) {
            auto* f = new RandomWalkPrior<N>{w, 1.0 / s.zero_prior_deg};
            walk_plain.push_back({f, run_of[k], dt});
            walk = new ceres::AutoDiffCostFunction<RandomWalkPrior<N>, 2 * N, N, N>(f);
          }
          other_blocks.push_back(
              problem->AddResidualBlock(walk, nullptr, x[k - 1].data(), x[k].data()));
        }
      }
    }
    m_noise = noiseOnOscillation() ? 2 * static_cast<int>(osc_blocks.size()) : m_data;
  }

  /// Per run, the heading-oscillation rows' chi^2 at x (no loss), their
  /// number, and their p_eff: trace(J_o C J_o^T) over them, J_o their rows
  /// of the last statistics()' Jacobian (after the data rows), C the
  /// covariance blocks it computed.
  void oscillationScatter(std::vector<double>* chi2, std::vector<double>* peff,
                          std::vector<int>* rows) const {
    chi2->assign(runs.size(), 0.0);
    peff->assign(runs.size(), 0.0);
    rows->assign(runs.size(), 0);
    const ceres::CRSMatrix& J = stat_J;
    std::size_t j = 0;
    int row = m_data;
    for (std::size_t k = 0; k < st.size(); ++k) {
      if (!oscillation_used[k]) continue;
      const int first = row;  // the station's two rows in J
      row += 2;
      double e[2] = {0, 0};
      if (!(*osc_functors[j++])(x[k].data(), e) || !cov_ok[k] || row > J.num_rows) continue;
      const int r = run_of[k];
      (*chi2)[r] += e[0] * e[0] + e[1] * e[1];
      (*rows)[r] += 2;
      (*peff)[r] += leverage(J, first, row, k);
    }
  }

  /// sum over rows [first, last) of J of J_i C_k J_i^T: their share of p_eff,
  /// C_k station k's covariance block (rows of station k's parameters only).
  double leverage(const ceres::CRSMatrix& J, int first, int last, std::size_t k) const {
    double h = 0;
    for (int i = first; i < last; ++i)
      for (int p = J.rows[i]; p < J.rows[i + 1]; ++p)
        for (int q = J.rows[i]; q < J.rows[i + 1]; ++q)
          h += J.values[p] * cov[k][(J.cols[p] % N) * N + J.cols[q] % N] * J.values[q];
    return h;
  }

  /// Is the fitted noise level the heading-oscillation evidence's (no SADCP rows)?
  bool noiseOnOscillation() const { return m_data == 0 && !osc_blocks.empty(); }

  /// Per station the normal equations of its data and oscillation rows
  /// (A = J^T J, b = J^T r, c = r^T r), of its SADCP rows alone (Ad, bd,
  /// cd) and of its oscillation rows alone where they are not the rows of
  /// the fitted noise level (Ao, bo, co): the data rows times data_scale
  /// (see evidence()).
  struct StationNormals {
    std::vector<typename BlockChain<N>::M> A, Ad, Ao;
    std::vector<typename BlockChain<N>::V> b, bd, bo;
    std::vector<double> c, cd, co;
  };
  StationNormals stationNormals(const ceres::CRSMatrix& J, const std::vector<double>& r,
                                double data_scale) const {
    using M = typename BlockChain<N>::M;
    using V = typename BlockChain<N>::V;
    const std::size_t n = st.size();
    const int nx = static_cast<int>(n) * N;
    StationNormals out;
    auto& A = out.A;
    auto& Ad = out.Ad;
    auto& b = out.b;
    auto& bd = out.bd;
    auto& c = out.c;
    auto& cd = out.cd;
    A.assign(n, M::Zero());
    Ad.assign(n, M::Zero());
    out.Ao.assign(n, M::Zero());
    b.assign(n, V::Zero());
    bd.assign(n, V::Zero());
    out.bo.assign(n, V::Zero());
    c.assign(n, 0.0);
    cd.assign(n, 0.0);
    out.co.assign(n, 0.0);
    const int rows = std::min(J.num_rows, m_data + 2 * static_cast<int>(osc_blocks.size()));
    for (int row = 0; row < rows; ++row) {
      const int p0 = J.rows[row], p1 = J.rows[row + 1];
      if (p1 == p0 || J.cols[p0] >= nx) continue;
      const std::size_t k = J.cols[p0] / N;
      const bool data = row < m_noise;  // the rows of the fitted noise level
      const bool osc = !data && row >= m_data;  // oscillation rows of their own scale
      const double f = data ? data_scale : 1.0, f2 = f * f, rr = r[row];
      for (int p = p0; p < p1; ++p) {
        const int a = J.cols[p] % N;
        b[k](a) += f2 * J.values[p] * rr;
        if (data) bd[k](a) += f2 * J.values[p] * rr;
        if (osc) out.bo[k](a) += J.values[p] * rr;
        for (int q = p0; q < p1; ++q) {
          A[k](a, J.cols[q] % N) += f2 * J.values[p] * J.values[q];
          if (data) Ad[k](a, J.cols[q] % N) += f2 * J.values[p] * J.values[q];
          if (osc) out.Ao[k](a, J.cols[q] % N) += J.values[p] * J.values[q];
        }
      }
      c[k] += f2 * rr * rr;
      if (data) cd[k] += f2 * rr * rr;
      if (osc) out.co[k] += rr * rr;
    }
    return out;
  }

  /// The evidence for the random-walk step, per run (docs/design.md §4.3).
  /// About the current x the fit is linearised: the data and the
  /// heading-oscillation evidence by their Jacobian J (robust loss applied,
  /// at the current noise scale), the prior exactly (it is linear): precision
  /// P(q), H(q) = J^T J + P(q).  For each candidate q, per run,
  ///   -2 log p(y | q) = min_x [|r + J dx|^2 + x^T P x] + log det H - log det P
  /// (up to a constant), with the minimiser's means and covariance blocks:
  /// the Gaussian posterior of x given q, for marginalising over q.
  /// Beside SADCP the oscillation rows' sigmas are scaled by a second
  /// candidate s (their stated Newey-West sigmas can be 2x too large or too
  /// small, §4.3): their rows divided by s, and 2 m_osc log s added, each
  /// pair (q, s) a candidate of the same evidence.
  struct Evidence {
    std::vector<std::vector<double>> m2logp, weight;  // [run][q]: marginal over s
    std::vector<std::vector<double>> m2logp_pairs, weight_pairs;  // [run][q * scales.size() + s]
    std::vector<double> scales{1.0};  // the oscillation sigmas' factors compared
    std::vector<int> best_pair;       // [run] the most probable pair (-1: none); empty: not evaluated
    std::vector<std::vector<std::array<double, N>>> mean;      // [pair][station]
    std::vector<std::vector<std::array<double, N * N>>> cov;   // [pair][station]
    double chi2 = 0, p_eff = 0;  // the data's (SADCP) at each run's best pair
    bool evaluated() const { return !best_pair.empty(); }
    /// Run r's best step (index into the q candidates) and factor; -1 / 1 without one.
    int bestQ(std::size_t r) const {
      return best_pair[r] < 0 ? -1 : best_pair[r] / static_cast<int>(scales.size());
    }
    double bestScale(std::size_t r) const {
      return best_pair[r] < 0 ? 1.0 : scales[best_pair[r] % static_cast<int>(scales.size())];
    }
  };

  /// data_scale: the data rows of the Jacobian and residuals (evaluated by
  /// the last statistics(), or here if there was none) times this, for a
  /// noise scale other than theirs (the robust loss's own dependence on it
  /// is left out: a linearisation).  scales: the oscillation rows' candidate
  /// factors on their sigmas ({1}: as stated; only beside SADCP).
  Evidence evidence(const std::vector<double>& candidates, double data_scale,
                    std::vector<double> scales) {
    if (noiseOnOscillation() || osc_blocks.empty() || scales.empty()) scales = {1.0};
    const std::size_t n = st.size(), nq = candidates.size(), ns = scales.size();
    if (!stat_valid) {
      ceres::Problem::EvaluateOptions eo;
      eo.apply_loss_function = true;
      for (auto& xi : x) eo.parameter_blocks.push_back(xi.data());
      for (auto id : data_blocks)
        if (id) eo.residual_blocks.push_back(id);  // (none without SADCP)
      eo.residual_blocks.insert(eo.residual_blocks.end(), osc_blocks.begin(), osc_blocks.end());
      if (!problem->Evaluate(eo, nullptr, &stat_r, nullptr, &stat_J)) return Evidence{};
      stat_valid = true;
    }
    const StationNormals normals = stationNormals(stat_J, stat_r, data_scale);
    Evidence E;
    E.scales = scales;
    E.m2logp.assign(runs.size(), std::vector<double>(nq, INFINITY));
    E.weight.assign(runs.size(), std::vector<double>(nq, 0.0));
    E.m2logp_pairs.assign(runs.size(), std::vector<double>(nq * ns, INFINITY));
    E.weight_pairs.assign(runs.size(), std::vector<double>(nq * ns, 0.0));
    E.best_pair.assign(runs.size(), -1);
    E.mean.assign(nq * ns, std::vector<std::array<double, N>>(n));
    E.cov.assign(nq * ns, std::vector<std::array<double, N * N>>(n));
    std::vector<double> chi2(nq * ns), peff(nq * ns);
    for (std::size_t ri = 0; ri < runs.size(); ++ri) {
      for (std::size_t ci = 0; ci < nq; ++ci)
        for (std::size_t si = 0; si < ns; ++si) {
          const std::size_t pi = ci * ns + si;
          E.m2logp_pairs[ri][pi] = runEvidence(ri, candidates[ci], scales[si], normals, pi, &E,
                                            &chi2[pi], &peff[pi]);
        }
      weighPairs(ri, nq, ns, &E);
      if (E.best_pair[ri] < 0) continue;
      E.chi2 += chi2[E.best_pair[ri]];
      E.p_eff += peff[E.best_pair[ri]];
    }
    return E;
  }

  /// -2 log p(y | q, s) of run ri (INFINITY where not factorable), its
  /// posterior means and covariance blocks into E's pair pi, and the data's
  /// chi^2 and p_eff there.
  double runEvidence(std::size_t ri, double q, double scale, const StationNormals& nm,
                     std::size_t pi, Evidence* E, double* chi2, double* peff) const {
    using M = typename BlockChain<N>::M;
    using V = typename BlockChain<N>::V;
    const double iz = 1.0 / (s.zero_prior_deg * s.zero_prior_deg);
    const double ig = s.drift_prior > 0 ? 1.0 / (s.drift_prior * s.drift_prior) : 0.0;
    const double so = 1.0 / (scale * scale) - 1.0;  // the oscillation rows' change
    const ChainRun& run = runs[ri];
    const std::size_t m = run.last - run.first + 1;
    const bool border = run.drift >= 0;
    const V g0 = border ? V(Eigen::Map<const V>(drift[run.drift].data())) : V(V::Zero());
    BlockChain<N> H, Pr;
    Pr.reset(m, border);
    std::vector<V> grad(m);
    V grad_g = g0 * ig;
    double f0 = g0.squaredNorm() * ig;
    int m_osc = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const std::size_t k = run.first + i;
      const V xk = Eigen::Map<const V>(x[k].data());
      Pr.D[i] += iz * M::Identity();
      grad[i] = nm.b[k] + so * nm.bo[k] + iz * xk;
      f0 += nm.c[k] + so * nm.co[k] + iz * xk.squaredNorm();
      if (oscillation_used[k]) m_osc += 2;
      if (i == 0) continue;
      const double dt = dtBefore(k), w2 = 1.0 / (q * q * dt);
      const V e = xk - V(Eigen::Map<const V>(x[k - 1].data())) - g0 * dt;
      Pr.D[i - 1] += w2 * M::Identity();
      Pr.D[i] += w2 * M::Identity();
      Pr.U[i - 1] -= w2 * M::Identity();
      grad[i] += w2 * e;
      grad[i - 1] -= w2 * e;
      f0 += w2 * e.squaredNorm();
      if (border) {
        Pr.B[i - 1] += w2 * dt * M::Identity();
        Pr.B[i] -= w2 * dt * M::Identity();
        Pr.G += w2 * dt * dt * M::Identity();
        grad_g -= w2 * dt * e;
      }
    }
    if (border) Pr.G += ig * M::Identity();
    H = Pr;
    for (std::size_t i = 0; i < m; ++i)
      H.D[i] += nm.A[run.first + i] + so * nm.Ao[run.first + i];
    int bad = 0;
    if (!Pr.factor(&bad) || !H.factor(&bad)) return INFINITY;
    std::vector<V> rhs(m), dx;
    for (std::size_t i = 0; i < m; ++i) rhs[i] = -grad[i];
    V dg;
    H.solve(rhs, -grad_g, &dx, &dg);
    double fmin = f0 + grad_g.dot(dg);
    std::vector<M> sig;
    H.marginals(&sig);
    double x2 = 0, pe = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const std::size_t k = run.first + i;
      fmin += grad[i].dot(dx[i]);
      x2 += nm.cd[k] + 2 * nm.bd[k].dot(dx[i]) + dx[i].dot(nm.Ad[k] * dx[i]);
      pe += (nm.Ad[k] * sig[i]).trace();
      for (int a = 0; a < N; ++a) {
        E->mean[pi][k][a] = x[k][a] + dx[i](a);
        for (int bb = 0; bb < N; ++bb) E->cov[pi][k][a * N + bb] = sig[i](a, bb);
      }
    }
    *chi2 = x2;
    *peff = pe;
    return fmin + H.logdet - Pr.logdet + 2.0 * m_osc * std::log(scale);
  }

  /// Posterior over run ri's pairs (uniform on the log-spaced lists), the
  /// best pair, and the marginals over q.
  static void weighPairs(std::size_t ri, std::size_t nq, std::size_t ns, Evidence* E) {
    const std::vector<double>& v = E->m2logp_pairs[ri];
    double lo = INFINITY;
    for (std::size_t p = 0; p < v.size(); ++p)
      if (v[p] < lo) {
        lo = v[p];
        E->best_pair[ri] = static_cast<int>(p);
      }
    if (E->best_pair[ri] < 0) return;
    double sum = 0;
    for (std::size_t p = 0; p < v.size(); ++p) sum += E->weight_pairs[ri][p] = std::exp(-0.5 * (v[p] - lo));
    for (double& w : E->weight_pairs[ri]) w /= sum;
    for (std::size_t ci = 0; ci < nq; ++ci) {
      double wq = 0;
      for (std::size_t si = 0; si < ns; ++si) wq += E->weight_pairs[ri][ci * ns + si];
      E->weight[ri][ci] = wq;
      // -2 log of the marginal over s, on the best pair's level
      E->m2logp[ri][ci] = ns == 1 ? v[ci] : wq > 0 ? lo - 2.0 * std::log(wq * sum) : INFINITY;
    }
  }

  /// Set the random-walk step of each run in place (the walk functors'
  /// weights 1/(q sqrt(dt))): the same problem, another prior.
  void setSteps(const std::vector<double>& q_run) {
    for (auto& r : walk_plain) r.f->inv_sigma = 1.0 / (q_run[r.run] * std::sqrt(r.dt));
    for (auto& r : walk_drifting) r.f->inv_sigma = 1.0 / (q_run[r.run] * std::sqrt(r.dt));
  }

  /// The heading-oscillation rows' sigmas of each run times scale_run[r]
  /// (beside SADCP: their own level, chosen by the evidence).
  void setOscillationScales(const std::vector<double>& scale_run) {
    if (noiseOnOscillation()) return;  // there the fitted noise level is theirs
    std::size_t j = 0;
    for (std::size_t k = 0; k < st.size(); ++k)
      if (oscillation_used[k]) osc_functors[j++]->inv_noise = 1.0 / scale_run[run_of[k]];
  }

  /// Rescale every sigma_v by noise (and the robust losses with it).
  void setNoise(double noise) {
    if (noiseOnOscillation()) {
      // (the statistics' Jacobian stays at its noise: evidence() rescales it)
      for (auto* f : osc_functors) f->inv_noise = 1.0 / noise;
      return;
    }
    for (std::size_t k = 0; k < st.size(); ++k) {
      if (!misfits[k]) continue;  // no SADCP (docs/design.md §14)
      misfits[k]->noise_scale = noise;
      if (losses[k])
        losses[k]->Reset(makeLoss(s, noise * minSigma(st[k].casts)), ceres::TAKE_OWNERSHIP);
    }
  }

  /// Minimise from the current x.  rough: a loose tolerance, for a solve
  /// that only estimates the noise level.
  void solve(bool rough = false) {
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.max_num_iterations = s.max_iterations;
    so.function_tolerance = rough ? 1e-4 : s.function_tolerance;
    so.gradient_tolerance = rough ? 1e-10 : 1e-14;
    so.parameter_tolerance = rough ? 1e-4 : 1e-2 * s.function_tolerance;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solve(so, problem.get(), &summary);
  }

  /// At the current x: the data chi^2 (no loss), the covariance blocks and
  /// p_eff.  final_cov: the reported covariance (settings decide ceres or
  /// tridiagonal); otherwise the O(n) tridiagonal one serves p_eff.
  void statistics(bool final_cov) {
    data_chi2 = 0;
    std::vector<double> r;
    for (std::size_t k = 0; k < st.size(); ++k) {
      if (!misfits[k]) continue;  // no SADCP (docs/design.md §14)
      r.resize(2 * st[k].casts.size());
      (*misfits[k])(x[k].data(), r.data());
      for (double e : r) data_chi2 += e * e;
    }
    std::size_t osc_k = 0;  // without SADCP: the oscillation rows' chi^2
    for (std::size_t k = 0; k < st.size() && noiseOnOscillation(); ++k) {
      if (!oscillation_used[k]) continue;
      double e[2] = {0, 0};
      if ((*osc_functors[osc_k++])(x[k].data(), e)) data_chi2 += e[0] * e[0] + e[1] * e[1];
    }
    const auto t0 = std::chrono::steady_clock::now();
    cov.assign(st.size(), {});
    cov_ok.assign(st.size(), false);
    drift_cov.assign(drift.size(), {});
    drift_cov_ok.assign(drift.size(), false);
    cov_note.clear();
    // the Jacobian with the loss applied (as ceres::Covariance uses it), data
    // rows first
    ceres::Problem::EvaluateOptions eo;
    eo.apply_loss_function = true;
    for (auto& xi : x) eo.parameter_blocks.push_back(xi.data());
    for (auto& g : drift) eo.parameter_blocks.push_back(g.data());  // columns after x
    for (auto id : data_blocks)
      if (id) eo.residual_blocks.push_back(id);  // (none without SADCP, docs/design.md §14)
    eo.residual_blocks.insert(eo.residual_blocks.end(), osc_blocks.begin(), osc_blocks.end());
    eo.residual_blocks.insert(eo.residual_blocks.end(), other_blocks.begin(), other_blocks.end());
    ceres::CRSMatrix& J = stat_J;
    p_eff = 0;
    if (!problem->Evaluate(eo, nullptr, &stat_r, nullptr, &J)) {
      cov_note = "the residuals could not be evaluated at the solution";
      stat_valid = false;
      return;
    }
    stat_valid = true;  // at the current x and noise: for evidence()
    const bool use_ceres = final_cov && s.covariance == CovarianceMethod::kCeres;
    if (use_ceres) covarianceByCeres();
    else covarianceByTridiagonal(J);
    seconds_covariance =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // p_eff = trace(J_d C J_d^T) over the data rows
    p_eff = 0;
    for (int r = 0; r < m_noise; ++r) {
      if (J.rows[r + 1] == J.rows[r]) continue;
      const int k = J.cols[J.rows[r]] / N;
      if (cov_ok[k]) p_eff += leverage(J, r, r + 1, k);
    }
  }

 private:
  std::unique_ptr<ceres::Problem> problem;
  std::vector<Misfit*> misfits;                   // owned by their cost functions
  std::vector<ceres::LossFunctionWrapper*> losses;  // owned by the problem
  std::vector<ceres::ResidualBlockId> data_blocks, osc_blocks, other_blocks;
  std::vector<OscillationEvidence<Harmonic>*> osc_functors;  // owned by their cost functions
  template <typename F>
  struct WalkRef {
    F* f;      // owned by its cost function
    int run;
    double dt;
  };
  std::vector<WalkRef<RandomWalkPrior<N>>> walk_plain;
  std::vector<WalkRef<DriftingWalkPrior<N>>> walk_drifting;

  /// The drift block of station k's run, created (at zero, with its weak
  /// prior) on first use.
  double* driftOf(std::size_t k) {
    ChainRun& run = runs[run_of[k]];
    if (run.drift >= 0) return drift[run.drift].data();
    run.drift = static_cast<int>(drift.size());
    drift_segment.push_back(run.segment);
    drift.emplace_back();
    drift.back().fill(0.0);
    other_blocks.push_back(problem->AddResidualBlock(
        new ceres::AutoDiffCostFunction<ZeroPrior<N>, N, N>(
            new ZeroPrior<N>{1.0 / s.drift_prior}),
        nullptr, drift.back().data()));
    return drift.back().data();
  }

  /// Marginal covariance blocks with ceres::Covariance (SPARSE_QR).  Its cost
  /// grows as n^2 for a chain (one back-substitution per parameter).
  void covarianceByCeres() {
    method = "ceres::Covariance (SPARSE_QR)";
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::SPARSE_QR;
    co.null_space_rank = 0;
    co.apply_loss_function = true;
    ceres::Covariance covariance(co);
    std::vector<std::pair<const double*, const double*>> blocks;
    for (auto& xi : x) blocks.emplace_back(xi.data(), xi.data());
    for (auto& g : drift) blocks.emplace_back(g.data(), g.data());
    if (!computeCovarianceIfFinite(&covariance, blocks, problem.get())) {
      cov_note = "ceres::Covariance failed (rank-deficient problem)";
      return;
    }
    for (std::size_t k = 0; k < st.size(); ++k) {
      if (!covariance.GetCovarianceBlock(x[k].data(), x[k].data(), cov[k].data())) continue;
      bool finite = true;
      for (double c : cov[k]) finite &= std::isfinite(c);
      cov_ok[k] = finite;
    }
    for (std::size_t j = 0; j < drift.size(); ++j) {
      if (!covariance.GetCovarianceBlock(drift[j].data(), drift[j].data(), drift_cov[j].data()))
        continue;
      bool finite = true;
      for (double c : drift_cov[j]) finite &= std::isfinite(c);
      drift_cov_ok[j] = finite;
    }
  }

  /// The same marginal blocks in O(n): the Gauss-Newton Hessian J^T J (with
  /// the loss applied, as ceres::Covariance does) is block tridiagonal within
  /// each run of chained stations, bordered by the run's drift (BlockChain).
  void covarianceByTridiagonal(const ceres::CRSMatrix& J) {
    method = drift.empty() ? "block-tridiagonal inverse of J^T J"
                           : "block-tridiagonal inverse of J^T J, bordered by the drifts";
    const int nx = static_cast<int>(st.size()) * N;
    std::vector<BlockChain<N>> chains(runs.size());
    std::vector<int> run_of_drift(drift.size(), -1);
    for (std::size_t r = 0; r < runs.size(); ++r) {
      chains[r].reset(runs[r].last - runs[r].first + 1, runs[r].drift >= 0);
      if (runs[r].drift >= 0) run_of_drift[runs[r].drift] = static_cast<int>(r);
    }
    // a column's run and its block within the run (-1: the drift)
    auto locate = [&](int col, int* run, int* block) {
      if (col < nx) {
        *run = run_of[col / N];
        *block = col / N - static_cast<int>(runs[*run].first);
      } else {
        *run = run_of_drift[(col - nx) / N];
        *block = -1;
      }
    };
    for (int r = 0; r < J.num_rows; ++r)
      for (int p = J.rows[r]; p < J.rows[r + 1]; ++p)
        for (int q = J.rows[r]; q < J.rows[r + 1]; ++q) {
          const int ci = J.cols[p], cj = J.cols[q];
          int ri, bi, rj, bj;
          locate(ci, &ri, &bi);
          locate(cj, &rj, &bj);
          if (ri != rj || ri < 0) continue;
          const double v = J.values[p] * J.values[q];
          BlockChain<N>& c = chains[ri];
          const int a = ci % N, b = cj % N;
          if (bi >= 0 && bj >= 0) {
            if (bi == bj) c.D[bi](a, b) += v;
            else if (bj == bi + 1) c.U[bi](a, b) += v;
          } else if (bi >= 0) {
            c.B[bi](a, b) += v;
          } else if (bj < 0) {
            c.G(a, b) += v;
          }
        }
    for (std::size_t r = 0; r < runs.size(); ++r) {
      int bad = 0;
      if (!chains[r].factor(&bad)) {
        cov_note = bad < 0 ? "Hessian singular in the drift of the random walk"
                           : "Hessian singular at station block " +
                                 std::to_string(runs[r].first + bad);
        continue;
      }
      std::vector<typename BlockChain<N>::M> sig;
      chains[r].marginals(&sig);
      for (std::size_t i = 0; i < sig.size(); ++i) {
        const std::size_t k = runs[r].first + i;
        bool finite = true;
        for (int a = 0; a < N; ++a)
          for (int b = 0; b < N; ++b) {
            cov[k][a * N + b] = sig[i](a, b);
            finite &= std::isfinite(sig[i](a, b));
          }
        cov_ok[k] = finite;
      }
      if (runs[r].drift >= 0) {
        const int j = runs[r].drift;
        bool finite = true;
        for (int a = 0; a < N; ++a)
          for (int b = 0; b < N; ++b) {
            drift_cov[j][a * N + b] = chains[r].cov_g(a, b);
            finite &= std::isfinite(chains[r].cov_g(a, b));
          }
        drift_cov_ok[j] = finite;
      }
    }
  }
};

/// Marginalise the covariance blocks over q (docs/design.md §4.3): the
/// posterior of x is the mixture over the candidates of the Gaussian
/// posteriors given q, weighted by the evidence.  In the linear model of
/// the evidence its covariance is X = C_best + sum_c w_c d_c d_c^T +
/// sum_c w_c (C_c - C_best), d_c = mean_c - mean_best.  That linear model
/// is taken where the statistics were (the grid start, docs/design.md §4),
/// whose robust weights can differ from the final solve's: its C_best was
/// up to 4x the final covariance P (kn9710 at 18 stations, a spinning
/// station far from the grid's answer), and adding X - C_best to P then
/// left P nearly singular (a 0.1 deg minor axis, the truth at d^2 48).  So
/// the mixture is carried over as a change relative to C_best:
/// P <- T X T^T with T = L_P L_best^-1 (Cholesky factors), which is P
/// where X = C_best and X itself where P = C_best.
template <int N, typename Misfit>
void marginaliseOverQ(const typename Problem<N, Misfit>::Evidence& ev, Problem<N, Misfit>* P,
                      JointFitResult* R) {
  using M = Eigen::Matrix<double, N, N, Eigen::RowMajor>;
  for (std::size_t k = 0; k < P->st.size(); ++k) {
    const int r = P->run_of[k], b = ev.best_pair[r];
    if (b < 0 || !P->cov_ok[k]) continue;
    const M Cb = Eigen::Map<const M>(ev.cov[b][k].data());
    M spread = M::Zero(), change = M::Zero();
    for (std::size_t c = 0; c < ev.weight_pairs[r].size(); ++c) {
      const double w = ev.weight_pairs[r][c];
      if (!(w > 1e-12)) continue;
      const Eigen::Matrix<double, N, 1> d =
          Eigen::Map<const Eigen::Matrix<double, N, 1>>(ev.mean[c][k].data()) -
          Eigen::Map<const Eigen::Matrix<double, N, 1>>(ev.mean[b][k].data());
      spread += w * d * d.transpose();
      change += w * (Eigen::Map<const M>(ev.cov[c][k].data()) - Cb);
    }
    Eigen::Map<M> Pk(P->cov[k].data());
    const Eigen::LLT<M> lp(Pk), lb(Cb);
    if (lp.info() != Eigen::Success || lb.info() != Eigen::Success) continue;
    // where the mixture's change of the covariance would leave it
    // indefinite, only its spread of the means is carried over
    M X = Cb + spread + change;
    if (Eigen::LLT<M>(X).info() != Eigen::Success) X = Cb + spread;
    const M T = lb.matrixU().solve(M(lp.matrixU())).transpose();  // (L_b^-T L_P^T)^T = L_P L_b^-1
    const M out = T * X * T.transpose();
    Pk = 0.5 * (out + out.transpose());
  }
  R->covariance_method = "marginalised over q";
}

/// With the noise level fitted from nu = m - p_eff degrees of freedom, the
/// 95% region of (a, b) is the F(N, nu) one, not the chi-square(N) one:
/// the covariance blocks are scaled by N F_{N,nu}(0.95) / chi2_N(0.95), so
/// that the chi-square ellipse of the reported covariance is that region
/// (a factor 1.045 at nu = 70, 1.0045 at nu = 700).
template <int N, typename Misfit>
void studentise(Problem<N, Misfit>* P) {
  const double nu = P->m_noise - P->p_eff;
  double f;
  if (N == 2) {
    // F_{2,nu}(0.95) = (nu/2)(0.05^(-2/nu) - 1); chi2_2(0.95) = 2 ln 20
    f = nu > 0 ? nu * (std::pow(0.05, -2.0 / nu) - 1.0) / (2.0 * std::log(20.0)) : INFINITY;
  } else {
    // t_nu(0.975)^2 / 1.96^2 (core/student_t.h: the table below nu = 10,
    // where the three-term expansion used here until 2026-12-23 gave 3.065
    // for 3.182 at nu = 3)
    const double t = studentT975(nu), z = 1.959963985;
    f = nu >= 1 ? (t / z) * (t / z) : INFINITY;
  }
  P->studentised = f;
  for (auto& c : P->cov)
    for (double& v : c) v *= f;
  for (auto& c : P->drift_cov)
    for (double& v : c) v *= f;
}

/// Degrees of freedom of the heading-oscillation evidence's scatter about
/// the walk needed to fit its noise level (about ten stations' worth).
constexpr double kMinDofOscillationNoise = 20;

/// Each station's starting point: the grid's solution (start or
/// start_a/b_deg) or zero; where it is not finite (a station without SADCP,
/// docs/design.md §14) the station's own oscillation estimate in the
/// sinusoid's terms, else zero.
template <int N, typename Misfit>
std::vector<std::array<double, N>> startingPoint(const std::vector<JointStation>& st,
                                                 const JointFitSettings& s) {
  std::vector<std::array<double, N>> start(st.size());
  for (std::size_t k = 0; k < st.size(); ++k) {
    start[k].fill(0.0);
    if (s.start == JointStart::kGrid && st[k].start.size() == static_cast<std::size_t>(N)) {
      for (int i = 0; i < N; ++i) start[k][i] = st[k].start[i];
    } else if (s.start == JointStart::kGrid) {
      start[k][0] = st[k].start_a_deg;
      if (N > 1) start[k][N - 1] = st[k].start_b_deg;
    }
    // no grid start (a station without SADCP, docs/design.md §14): the
    // station's own oscillation estimate where it is in the sinusoid's
    // terms, else zero
    bool finite = true;
    for (double v : start[k]) finite = finite && std::isfinite(v);
    if (!finite) {
      start[k].fill(0.0);
      if (N == 2 && st[k].has_oscillation && std::isfinite(st[k].osc_a_deg) &&
          std::isfinite(st[k].osc_b_deg) && std::is_same<Misfit, StationMisfit>::value) {
        start[k][0] = st[k].osc_a_deg;
        start[k][1] = st[k].osc_b_deg;
      }
    }
  }
  return start;
}

/// The noise scale s of the built problem (s^2 = chi2/(m - p_eff) with
/// sigma_v as given), set in it: the final solve uses sigma_v * s and the
/// covariances are those of that problem.  Starting from the grid (near a
/// minimum of the same misfits) the statistics are taken at the start; from
/// zero, after a rough solve.
template <int N, typename Misfit>
double initialNoiseLevel(Problem<N, Misfit>* P, const JointFitSettings& s) {
  auto noiseLevel = [&]() {
    if (P->m_noise == 0) return 1.0;  // nothing to scale
    const double dof = std::max(1.0, P->m_noise - P->p_eff);
    return std::sqrt(std::max(P->data_chi2 / dof, 1e-6));
  };
  // (without SADCP the start is each station's own oscillation estimate:
  // no scatter about the walk there yet)
  if (!(s.start == JointStart::kGrid && s.noise_from_start) || P->noiseOnOscillation())
    P->solve(/*rough=*/true);
  P->statistics(false);
  // the oscillation evidence's scale only from enough scatter about the
  // walk; below that its own (sandwich) covariance stands unscaled
  if (P->noiseOnOscillation() && P->m_noise - P->p_eff < kMinDofOscillationNoise) P->m_noise = 0;
  const double noise = noiseLevel();
  P->setNoise(noise);
  return noise;
}

/// The walk's step per run by its evidence at the noise level, then the
/// noise level at that step (from the same linear model) and the evidence
/// again at it (docs/design.md §4.3); sets both in the problem.
template <int N, typename Misfit>
typename Problem<N, Misfit>::Evidence stepsByEvidence(Problem<N, Misfit>* P,
                                                      const JointFitSettings& s, double* noise,
                                                      std::vector<double>* q_run,
                                                      std::vector<double>* scales) {
  // the Jacobian of statistics() was at noise 1: its data rows / noise
  const double noise_stat = P->stat_valid ? 1.0 : *noise;
  typename Problem<N, Misfit>::Evidence ev;
  std::vector<double> scale_run(P->runs.size(), 1.0);
  for (int pass = 0; pass < 2; ++pass) {
    ev = P->evidence(s.q_candidates_deg, noise_stat / *noise, s.oscillation_sigma_factors);
    if (!ev.evaluated()) break;  // not evaluable: the fixed step stands
    for (std::size_t r = 0; r < P->runs.size(); ++r) {
      if (ev.bestQ(r) < 0) continue;  // not factorable: the step (and factor) so far
      (*q_run)[r] = s.q_candidates_deg[ev.bestQ(r)];
      scale_run[r] = ev.bestScale(r);
    }
    // (the rows of the fitted noise level: the SADCP's, or without any the
    // oscillation evidence's, docs/design.md §14)
    if (pass == 0 && s.scale_by_noise && P->m_noise > 0) {
      *noise *= std::sqrt(std::max(ev.chi2 / std::max(1.0, P->m_noise - ev.p_eff), 1e-6));
      P->setNoise(*noise);
    }
  }
  P->setSteps(*q_run);
  P->setOscillationScales(scale_run);
  if (scales) *scales = scale_run;
  return ev;
}

/// Has any station of the run an SADCP comparison (a virtual cast)?
bool withSadcp(const std::vector<JointStation>& st, const ChainRun& run) {
  for (std::size_t k = run.first; k <= run.last; ++k)
    if (!st[k].casts.empty()) return true;
  return false;
}

/// Why a run with neither SADCP comparisons nor heading-oscillation evidence
/// identifies no heading dependence (its headings cover nothing of the
/// circle because nothing is compared, which "0 deg" would misstate).
std::string withoutEvidence(int stations) {
  return "not identifiable: " + std::to_string(stations) + " station" +
         (stations == 1 ? "" : "s") +
         " with no SADCP comparison and no heading-oscillation evidence (a heading-dependent "
         "model needs the SADCP comparison at >= " + std::to_string(kMinStationsHeadingModel) +
         " stations over >= " + std::to_string(static_cast<int>(kMinHeadingCoverageDeg)) +
         " deg of headings, or a station's oscillation evidence)";
}

/// Each run's step, evidence and identifiability (a heading-dependent
/// model is said, not printed, where the data cannot identify it).
template <int N, typename Misfit>
void segmentSteps(const Problem<N, Misfit>& P, const std::vector<JointStation>& st,
                  const std::vector<double>& q_run, const std::vector<double>& osc_scale,
                  const typename Problem<N, Misfit>::Evidence& ev, JointFitResult* R) {
  int largest = 0;
  for (std::size_t r = 0; r < P.runs.size(); ++r) {
    JointSegmentStep g;
    g.segment = P.runs[r].segment;
    g.stations = static_cast<int>(P.runs[r].last - P.runs[r].first + 1);
    g.q = q_run[r];
    g.oscillation_sigma_factor = osc_scale[r];
    if (ev.evaluated()) {
      g.m2_log_evidence = ev.m2logp[r];
      g.weight = ev.weight[r];
    }
    // the result's one q: the largest segment's (the first of equals)
    if (r == 0 || g.stations > largest) {
      R->q_deg = g.q;
      largest = g.stations;
    }
    if (N >= 2) {  // a heading-dependent model: said, not printed, where the data cannot identify it
      std::vector<const std::vector<const VirtualCast*>*> casts;
      for (std::size_t k = P.runs[r].first; k <= P.runs[r].last; ++k) casts.push_back(&st[k].casts);
      g.heading_coverage_deg = headingCoverageDeg(casts);
      // a spinning station's heading-oscillation evidence identifies (a, b)
      // by itself (docs/design.md §14), the walk carries it to the rest
      bool by_oscillation = false;
      for (std::size_t k = P.runs[r].first; k <= P.runs[r].last; ++k)
        by_oscillation = by_oscillation || P.oscillation_used[k];
      g.oscillation = by_oscillation;
      double F[3] = {0, 0, 0};
      for (std::size_t k = P.runs[r].first; k <= P.runs[r].last; ++k)
        for (const VirtualCast* c : st[k].casts) addFirstOrderInformation(*c, F);
      g.first_order_sigma_deg = firstOrderSigmaDeg(F) * R->noise_scale;
      if (N == 5)  // a card: its second harmonic needs more (the oscillation evidence is first-harmonic)
        g.not_identifiable = cardNotIdentifiable(g.stations, g.heading_coverage_deg);
      else if (!by_oscillation && !withSadcp(st, P.runs[r]))
        g.not_identifiable = withoutEvidence(g.stations);
      else if (!by_oscillation)
        g.not_identifiable = notIdentifiable(g.stations, g.heading_coverage_deg);
      if (g.not_identifiable.empty() && !by_oscillation)
        g.not_identifiable = seenOnlyToSecondOrder(g.first_order_sigma_deg);
    }
    R->segment_step.push_back(g);
  }
}

/// Drift j's factor to per day: 1 for a walk per sqrt(day); for a walk per
/// station its run's stations per day (their number less one over the days
/// from its first station to its last), so that the drift reads per day.
template <int N, typename Misfit>
double driftPerDay(const Problem<N, Misfit>& P, std::size_t j) {
  if (P.s.step != WalkStep::kStation) return 1.0;
  for (const ChainRun& run : P.runs) {
    if (run.drift != static_cast<int>(j)) continue;
    const double days = P.st[run.last].time_days - P.st[run.first].time_days;
    return days > 0 ? static_cast<double>(run.last - run.first) / days : 1.0;
  }
  return 1.0;
}

/// The runs' drifts with their sigmas, per day.
template <int N, typename Misfit>
void driftResults(const Problem<N, Misfit>& P, JointFitResult* R) {
  for (std::size_t j = 0; j < P.drift.size(); ++j) {
    JointDrift d;
    d.segment = P.drift_segment[j];
    const double per_day = driftPerDay(P, j);
    for (int a = 0; a < N && a < 2; ++a) d.value[a] = P.drift[j][a] * per_day;
    if (P.drift_cov_ok[j]) {
      const auto& C = P.drift_cov[j];
      d.sd[0] = std::sqrt(C[0]) * per_day;
      if (N > 1) {
        d.sd[1] = std::sqrt(C[N * N - 1]) * per_day;
        d.rho = C[1] / (d.sd[0] * d.sd[1]);
      }
    }
    R->drift.push_back(d);
  }
}

/// Each station's estimate, covariance block, amplitude and phase (by
/// linear propagation); NaN with the reason where the segment is not
/// identifiable or the block not computable.
template <int N, typename Misfit>
void stationResults(const Problem<N, Misfit>& P, const std::vector<JointStation>& st,
                    JointFitResult* R) {
  R->station.resize(st.size());
  for (std::size_t k = 0; k < st.size(); ++k) {
    JointStationFit& f = R->station[k];
    f.a_deg = P.x[k][0];
    f.b_deg = N > 1 ? P.x[k][N - 1] : 0.0;
    f.x.assign(P.x[k].begin(), P.x[k].end());
    const bool ok = !P.cov_ok.empty() && P.cov_ok[k];
    if (!ok) {
      f.covariance_note = P.cov_note.empty() ? "covariance block not computable" : P.cov_note;
      continue;
    }
    const auto& C = P.cov[k];
    f.cov.assign(C.begin(), C.end());
    f.sa_deg = std::sqrt(C[0]);
    if (N > 2) {
      f.sb_deg = std::sqrt(C[N * N - 1]);
      f.rho = C[N - 1] / (f.sa_deg * f.sb_deg);
    } else if (N == 2) {
      f.sb_deg = std::sqrt(C[3]);
      f.rho = C[1] / (f.sa_deg * f.sb_deg);
      setAmplitudeAndPhase(C.data(), &f);
    } else {
      f.amp_deg = std::fabs(f.a_deg);
      f.amp_sd_deg = f.sa_deg;
    }
  }
  for (std::size_t k = 0; k < st.size(); ++k) {
    const std::string& why = R->segment_step[P.run_of[k]].not_identifiable;
    if (why.empty()) continue;
    JointStationFit& f = R->station[k];
    f = JointStationFit();
    f.a_deg = f.b_deg = f.amp_deg = f.phase_deg = NAN;
    f.covariance_note = why;
  }
}

/// The heading-oscillation rows' scatter about the fit as a floor on their
/// sigmas in the covariance (docs/design.md §4.3, "The oscillation rows'
/// scatter"): per run beside SADCP with at least kMinDofOscillationNoise
/// degrees of freedom, *scatter = chi^2 / (m - p_eff) of its rows at the
/// solution (no loss; m its rows, p_eff theirs at the current covariance),
/// at the evidence's factor; where it exceeds 1 the rows' sigmas are
/// widened by its root for the covariance blocks (statistics() again at the
/// same x), the estimates staying those of the evidence's factor.
/// *cov_scale: the factor on the stated sigmas the covariance used.
template <int N, typename Misfit>
void floorOscillationScatter(Problem<N, Misfit>* P, const std::vector<double>& osc_scale,
                             std::vector<double>* scatter, std::vector<double>* cov_scale) {
  if (P->noiseOnOscillation()) return;  // there the fitted noise level is theirs
  std::vector<double> chi2, peff;
  std::vector<int> rows;
  P->oscillationScatter(&chi2, &peff, &rows);
  bool widened = false;
  for (std::size_t r = 0; r < P->runs.size(); ++r) {
    const double dof = rows[r] - peff[r];
    if (dof < kMinDofOscillationNoise) continue;
    (*scatter)[r] = chi2[r] / dof;
    if ((*scatter)[r] <= 1) continue;
    (*cov_scale)[r] = osc_scale[r] * std::sqrt((*scatter)[r]);
    widened = true;
  }
  if (!widened) return;
  P->setOscillationScales(*cov_scale);
  P->statistics(true);
  P->setOscillationScales(osc_scale);
}

template <int N, typename Misfit>
JointFitResult fitJoint(const std::vector<JointStation>& st, const JointFitSettings& s) {
  silenceCeresLogging();
  std::string invalid;
  if (!s.IsValid(&invalid)) throw std::invalid_argument("JointFitSettings: " + invalid);
  const auto t0 = std::chrono::steady_clock::now();
  JointFitResult R;
  const std::vector<std::array<double, N>> start = startingPoint<N, Misfit>(st, s);
  Problem<N, Misfit> P(st, s);
  if (st.empty()) {
    R.converged = true;
    R.termination = "no stations";
    return R;
  }
  std::vector<double> q_run(P.runs.size(), s.q_deg);
  P.build(q_run, start);
  double noise = s.scale_by_noise ? initialNoiseLevel(&P, s) : 1.0;
  typename Problem<N, Misfit>::Evidence ev;
  std::vector<double> osc_scale(P.runs.size(), 1.0);
  if (s.auto_q && !s.q_candidates_deg.empty())
    ev = stepsByEvidence(&P, s, &noise, &q_run, &osc_scale);
  const auto t_solve = std::chrono::steady_clock::now();
  P.solve();
  R.seconds_solve = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_solve).count();
  P.statistics(true);
  std::vector<double> scatter(P.runs.size(), NAN), cov_scale = osc_scale;
  if (s.oscillation_scatter_floor) floorOscillationScatter(&P, osc_scale, &scatter, &cov_scale);
  if (s.auto_q && ev.evaluated()) marginaliseOverQ(ev, &P, &R);
  if (s.scale_by_noise && P.m_noise > 0) studentise(&P);
  R.seconds_covariance = P.seconds_covariance;
  R.q_deg = q_run.empty() ? s.q_deg : q_run[0];
  R.noise_scale = noise;  // before segmentSteps: the first-order sigma scales by it
  segmentSteps(P, st, q_run, osc_scale, ev, &R);
  for (std::size_t r = 0; r < R.segment_step.size() && r < scatter.size(); ++r) {
    R.segment_step[r].oscillation_scatter = scatter[r];
    R.segment_step[r].oscillation_covariance_factor = cov_scale[r];
  }
  if (s.auto_q) R.q_curve_deg = s.q_candidates_deg;
  R.iterations = static_cast<int>(P.summary.iterations.size());
  R.initial_cost = P.summary.initial_cost;
  R.final_cost = P.summary.final_cost;
  R.converged = P.summary.termination_type == ceres::CONVERGENCE;
  R.termination = std::string(ceres::TerminationTypeToString(P.summary.termination_type)) +
                  ": " + P.summary.message;
  R.effective_parameters = P.p_eff;
  driftResults(P, &R);
  R.covariance_method = P.method + (R.covariance_method.empty() ? "" : ", " + R.covariance_method);
  if (P.studentised != 1)
    R.covariance_method += ", x " + std::to_string(P.studentised).substr(0, 6) +
                           " for the fitted noise level (F quantile)";
  R.data_residuals = P.m_data;
  stationResults(P, st, &R);
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

}  // namespace

bool jointFitUsable(const JointStation& s, std::string* reason) {
  // a station without SADCP is usable: its LADCP-only evidence and the
  // prior carry it (docs/design.md §14)
  for (const auto* c : s.casts) {
    const Complex v = c->evaluateSinusoid(s.start_a_deg, s.start_b_deg);
    if (!std::isfinite(v.real()) || !std::isfinite(v.imag()) || !std::isfinite(c->sadcp.real()) ||
        !std::isfinite(c->sadcp.imag()) || !(c->sadcp_sigma > 0)) {
      if (reason)
        *reason = std::string("non-finite misfit or sigma in the ") + windowName(c->window) +
                  " cast";
      return false;
    }
  }
  return true;
}

void setAmplitudeAndPhase(const double C[4], JointStationFit* f) {
  const double A = std::hypot(f->a_deg, f->b_deg);
  f->amp_deg = A;
  f->phase_deg = wrap360(std::atan2(f->b_deg, f->a_deg) * kRadToDeg);
  if (!(A > 0)) {
    f->amp_sd_deg = std::sqrt(0.5 * (C[0] + C[3]));
    f->phase_sd_deg = NAN;
    f->covariance_note = "amplitude zero: phase undefined";
    return;
  }
  const double ga[2] = {f->a_deg / A, f->b_deg / A};
  const double gp[2] = {-f->b_deg / (A * A), f->a_deg / (A * A)};
  auto quad = [&](const double* g) {
    return g[0] * g[0] * C[0] + 2 * g[0] * g[1] * C[1] + g[1] * g[1] * C[3];
  };
  f->amp_sd_deg = std::sqrt(quad(ga));
  f->phase_sd_deg = std::sqrt(quad(gp)) * kRadToDeg;
  if (!(f->amp_sd_deg < A)) {
    // linear propagation is meaningless when the amplitude is within its
    // own uncertainty: the phase is undetermined
    f->phase_sd_deg = NAN;
    f->covariance_note = "amplitude within its uncertainty: phase undetermined";
  }
}

JointFitResult fitJointSinusoid(const std::vector<JointStation>& stations,
                                const JointFitSettings& settings) {
  return fitJoint<2, StationMisfit>(stations, settings);
}

JointFitResult fitJointConstant(const std::vector<JointStation>& stations,
                                const JointFitSettings& settings) {
  return fitJoint<1, ConstantMisfit>(stations, settings);
}

namespace {

/// A segment whose walk ended with a station's field at the edge of the
/// model's domain (kFieldDomainEdge) is not identifiable: the SADCP
/// comparison pulled the field as far as a spurious field can turn the
/// compass, the local covariance there is pinned by one reading (its
/// ellipse collapses to a line; the 18-station kn9710, seed 1052: the truth
/// at d^2 4e5), and the walk carries that to the segment's other stations.
/// Its stations' fields and the segment's drift become NaN, with the note.
void fieldsAtTheDomainEdge(const std::vector<HardIronWalkStation>& st, HardIronWalkResult* R) {
  for (JointSegmentStep& g : R->segment_step) {
    if (!g.not_identifiable.empty()) continue;
    FieldEdgeCount edge;
    for (std::size_t k = 0; k < st.size() && k < R->station.size(); ++k) {
      const HardIronWalkStationFit& f = R->station[k];
      if (st[k].segment != g.segment || !std::isfinite(f.bf_nT) || !std::isfinite(f.br_nT)) continue;
      edge.add(headingsOf(st[k].casts, st[k].headings)->readings, f.bf_nT, f.br_nT, st[k].H_nT);
    }
    if (edge.at_edge == 0) continue;
    g.not_identifiable = edge.note();
    for (std::size_t k = 0; k < st.size() && k < R->station.size(); ++k) {
      if (st[k].segment != g.segment) continue;
      HardIronWalkStationFit& f = R->station[k];  // (its end_* stay where the solve ended)
      f.bf_nT = f.br_nT = f.bf_sd_nT = f.br_sd_nT = f.rho = NAN;
      f.note = g.not_identifiable;
    }
    for (HardIronWalkDrift& d : R->drift)
      if (d.segment == g.segment) d = {d.segment, NAN, NAN, NAN, NAN, NAN};
  }
}

}  // namespace

HardIronWalkResult fitHardIronWalk(const std::vector<HardIronWalkStation>& stations,
                                   const HardIronWalkSettings& w) {
  std::string invalid;
  if (!w.IsValid(&invalid)) throw std::invalid_argument("HardIronWalkSettings: " + invalid);
  // the joint fit's machinery with the field (b_f, b_r) in its (a, b) slots
  JointFitSettings s;
  s.loss = w.loss;
  s.loss_scale_cm_s = w.loss_scale_cm_s;
  s.auto_q = w.walk_auto;
  s.q_deg = w.walk_auto ? w.walk_candidates_nT.front() : w.walk_nT_per_sqrt_day;
  s.q_candidates_deg = w.walk_candidates_nT;
  s.step = w.step;
  s.zero_prior_deg = w.zero_prior_nT;
  s.start = JointStart::kGrid;  // the stations' start fields ...
  s.noise_from_start = false;   // ... which are not per-station optima
  s.max_iterations = w.max_iterations;
  s.function_tolerance = w.function_tolerance;
  s.scale_by_noise = w.scale_by_noise;
  s.covariance = w.covariance;
  s.heading_oscillation = w.heading_oscillation;  // through the field's first harmonic
  s.oscillation_sigma_factors = w.oscillation_sigma_factors;
  s.oscillation_scatter_floor = w.oscillation_scatter_floor;
  s.drift_prior = w.drift_nT_per_day;
  std::vector<JointStation> js(stations.size());
  for (std::size_t k = 0; k < stations.size(); ++k) {
    const HardIronWalkStation& h = stations[k];
    if (!(h.H_nT > 0))
      throw std::invalid_argument("fitHardIronWalk: station " + std::to_string(k) + " has no H");
    js[k].segment = h.segment;
    js[k].time_days = h.time_days;
    js[k].casts = h.casts;
    js[k].headings = h.headings;
    js[k].H_nT = h.H_nT;
    js[k].start_a_deg = h.start_bf_nT;
    js[k].start_b_deg = h.start_br_nT;
    js[k].has_oscillation = h.has_oscillation;
    js[k].osc_a_deg = h.osc_a_deg;
    js[k].osc_b_deg = h.osc_b_deg;
    for (int i = 0; i < 3; ++i) js[k].osc_info[i] = h.osc_info[i];
  }
  const JointFitResult J = fitJoint<2, HardIronStationMisfit>(js, s);
  HardIronWalkResult R;
  for (const JointStationFit& f : J.station)
    R.station.push_back({f.a_deg, f.b_deg, f.sa_deg, f.sb_deg, f.rho, f.covariance_note,
                         f.a_deg, f.b_deg});
  for (const JointDrift& d : J.drift)
    R.drift.push_back({d.segment, d.value[0], d.value[1], d.sd[0], d.sd[1], d.rho});
  R.converged = J.converged;
  R.termination = J.termination;
  R.iterations = J.iterations;
  R.noise_scale = J.noise_scale;
  R.walk_nT_per_sqrt_day = J.q_deg;
  R.walk_curve_nT = J.q_curve_deg;
  R.segment_step = J.segment_step;
  if (w.edge_not_identifiable) fieldsAtTheDomainEdge(stations, &R);
  R.seconds = J.seconds;
  return R;
}

JointFitResult fitJointDeviationCard(const std::vector<JointStation>& stations,
                                     const JointFitSettings& settings) {
  return fitJoint<5, DeviationCardStationMisfit>(stations, settings);
}

}  // namespace compasscal
