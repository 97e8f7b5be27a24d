// The dual-head fit (docs/design.md §14): one Ceres translation unit.
#include "compasscal/solvers/dual_head_fit.h"

#include "fit_diagnostics.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <chrono>
#include <stdexcept>
#include <cmath>
#include <memory>
#include <numeric>

namespace compasscal {

namespace {

/// One virtual cast split by head: the down head's moments with the drift,
/// the up head's without.
struct HeadMoments {
  std::vector<Complex> m[2];
  Complex drift, sadcp;
  double sigma = 1;
};

/// SADCP comparison with per-head models:
///   r_v = (D_v + sum_h sum_j exp(-i C_h(θ_j)) c_vj - S_v) / (s σ_v)
/// evaluated through each head's Fourier moments (Jacobi-Anger, exact for the
/// sinusoid); parameters (a, b) of each head in degrees.
struct TwoHeadMisfit {
  std::vector<HeadMoments> casts;
  double inv_scale = 1;
  template <typename T>
  bool operator()(const T* down, const T* up, T* r) const {
    const T* x[2] = {down, up};
    SinusoidBasis<T> basis[2];
    for (int h = 0; h < 2; ++h) {
      const T a = x[h][0] * kDegToRad, b = x[h][1] * kDegToRad;
      int order, terms;
      const double s = scalar(a) * scalar(a) + scalar(b) * scalar(b);
      sinusoidSeriesLength(s, &order, &terms);
      basis[h].build(a, b, order, terms);
    }
    for (std::size_t v = 0; v < casts.size(); ++v) {
      const HeadMoments& c = casts[v];
      T re0, im0, re1, im1;
      basis[0].apply(c.m[0].data(), kMomentOrder, c.drift, &re0, &im0);
      basis[1].apply(c.m[1].data(), kMomentOrder, Complex(0, 0), &re1, &im1);
      const double w = inv_scale / c.sigma;
      r[2 * v] = (re0 + re1 - c.sadcp.real()) * w;
      r[2 * v + 1] = (im0 + im1 - c.sadcp.imag()) * w;
    }
    return true;
  }
  static double scalar(double v) { return v; }
  template <int N>
  static double scalar(const ceres::Jet<double, N>& v) { return v.a; }
};

/// One bin of the compass comparison:
///   r = (d - mu - C_0(θ0) + C_1(θ0 + mu)) / (s_c σ)
/// with the bin means <cos θ0>, <sin θ0> (exact for the sinusoid).  The up
/// head's error is taken at θ0 + mu rather than at its measured heading
/// θ1 = θ0 + mu + C_0 - C_1: the difference is of second order in C, and at
/// first order the comparison then pins exactly x_0 - R(mu) x_1 (what it
/// physically can) instead of lending second-order curvature (model error
/// where the model is only a sinusoid) confidence about the rest.  The
/// second-order term C_1(θ1) - C_1(θ0 + mu) enters as a known offset,
/// evaluated at the previous solution (setOffset), so that it biases
/// neither mu nor (a, b) and adds no information:
///   r = (d - mu - C_0(θ0) + C_1(θ0 + mu) + offset) / (s_c σ)
struct ComparisonBin {
  double d, c0, s0, c1_measured, s1_measured, inv_sigma;
  double inv_scale = 1;
  double offset = 0;
  template <typename T>
  bool operator()(const T* down, const T* up, const T* mu, T* r) const {
    using std::cos;
    using std::sin;
    const T cm = cos(mu[0] * kDegToRad), sm = sin(mu[0] * kDegToRad);
    const T c1 = c0 * cm - s0 * sm, s1 = s0 * cm + c0 * sm;  // <cos/sin(θ0 + mu)>
    r[0] = (d - mu[0] - (down[0] * c0 + down[1] * s0) + (up[0] * c1 + up[1] * s1) + offset) *
           (inv_sigma * inv_scale);
    return true;
  }
  /// offset = C_1(θ1) - C_1(θ0 + mu) at the up head's (a, b) and mu given.
  void setOffset(const double* up, double mu) {
    const double cm = std::cos(mu * kDegToRad), sm = std::sin(mu * kDegToRad);
    const double c1 = c0 * cm - s0 * sm, s1 = s0 * cm + c0 * sm;
    offset = up[0] * (c1_measured - c1) + up[1] * (s1_measured - s1);
  }
};

/// A Gaussian piece of evidence about one head: r = L^T (x - x0), L L^T = I.
struct HeadGaussian {
  double xa, xb, l11, l21, l22;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const T da = x[0] - xa, db = x[1] - xb;
    r[0] = l11 * da + l21 * db;
    r[1] = l22 * db;
    return true;
  }
};

/// Random walk of one head between consecutive stations, with the zero
/// prior of the later one: r = ((x1 - x0)/(q sqrt dt), x1/σ_0).
struct HeadWalk {
  double inv_sigma, inv_sigma0;
  template <typename T>
  bool operator()(const T* x0, const T* x1, T* r) const {
    for (int i = 0; i < 2; ++i) {
      r[i] = (x1[i] - x0[i]) * inv_sigma;
      r[2 + i] = x1[i] * inv_sigma0;
    }
    return true;
  }
};

struct HeadZero {
  double inv_sigma0;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = x[0] * inv_sigma0;
    r[1] = x[1] * inv_sigma0;
    return true;
  }
};

