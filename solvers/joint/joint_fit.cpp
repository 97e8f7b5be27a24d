// The only translation unit of the joint fit that includes Ceres.
#include "compasscal/solvers/joint_fit.h"

#include "compasscal/solvers/hard_iron_walk.h"

#include "ceres_loss.h"
#include "hard_iron_rotation.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>

#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <stdexcept>
#include <unordered_map>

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

/// Station misfit: for each virtual cast v,
///   r_v = (V_v(a, b) - S_v) / (s * sigma_v)      (2 residuals: u, v)
/// with V_v from the Fourier moments (no per-ensemble loop).  Parameters in
/// degrees.
struct StationMisfit : CastsMisfit {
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

/// Hard-iron misfit with the station's own field (b_f, b_r) in nT, every
/// contributing ensemble rotated exactly (hard_iron_rotation.h).
struct HardIronStationMisfit : HardIronMisfitCore {
  void setup(const JointStation& s, double noise) { init(s.casts, s.H_nT, noise); }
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

/// The heading-oscillation evidence: r = L^T (x - x_osc) with L L^T = the
/// information matrix (Cholesky), x in degrees.
struct OscillationEvidence {
  double xa, xb, l11, l21, l22;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const T da = x[0] - xa, db = x[1] - xb;
    r[0] = l11 * da + l21 * db;
    r[1] = l22 * db;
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

/// The Ceres problem of one prior strength q, built once: the noise scale
/// enters through the data functors and the robust losses, which setNoise
/// updates in place, so the noise-level statistics, the final solve and the
/// covariances share one problem (no second construction).
template <int N, typename Misfit>
struct Problem {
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
  std::vector<std::array<double, N * N>> cov;  // covariance blocks at the current noise
  std::vector<bool> cov_ok;
  std::string cov_note;
  std::string method;         // how the covariance was computed
  double seconds_covariance = 0;

  Problem(const std::vector<JointStation>& stations, const JointFitSettings& settings)
      : st(stations), s(settings) {}

  /// Build the problem for prior strength q at noise scale 1, starting at start.
  void build(double q, const std::vector<std::array<double, N>>& start) {
    x = start;
    ceres::Problem::Options po;
    problem = std::make_unique<ceres::Problem>(po);
    misfits.assign(st.size(), nullptr);
    losses.assign(st.size(), nullptr);
    data_blocks.assign(st.size(), nullptr);
    other_blocks.clear();
    drift.clear();
    drift_segment.clear();
    m_data = 0;
    // one zero-prior cost function shared by every station (Ceres counts
    // the references)
    auto* zero = new ceres::AutoDiffCostFunction<ZeroPrior<N>, N, N>(
        new ZeroPrior<N>{1.0 / s.zero_prior_deg});
    std::unordered_map<double, ceres::CostFunction*> walks;
    for (std::size_t k = 0; k < st.size(); ++k) {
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
      const bool chained = k > 0 && st[k].segment == st[k - 1].segment;
      // the zero prior: in the walk's block when the station is chained to
      // the previous one, else on its own
      if (!chained) other_blocks.push_back(problem->AddResidualBlock(zero, nullptr, x[k].data()));
      if (N == 2 && s.heading_oscillation && st[k].has_oscillation) {
        const double* I = st[k].osc_info;
        const double l11 = std::sqrt(I[0]);
        const double l21 = I[1] / l11;
        const double l22 = std::sqrt(std::max(I[2] - l21 * l21, 0.0));
        if (std::isfinite(l11) && l11 > 0 && std::isfinite(l22) && l22 > 0)
          other_blocks.push_back(problem->AddResidualBlock(
              new ceres::AutoDiffCostFunction<OscillationEvidence, 2, N>(new OscillationEvidence{
                  st[k].osc_a_deg, st[k].osc_b_deg, l11, l21, l22}),
              // robust: a station whose flow turned with the package
              // (kiting while turning) gives confident but wrong evidence
              new ceres::CauchyLoss(2.0), x[k].data()));
      }
      if (chained) {
        const double dt = s.step == WalkStep::kStation ? 1.0
                                        : std::max(1e-3, st[k].time_days - st[k - 1].time_days);
        const double w = 1.0 / (q * std::sqrt(dt));
        if (s.drift_prior > 0) {
          other_blocks.push_back(problem->AddResidualBlock(
              new ceres::AutoDiffCostFunction<DriftingWalkPrior<N>, 2 * N, N, N, N>(
                  new DriftingWalkPrior<N>{w, dt, 1.0 / s.zero_prior_deg}),
              nullptr, x[k - 1].data(), x[k].data(), driftOf(st[k].segment)));
        } else {
          // pairs with the same weight share one cost function
          ceres::CostFunction*& walk = walks[w];
          if (!walk)
            walk = new ceres::AutoDiffCostFunction<RandomWalkPrior<N>, 2 * N, N, N>(
                new RandomWalkPrior<N>{w, 1.0 / s.zero_prior_deg});
          other_blocks.push_back(
              problem->AddResidualBlock(walk, nullptr, x[k - 1].data(), x[k].data()));
        }
      }
    }
  }