ceres::LossFunction* sadcpLoss(const JointFitSettings& s, double sigma_ms) {
  const double a = (s.loss_scale_cm_s / 100.0) / sigma_ms;
  if (s.loss == RobustLoss::kHuber) return new ceres::HuberLoss(a);
  if (s.loss == RobustLoss::kCauchy) return new ceres::CauchyLoss(a);
  return nullptr;
}

/// The index of a segment walk's most probable candidate step.
std::size_t mostProbable(const DualHeadSettings::SegmentWalk& w) {
  return static_cast<std::size_t>(std::max_element(w.weight.begin(), w.weight.end()) -
                                  w.weight.begin());
}

class DualHeadProblem {
 public:
  DualHeadProblem(const std::vector<DualHeadStation>& st, int segments, const DualHeadSettings& s)
      : st_(st), s_(s), x_(st.size()), mu_(std::max(segments, 0), 0.0),
        mu_used_(std::max(segments, 0), false) {}

  void build() {
    problem_ = std::make_unique<ceres::Problem>();
    const JointFitSettings& j = s_.joint;
    startMounting();
    for (std::size_t k = 0; k < st_.size(); ++k) {
      const DualHeadStation& S = st_[k];
      for (int h = 0; h < 2; ++h) {
        x_[k][h][0] = j.start == JointStart::kGrid ? S.start_deg[h][0] : 0.0;
        x_[k][h][1] = j.start == JointStart::kGrid ? S.start_deg[h][1] : 0.0;
      }
      addSadcp(k);
      for (int h = 0; h < 2; ++h) addOscillation(k, h);
      addComparison(k);
      const bool chained = k > 0 && S.segment == st_[k - 1].segment;
      for (int h = 0; h < 2; ++h) {
        if (chained) {
          const double dt = j.step == WalkStep::kStation ? 1.0 : std::max(1e-3, S.time_days - st_[k - 1].time_days);
          auto* w = new HeadWalk{1.0 / (stepOf(S.segment) * std::sqrt(dt)), 1.0 / j.zero_prior_deg};
          walk_f_.push_back({w, S.segment, std::sqrt(dt)});
          problem_->AddResidualBlock(new ceres::AutoDiffCostFunction<HeadWalk, 4, 2, 2>(w), nullptr,
                                     x_[k - 1][h].data(), x_[k][h].data());
        } else {
          problem_->AddResidualBlock(new ceres::AutoDiffCostFunction<HeadZero, 2, 2>(
                                         new HeadZero{1.0 / j.zero_prior_deg}),
                                     nullptr, x_[k][h].data());
        }
      }
    }
  }

  void setScales(double sadcp, double comparison) {
    for (std::size_t i = 0; i < sadcp_f_.size(); ++i) {
      sadcp_f_[i]->inv_scale = 1.0 / sadcp;
      if (sadcp_loss_[i]) sadcp_loss_[i]->Reset(sadcpLoss(s_.joint, sadcp * sadcp_min_sigma_[i]),
                                                ceres::TAKE_OWNERSHIP);
    }
    for (auto* f : comparison_f_) f->inv_scale = 1.0 / comparison;
  }

  /// The walk's step of segment g, deg per sqrt(day): the one set by
  /// setSteps, else the segment's most probable candidate
  /// (DualHeadSettings::segment_walk), else joint.q_deg.
  double stepOf(int g) const {
    if (g >= 0 && g < static_cast<int>(step_.size())) return step_[g];
    return bestStep(s_, g);
  }
  static double bestStep(const DualHeadSettings& s, int g) {
    if (g < 0 || g >= static_cast<int>(s.segment_walk.size())) return s.joint.q_deg;
    return s.segment_walk[g].q_deg[mostProbable(s.segment_walk[g])];
  }
  /// Each segment's step (per segment index; a segment beyond: its best).
  void setSteps(const std::vector<double>& q) {
    step_ = q;
    for (const WalkBlock& b : walk_f_) b.f->inv_sigma = 1.0 / (stepOf(b.segment) * b.sqrt_dt);
  }

  /// The parameters (every station head's (a, b), every mounting) and back.
  std::vector<double> parameters() const {
    std::vector<double> p;
    for (const auto& xs : x_)
      for (const auto& xh : xs) p.insert(p.end(), xh.begin(), xh.end());
    p.insert(p.end(), mu_.begin(), mu_.end());
    return p;
  }
  void setParameters(const std::vector<double>& p) {
    std::size_t i = 0;
    for (auto& xs : x_)
      for (auto& xh : xs)
        for (double& v : xh) v = p[i++];
    for (double& m : mu_) m = p[i++];
  }

  /// The comparison's second-order offsets at the current solution.
  void updateOffsets() {
    for (std::size_t i = 0; i < comparison_f_.size(); ++i) {
      const std::size_t k = comparison_station_[i];
      comparison_f_[i]->setOffset(x_[k][1].data(), mu_[st_[k].segment]);
    }
  }

  void solve(ceres::Solver::Summary* summary) {
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.max_num_iterations = s_.joint.max_iterations;
    so.function_tolerance = s_.joint.function_tolerance;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-2 * s_.joint.function_tolerance;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solve(so, problem_.get(), summary);
  }

  /// Covariance (dense inverse of J^T J, loss applied) and, per group of
  /// data rows (SADCP, comparison), chi^2 without the loss, rows and p_eff.
  struct Stats {
    Eigen::MatrixXd cov;
    bool ok = false;
    std::string note;
    double chi2[2] = {0, 0}, p_eff[2] = {0, 0};
    int rows[2] = {0, 0};
  };
  Stats statistics() {
    Stats S;
    std::vector<double*> params;
    for (auto& xs : x_)
      for (auto& xh : xs) params.push_back(xh.data());
    for (std::size_t g = 0; g < mu_.size(); ++g)
      if (mu_used_[g]) params.push_back(&mu_[g]);
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = params;
    eo.apply_loss_function = true;
    ceres::CRSMatrix J;
    problem_->Evaluate(eo, nullptr, nullptr, nullptr, &J);
    const int n = J.num_cols;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    for (int r = 0; r < J.num_rows; ++r)
      for (int p = J.rows[r]; p < J.rows[r + 1]; ++p)
        for (int q = J.rows[r]; q < J.rows[r + 1]; ++q)
          H(J.cols[p], J.cols[q]) += J.values[p] * J.values[q];
    Eigen::LLT<Eigen::MatrixXd> llt(H);
    if (llt.info() != Eigen::Success) {
      S.note = "Gauss-Newton Hessian not positive definite";
    } else {
      S.cov = llt.solve(Eigen::MatrixXd::Identity(n, n));
      S.ok = S.cov.allFinite();
      if (!S.ok) S.note = "covariance not finite";
    }
    const std::vector<ceres::ResidualBlockId>* groups[2] = {&sadcp_blocks_, &comparison_blocks_};
    for (int g = 0; g < 2; ++g) {
      if (groups[g]->empty()) continue;
      ceres::Problem::EvaluateOptions ge = eo;
      ge.residual_blocks = *groups[g];
      ge.apply_loss_function = false;
      std::vector<double> res;
      problem_->Evaluate(ge, nullptr, &res, nullptr, nullptr);
      for (double e : res) S.chi2[g] += e * e;
      S.rows[g] = static_cast<int>(res.size());
      if (!S.ok) continue;
      ge.apply_loss_function = true;
      ceres::CRSMatrix Jg;
      problem_->Evaluate(ge, nullptr, nullptr, nullptr, &Jg);
      for (int r = 0; r < Jg.num_rows; ++r)
        for (int p = Jg.rows[r]; p < Jg.rows[r + 1]; ++p)
          for (int q = Jg.rows[r]; q < Jg.rows[r + 1]; ++q)
            S.p_eff[g] += Jg.values[p] * S.cov(Jg.cols[p], Jg.cols[q]) * Jg.values[q];
    }
    return S;
  }