  /// Rescale every sigma_v by noise (and the robust losses with it).
  void setNoise(double noise) {
    for (std::size_t k = 0; k < st.size(); ++k) {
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
      r.resize(2 * st[k].casts.size());
      (*misfits[k])(x[k].data(), r.data());
      for (double e : r) data_chi2 += e * e;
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
    eo.residual_blocks = data_blocks;
    eo.residual_blocks.insert(eo.residual_blocks.end(), other_blocks.begin(), other_blocks.end());
    ceres::CRSMatrix J;
    problem->Evaluate(eo, nullptr, nullptr, nullptr, &J);
    const bool use_ceres = final_cov && s.covariance == CovarianceMethod::kCeres;
    if (use_ceres) covarianceByCeres();
    else covarianceByTridiagonal(J);
    seconds_covariance =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // p_eff = trace(J_d C J_d^T) over the data rows
    p_eff = 0;
    for (int r = 0; r < m_data; ++r) {
      const int p0 = J.rows[r], p1 = J.rows[r + 1];
      if (p1 == p0) continue;
      const int k = J.cols[p0] / N;
      if (!cov_ok[k]) continue;
      for (int p = p0; p < p1; ++p)
        for (int q = p0; q < p1; ++q)
          p_eff += J.values[p] * cov[k][(J.cols[p] % N) * N + J.cols[q] % N] * J.values[q];
    }
  }

 private:
  std::unique_ptr<ceres::Problem> problem;
  std::vector<Misfit*> misfits;                   // owned by their cost functions
  std::vector<ceres::LossFunctionWrapper*> losses;  // owned by the problem
  std::vector<ceres::ResidualBlockId> data_blocks, other_blocks;

  /// The drift block of a segment, created (at zero, with its weak prior) on
  /// first use.
  double* driftOf(int segment) {
    for (std::size_t j = 0; j < drift_segment.size(); ++j)
      if (drift_segment[j] == segment) return drift[j].data();
    drift_segment.push_back(segment);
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
    if (!covariance.Compute(blocks, problem.get())) {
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
  /// the loss applied, as ceres::Covariance does) is block tridiagonal, and
  /// the diagonal blocks of its inverse follow from a forward elimination and
  /// a backward sweep (the Rauch-Tung-Striebel recursion).  With drift
  /// blocks g (columns after the stations) the Hessian is that tridiagonal T
  /// bordered by B = H_xg and G = H_gg: then cov(g) = (G - B^T T^-1 B)^-1 and
  /// cov(x_k) = (T^-1)_kk + W_k cov(g) W_k^T with W = T^-1 B, solved by the
  /// same elimination.  Still O(n) per drift column.
  void covarianceByTridiagonal(const ceres::CRSMatrix& J) {
    method = drift.empty() ? "block-tridiagonal inverse of J^T J"
                           : "block-tridiagonal inverse of J^T J, bordered by the drifts";
    using MN = Eigen::Matrix<double, N, N>;
    using Border = Eigen::Matrix<double, N, Eigen::Dynamic>;
    const std::size_t n = st.size();
    const int nx = static_cast<int>(n) * N;
    const int m = static_cast<int>(drift.size()) * N;  // border columns
    std::vector<MN> D(n, MN::Zero()), U(n, MN::Zero());  // U[k] = H_{k,k+1}
    std::vector<Border> B(m > 0 ? n : 0, Border::Zero(N, m));  // H_{x_k, g}
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(m, m);
    for (int r = 0; r < J.num_rows; ++r) {
      for (int p = J.rows[r]; p < J.rows[r + 1]; ++p)
        for (int q = J.rows[r]; q < J.rows[r + 1]; ++q) {
          const int ci = J.cols[p], cj = J.cols[q];
          const double v = J.values[p] * J.values[q];
          if (ci < nx && cj < nx) {
            const int ki = ci / N, kj = cj / N;
            if (ki == kj) D[ki](ci % N, cj % N) += v;
            else if (kj == ki + 1) U[ki](ci % N, cj % N) += v;
          } else if (ci < nx) {
            B[ci / N](ci % N, cj - nx) += v;
          } else if (cj >= nx) {
            G(ci - nx, cj - nx) += v;
          }
        }
    }
    // forward: S_k = D_k - U_{k-1}^T S_{k-1}^{-1} U_{k-1}, and the border
    // Y_k = B_k - U_{k-1}^T S_{k-1}^{-1} Y_{k-1}
    std::vector<MN> Sinv(n);
    std::vector<Border> Y(m > 0 ? n : 0);
    for (std::size_t k = 0; k < n; ++k) {
      MN S = D[k];
      if (k > 0) S -= U[k - 1].transpose() * Sinv[k - 1] * U[k - 1];
      const double det = S.determinant();
      if (!(std::isfinite(det) && det > 0)) {
        cov_note = "Hessian singular at station block " + std::to_string(k);
        return;
      }
      Sinv[k] = S.inverse();  // closed form for 1x1 and 2x2
      if (m > 0) {
        Y[k] = B[k];
        if (k > 0) Y[k] -= U[k - 1].transpose() * (Sinv[k - 1] * Y[k - 1]);
      }
    }
    // the border: W = T^-1 B backwards, then cov(g) = (G - B^T W)^-1
    Eigen::MatrixXd cov_g;
    std::vector<Border> W(m > 0 ? n : 0);
    if (m > 0) {
      for (std::size_t kk = n; kk-- > 0;) {
        W[kk] = kk + 1 < n ? Border(Sinv[kk] * (Y[kk] - U[kk] * W[kk + 1]))
                           : Border(Sinv[kk] * Y[kk]);
      }
      Eigen::MatrixXd Sg = G;
      for (std::size_t k = 0; k < n; ++k) Sg -= B[k].transpose() * W[k];
      Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (Sg + Sg.transpose()));
      if (llt.info() != Eigen::Success) {
        cov_note = "Hessian singular in the drift of the random walk";
        return;
      }
      cov_g = llt.solve(Eigen::MatrixXd::Identity(m, m));
      for (std::size_t j = 0; j < drift.size(); ++j) {
        bool finite = true;
        for (int a = 0; a < N; ++a)
          for (int b = 0; b < N; ++b) {
            drift_cov[j][a * N + b] = cov_g(j * N + a, j * N + b);
            finite &= std::isfinite(cov_g(j * N + a, j * N + b));
          }
        drift_cov_ok[j] = finite;
      }
    }
    // backward: Sigma_n = S_n^{-1};
    // Sigma_k = S_k^{-1} + S_k^{-1} U_k Sigma_{k+1} U_k^T S_k^{-1}
    // (of T alone), then + W_k cov(g) W_k^T
    MN next = Sinv[n - 1];
    for (std::size_t kk = n; kk-- > 0;) {
      MN sig = Sinv[kk];
      if (kk + 1 < n) sig += Sinv[kk] * U[kk] * next * U[kk].transpose() * Sinv[kk];
      next = sig;
      if (m > 0) sig += W[kk] * cov_g * W[kk].transpose();
      bool finite = true;
      for (int a = 0; a < N; ++a)
        for (int b = 0; b < N; ++b) {
          cov[kk][a * N + b] = sig(a, b);
          finite &= std::isfinite(sig(a, b));
        }
      cov_ok[kk] = finite;
    }
  }
};

template <int N, typename Misfit>
JointFitResult fitJoint(const std::vector<JointStation>& st, const JointFitSettings& s) {
  std::string invalid;
  if (!s.IsValid(&invalid)) throw std::invalid_argument("JointFitSettings: " + invalid);
  const auto t0 = std::chrono::steady_clock::now();
  JointFitResult R;
  std::vector<std::array<double, N>> start(st.size());
  for (std::size_t k = 0; k < st.size(); ++k) {
    start[k].fill(0.0);
    if (s.start == JointStart::kGrid) {
      start[k][0] = st[k].start_a_deg;
      if (N > 1) start[k][N - 1] = st[k].start_b_deg;
    }
  }
  Problem<N, Misfit> P(st, s);
  if (st.empty()) {
    R.converged = true;
    R.termination = "no stations";
    return R;
  }
  // noise scale s^2 = chi2/(m - p_eff) with sigma_v as given, then the final
  // solve with sigma_v * s (the covariances are those of that problem).
  // Starting from the grid (near a minimum of the same misfits) the
  // statistics are taken at the start; from zero, after a rough solve.
  auto noiseLevel = [&]() {
    const double dof = std::max(1.0, P.m_data - P.p_eff);
    return std::sqrt(std::max(P.data_chi2 / dof, 1e-6));
  };
  double q = s.q_deg, noise = 1;
  if (s.auto_q) {
    double best = INFINITY;
    for (double qc : s.q_candidates_deg) {
      P.build(qc, start);
      P.solve();
      P.statistics(false);
      const double dof = P.m_data - P.p_eff;
      const double gcv = dof > 0 ? P.m_data * P.data_chi2 / (dof * dof) : INFINITY;
      R.q_curve_deg.push_back(qc);
      R.gcv_curve.push_back(gcv);
      if (gcv < best) {
        best = gcv;
        q = qc;
      }
    }
  }
  P.build(q, start);
  if (s.scale_by_noise) {
    if (!(s.start == JointStart::kGrid && s.noise_from_start)) P.solve(/*rough=*/true);
    P.statistics(false);
    noise = noiseLevel();
    P.setNoise(noise);
  }
  const auto t_solve = std::chrono::steady_clock::now();
  P.solve();
  R.seconds_solve = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_solve).count();
  P.statistics(true);
  R.seconds_covariance = P.seconds_covariance;
  R.q_deg = q;
  R.noise_scale = noise;
  R.iterations = static_cast<int>(P.summary.iterations.size());
  R.initial_cost = P.summary.initial_cost;
  R.final_cost = P.summary.final_cost;
  R.converged = P.summary.termination_type == ceres::CONVERGENCE;
  R.termination = std::string(ceres::TerminationTypeToString(P.summary.termination_type)) +
                  ": " + P.summary.message;
  R.effective_parameters = P.p_eff;
  for (std::size_t j = 0; j < P.drift.size(); ++j) {
    JointDrift d;
    d.segment = P.drift_segment[j];
    for (int a = 0; a < N && a < 2; ++a) d.value[a] = P.drift[j][a];
    if (P.drift_cov_ok[j]) {
      const auto& C = P.drift_cov[j];
      d.sd[0] = std::sqrt(C[0]);
      if (N > 1) {
        d.sd[1] = std::sqrt(C[N * N - 1]);
        d.rho = C[1] / (d.sd[0] * d.sd[1]);
      }
    }
    R.drift.push_back(d);
  }
  R.covariance_method = P.method;
  R.data_residuals = P.m_data;
  R.station.resize(st.size());
  for (std::size_t k = 0; k < st.size(); ++k) {
    JointStationFit& f = R.station[k];
    f.a_deg = P.x[k][0];
    f.b_deg = N > 1 ? P.x[k][N - 1] : 0.0;
    const bool ok = !P.cov_ok.empty() && P.cov_ok[k];
    if (!ok) {
      f.covariance_note = P.cov_note.empty() ? "covariance block not computable" : P.cov_note;
      continue;
    }
    const auto& C = P.cov[k];
    f.sa_deg = std::sqrt(C[0]);
    if (N > 1) {
      f.sb_deg = std::sqrt(C[3]);
      f.rho = C[1] / (f.sa_deg * f.sb_deg);
      // amplitude and phase by linear propagation
      const double A = std::hypot(f.a_deg, f.b_deg);
      f.amp_deg = A;
      f.phase_deg = wrap360(std::atan2(f.b_deg, f.a_deg) * kRadToDeg);
      if (A > 0) {
        const double ga[2] = {f.a_deg / A, f.b_deg / A};
        const double gp[2] = {-f.b_deg / (A * A), f.a_deg / (A * A)};
        auto quad = [&](const double* g) {
          return g[0] * g[0] * C[0] + 2 * g[0] * g[1] * C[1] + g[1] * g[1] * C[3];
        };
        f.amp_sd_deg = std::sqrt(quad(ga));
        f.phase_sd_deg = std::sqrt(quad(gp)) * kRadToDeg;
        if (!(f.amp_sd_deg < A)) {
          // linear propagation is meaningless when the amplitude is within
          // its own uncertainty: the phase is undetermined
          f.phase_sd_deg = NAN;
          f.covariance_note = "amplitude within its uncertainty: phase undetermined";
        }
      } else {
        f.amp_sd_deg = std::sqrt(0.5 * (C[0] + C[3]));
        f.phase_sd_deg = NAN;
        f.covariance_note = "amplitude zero: phase undefined";
      }
    } else {
      f.amp_deg = std::fabs(f.a_deg);
      f.amp_sd_deg = f.sa_deg;
    }
  }
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

}  // namespace

bool jointFitUsable(const JointStation& s, std::string* reason) {
  if (s.casts.empty()) {
    if (reason) *reason = "no usable virtual cast";
    return false;
  }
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

JointFitResult fitJointSinusoid(const std::vector<JointStation>& stations,
                                const JointFitSettings& settings) {
  return fitJoint<2, StationMisfit>(stations, settings);
}

JointFitResult fitJointConstant(const std::vector<JointStation>& stations,
                                const JointFitSettings& settings) {
  return fitJoint<1, ConstantMisfit>(stations, settings);
}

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
  s.heading_oscillation = false;  // its evidence is in degrees of (a, b)
  s.drift_prior = w.drift_nT_per_day;
  std::vector<JointStation> js(stations.size());
  for (std::size_t k = 0; k < stations.size(); ++k) {
    const HardIronWalkStation& h = stations[k];
    if (!(h.H_nT > 0))
      throw std::invalid_argument("fitHardIronWalk: station " + std::to_string(k) + " has no H");
    js[k].segment = h.segment;
    js[k].time_days = h.time_days;
    js[k].casts = h.casts;
    js[k].H_nT = h.H_nT;
    js[k].start_a_deg = h.start_bf_nT;
    js[k].start_b_deg = h.start_br_nT;
  }
  const JointFitResult J = fitJoint<2, HardIronStationMisfit>(js, s);
  HardIronWalkResult R;
  for (const JointStationFit& f : J.station)
    R.station.push_back({f.a_deg, f.b_deg, f.sa_deg, f.sb_deg, f.rho, f.covariance_note});
  for (const JointDrift& d : J.drift)
    R.drift.push_back({d.segment, d.value[0], d.value[1], d.sd[0], d.sd[1], d.rho});
  R.converged = J.converged;
  R.termination = J.termination;
  R.iterations = J.iterations;
  R.noise_scale = J.noise_scale;
  R.walk_nT_per_sqrt_day = J.q_deg;
  R.walk_curve_nT = J.q_curve_deg;
  R.gcv_curve = J.gcv_curve;
  R.seconds = J.seconds;
  return R;
}

}  // namespace compasscal