  double x(std::size_t k, int h, int i) const { return x_[k][h][i]; }
  double mu(int g) const { return mu_[g]; }
  bool muUsed(int g) const { return mu_used_[g]; }
  /// Column of a station head's first parameter, and of a segment's mounting.
  int column(std::size_t k, int h) const { return static_cast<int>(4 * k + 2 * h); }
  int muColumn(int g) const {
    int c = static_cast<int>(4 * st_.size());
    for (int i = 0; i < g; ++i) c += mu_used_[i];
    return c;
  }

 private:
  /// Each segment's mounting azimuth starts at the circular mean of its
  /// bins' differences; a segment without bins has none.
  void startMounting() {
    std::vector<Complex> sum(mu_.size(), Complex(0, 0));
    for (const auto& S : st_)
      for (const auto& b : S.comparison)
        if (b.pairs >= s_.comparison_min_pairs && S.segment >= 0 &&
            S.segment < static_cast<int>(mu_.size()))
          sum[S.segment] += double(b.pairs) * std::polar(1.0, b.diff_deg * kDegToRad);
    for (std::size_t g = 0; g < mu_.size(); ++g) {
      mu_used_[g] = std::abs(sum[g]) > 0;
      mu_[g] = mu_used_[g] ? std::arg(sum[g]) * kRadToDeg : 0.0;
    }
  }

  void addSadcp(std::size_t k) {
    const DualHeadStation& S = st_[k];
    if (S.casts.empty()) return;
    auto* f = new TwoHeadMisfit;
    double min_sigma = INFINITY;
    for (const VirtualCast* c : S.casts) {
      HeadMoments m;
      m.m[0] = c->headMoments(0);
      m.m[1] = c->headMoments(1);
      m.drift = c->drift;
      m.sadcp = c->sadcp;
      m.sigma = c->sadcp_sigma;
      min_sigma = std::min(min_sigma, m.sigma);
      f->casts.push_back(std::move(m));
    }
    const int nres = 2 * static_cast<int>(S.casts.size());
    ceres::LossFunctionWrapper* loss = nullptr;
    if (s_.joint.loss != RobustLoss::kNone)
      loss = new ceres::LossFunctionWrapper(sadcpLoss(s_.joint, min_sigma), ceres::TAKE_OWNERSHIP);
    sadcp_blocks_.push_back(problem_->AddResidualBlock(
        new ceres::AutoDiffCostFunction<TwoHeadMisfit, ceres::DYNAMIC, 2, 2>(f, nres), loss,
        x_[k][0].data(), x_[k][1].data()));
    sadcp_f_.push_back(f);
    sadcp_loss_.push_back(loss);
    sadcp_min_sigma_.push_back(min_sigma);
  }

  void addOscillation(std::size_t k, int h) {
    const HeadEvidence& e = st_[k].oscillation[h];
    if (!e.ok) return;
    const double l11 = std::sqrt(e.info[0]);
    const double l21 = e.info[1] / l11;
    const double l22 = std::sqrt(std::max(e.info[2] - l21 * l21, 0.0));
    if (!(std::isfinite(l11) && l11 > 0 && std::isfinite(l22) && l22 > 0)) return;
    // the stated sigmas times the segment's factor (its evidence's)
    const int g = st_[k].segment;
    const double f = g >= 0 && g < static_cast<int>(s_.segment_walk.size())
                         ? 1.0 / s_.segment_walk[g].oscillation_sigma_factor
                         : 1.0;
    // Cauchy, as in the single-head fit: a package whose flow turned with it
    // gives confident but wrong evidence
    problem_->AddResidualBlock(new ceres::AutoDiffCostFunction<HeadGaussian, 2, 2>(
                                   new HeadGaussian{e.a_deg, e.b_deg, f * l11, f * l21, f * l22}),
                               new ceres::CauchyLoss(2.0), x_[k][h].data());
  }

  void addComparison(std::size_t k) {
    const DualHeadStation& S = st_[k];
    if (S.segment < 0 || S.segment >= static_cast<int>(mu_.size()) || !mu_used_[S.segment]) return;
    double* mu = &mu_[S.segment];
    for (const CompassPairBin& b : S.comparison) {
      if (b.pairs < s_.comparison_min_pairs) continue;
      const double se = b.diff_sd_deg / std::sqrt(double(b.pairs));
      const double sigma = std::hypot(se, s_.comparison_floor_deg);
      // the bin's difference unwrapped to within 180° of the starting mount
      const double d = *mu + wrap180(b.diff_deg - *mu);
      auto* f = new ComparisonBin{d, b.cos_down, b.sin_down, b.cos_up, b.sin_up, 1.0 / sigma};
      comparison_station_.push_back(k);
      comparison_blocks_.push_back(problem_->AddResidualBlock(
          new ceres::AutoDiffCostFunction<ComparisonBin, 1, 2, 2, 1>(f),
          new ceres::HuberLoss(s_.comparison_loss_sigmas), x_[k][0].data(), x_[k][1].data(), mu));
      comparison_f_.push_back(f);
    }
  }

  const std::vector<DualHeadStation>& st_;
  const DualHeadSettings& s_;
  /// x_[k][h] = (a, b) of head h at station k, deg; sized once (stable addresses)
  std::vector<std::array<std::array<double, 2>, 2>> x_;
  std::vector<double> mu_;
  std::vector<bool> mu_used_;
  std::unique_ptr<ceres::Problem> problem_;
  std::vector<ceres::ResidualBlockId> sadcp_blocks_, comparison_blocks_;
  std::vector<TwoHeadMisfit*> sadcp_f_;            // owned by their cost functions
  std::vector<ceres::LossFunctionWrapper*> sadcp_loss_;
  std::vector<double> sadcp_min_sigma_;
  std::vector<ComparisonBin*> comparison_f_;
  std::vector<std::size_t> comparison_station_;   // station of each bin
  struct WalkBlock {
    HeadWalk* f;  // owned by its cost function
    int segment;
    double sqrt_dt;
  };
  std::vector<WalkBlock> walk_f_;
  std::vector<double> step_;  // set by setSteps (empty: each segment's best)
};

/// s^2 = chi^2/(m - p_eff), 1 without rows or degrees of freedom.
double fittedScale(double chi2, int rows, double p_eff) {
  const double dof = rows - p_eff;
  if (rows == 0 || !(dof > 0.5)) return 1.0;
  return std::sqrt(std::max(chi2 / dof, 1e-6));
}

/// Station k's head h block of a covariance.
Eigen::Matrix2d headBlock(const DualHeadProblem& P, const Eigen::MatrixXd& cov, std::size_t k,
                          int h) {
  const int c = P.column(k, h);
  return cov.block<2, 2>(c, c);
}

/// Each station head's covariance at the most probable steps, marginalised
/// over the segments' candidate steps (DualHeadSettings::segment_walk):
/// sum_c w_c (C_c + d_c d_c^T) / sum_c w_c, d_c the shift of the mean under
/// candidate c from the most probable one's, candidates of weight below
/// 1e-3 left out (docs/design.md §14).  Each candidate is a refit from the
/// solution, the noise scales held; the solution is restored after.
/// best: the statistics at the most probable steps (ok).
std::vector<std::array<Eigen::Matrix2d, 2>> marginalisedCovariances(
    DualHeadProblem* P, const std::vector<DualHeadStation>& st, const DualHeadSettings& s,
    const DualHeadProblem::Stats& best) {
  const std::size_t n = st.size();
  std::vector<std::array<Eigen::Matrix2d, 2>> cov(n);
  for (std::size_t k = 0; k < n; ++k)
    for (int h = 0; h < 2; ++h) cov[k][h] = headBlock(*P, best.cov, k, h);
  const int nseg = static_cast<int>(s.segment_walk.size());
  auto inWalk = [&](int g) { return g >= 0 && g < nseg; };
  // per segment: its best candidate and the normalised weights kept
  std::vector<std::size_t> best_of(nseg);
  std::vector<std::vector<double>> w(nseg);
  std::size_t candidates = 0;
  for (int g = 0; g < nseg; ++g) {
    const DualHeadSettings::SegmentWalk& sw = s.segment_walk[g];
    best_of[g] = mostProbable(sw);
    const double total = std::accumulate(sw.weight.begin(), sw.weight.end(), 0.0);
    for (double v : sw.weight) w[g].push_back(v / total >= 1e-3 ? v / total : 0.0);
    candidates = std::max(candidates, sw.q_deg.size());
  }
  std::vector<std::array<Eigen::Matrix2d, 2>> acc(n);
  std::vector<double> wsum(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const int g = st[k].segment;
    const double wb = inWalk(g) ? w[g][best_of[g]] : 1.0;
    for (int h = 0; h < 2; ++h) acc[k][h] = wb * cov[k][h];
    wsum[k] = wb;
  }
  const std::vector<double> x_best = P->parameters();
  std::vector<double> q_best(nseg);
  for (int g = 0; g < nseg; ++g) q_best[g] = DualHeadProblem::bestStep(s, g);
  for (std::size_t c = 0; c < candidates; ++c) {
    std::vector<double> q = q_best;
    bool any = false;
    for (int g = 0; g < nseg; ++g)
      if (c != best_of[g] && c < w[g].size() && w[g][c] > 0) {
        q[g] = s.segment_walk[g].q_deg[c];
        any = true;
      }
    if (!any) continue;
    P->setSteps(q);
    ceres::Solver::Summary summary;
    P->solve(&summary);
    const DualHeadProblem::Stats S = P->statistics();
    if (S.ok) {
      const std::vector<double> x_c = P->parameters();
      for (std::size_t k = 0; k < n; ++k) {
        const int g = st[k].segment;
        if (!inWalk(g) || c == best_of[g] || c >= w[g].size() || !(w[g][c] > 0)) continue;
        for (int h = 0; h < 2; ++h) {
          const int i = P->column(k, h);
          const Eigen::Vector2d d(x_c[i] - x_best[i], x_c[i + 1] - x_best[i + 1]);
          acc[k][h] += w[g][c] * (headBlock(*P, S.cov, k, h) + d * d.transpose());
        }
        wsum[k] += w[g][c];
      }
    }
    P->setParameters(x_best);
  }
  P->setSteps(q_best);
  for (std::size_t k = 0; k < n; ++k)
    for (int h = 0; h < 2; ++h) cov[k][h] = acc[k][h] / wsum[k];
  return cov;
}

}  // namespace

DualHeadFitResult fitDualHead(const std::vector<DualHeadStation>& st, int segments,
                              const DualHeadSettings& s) {
  std::string invalid;
  if (!s.IsValid(&invalid)) throw std::invalid_argument("DualHeadSettings: " + invalid);
  silenceCeresLogging();
  const auto t0 = std::chrono::steady_clock::now();
  DualHeadFitResult R;
  R.mounting.resize(std::max(segments, 0));
  for (int g = 0; g < segments; ++g) {
    R.mounting[g].segment = g;
    R.segment_q_deg.push_back(DualHeadProblem::bestStep(s, g));
    R.marginalised.push_back(g < static_cast<int>(s.segment_walk.size()) &&
                             s.segment_walk[g].q_deg.size() > 1);
  }
  if (st.empty()) {
    R.converged = true;
    R.termination = "no stations";
    return R;
  }
  DualHeadProblem P(st, segments, s);
  P.build();
  ceres::Solver::Summary summary;
  P.solve(&summary);
  P.updateOffsets();  // the second-order term of the comparison, then again
  P.solve(&summary);
  P.updateOffsets();
  DualHeadProblem::Stats S = P.statistics();
  if (s.joint.scale_by_noise) {
    R.noise_scale = fittedScale(S.chi2[0], S.rows[0], S.p_eff[0]);
    R.comparison_scale = fittedScale(S.chi2[1], S.rows[1], S.p_eff[1]);
    P.setScales(R.noise_scale, R.comparison_scale);
    P.solve(&summary);
    S = P.statistics();
  }
  R.converged = summary.termination_type == ceres::CONVERGENCE;
  R.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " +
                  summary.message;
  R.iterations = static_cast<int>(summary.iterations.size());
  R.sadcp_residuals = S.rows[0];
  R.comparison_residuals = S.rows[1];
  R.effective_parameters = S.p_eff[0] + S.p_eff[1];
  std::vector<std::array<Eigen::Matrix2d, 2>> head_cov;
  if (S.ok) head_cov = marginalisedCovariances(&P, st, s, S);
  for (int h = 0; h < 2; ++h) R.head[h].resize(st.size());
  for (std::size_t k = 0; k < st.size(); ++k)
    for (int h = 0; h < 2; ++h) {
      JointStationFit& f = R.head[h][k];
      f.a_deg = P.x(k, h, 0);
      f.b_deg = P.x(k, h, 1);
      f.amp_deg = std::hypot(f.a_deg, f.b_deg);
      f.phase_deg = wrap360(std::atan2(f.b_deg, f.a_deg) * kRadToDeg);
      if (!S.ok) {
        f.covariance_note = S.note;
        continue;
      }
      const Eigen::Matrix2d& C = head_cov[k][h];
      const double caa = C(0, 0), cab = C(0, 1), cbb = C(1, 1);
      f.sa_deg = std::sqrt(caa);
      f.sb_deg = std::sqrt(cbb);
      f.rho = cab / (f.sa_deg * f.sb_deg);
      const double A = f.amp_deg;
      if (A > 0) {
        const double ga[2] = {f.a_deg / A, f.b_deg / A};
        const double gp[2] = {-f.b_deg / (A * A), f.a_deg / (A * A)};
        auto quad = [&](const double* g) {
          return g[0] * g[0] * caa + 2 * g[0] * g[1] * cab + g[1] * g[1] * cbb;
        };
        f.amp_sd_deg = std::sqrt(quad(ga));
        f.phase_sd_deg = f.amp_sd_deg < A ? std::sqrt(quad(gp)) * kRadToDeg : NAN;
      }
    }
  for (int g = 0; g < segments; ++g) {
    MountingFit& m = R.mounting[g];
    m.fitted = P.muUsed(g);
    if (!m.fitted) continue;
    m.deg = wrap180(P.mu(g));
    if (S.ok) m.sd_deg = std::sqrt(S.cov(P.muColumn(g), P.muColumn(g)));
  }
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

}  // namespace compasscal
