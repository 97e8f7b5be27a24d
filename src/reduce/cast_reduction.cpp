#include "compasscal/reduce/cast_reduction.h"

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "compasscal/core/geodesy.h"

namespace compasscal {

const std::vector<EnumName<OscillationHarmonics>>& enumNames(OscillationHarmonics) {
  static const std::vector<EnumName<OscillationHarmonics>> names = {
      {OscillationHarmonics::kFirst, "first"},
      {OscillationHarmonics::kSecond, "second"},
      {OscillationHarmonics::kAuto, "auto"}};
  return names;
}

const std::vector<EnumName<BarotropicReference>>& enumNames(BarotropicReference) {
  static const std::vector<EnumName<BarotropicReference>> names = {
      {BarotropicReference::kWindow, "window"}, {BarotropicReference::kCast, "cast"}};
  return names;
}

namespace {

/// The window whose ensembles and ship displacement give window w's
/// barotropic reference: w's own, or the whole cast's for
/// BarotropicReference::kCast (docs/design.md §3).
const CastPlan::Window& barotropicWindow(const CastPlan& plan, int w, const ReductionSettings& s) {
  return s.barotropic == BarotropicReference::kCast
             ? plan.window[static_cast<int>(CastWindow::kMean)]
             : plan.window[w];
}

bool finiteAt(const LadcpCast& c, std::size_t j, std::size_t b) {
  const std::size_t i = j * c.bins() + b;
  return std::isfinite(c.u[i]) && std::isfinite(c.v[i]);
}

/// Bins b and b + 1 of ensemble j as a shear sample: both good, at two
/// depths (m, in *z0, *z1), their middle below the sea surface; or which of
/// those fails (layoutShear takes the samples, noShearCause counts the
/// rest).
enum class BinPair { kNotGood, kOneDepth, kAboveSurface, kSample };
BinPair binPair(const LadcpCast& c, std::size_t j, std::size_t b, double* z0, double* z1) {
  if (!finiteAt(c, j, b) || !finiteAt(c, j, b + 1)) return BinPair::kNotGood;
  *z0 = c.binDepth(j, b);
  *z1 = c.binDepth(j, b + 1);
  if (!(std::fabs(*z1 - *z0) > 1e-6)) return BinPair::kOneDepth;
  return 0.5 * (*z0 + *z1) < 0 ? BinPair::kAboveSurface : BinPair::kSample;
}

Complex velocityAt(const LadcpCast& c, std::size_t j, std::size_t b) {
  const std::size_t i = j * c.bins() + b;
  return {c.u[i], c.v[i]};
}

/// 0-based reference bins, clipped to the cast's bins.
std::pair<std::size_t, std::size_t> referenceBins(const LadcpCast& c,
                                                  const ReductionSettings& s) {
  const long first = std::max(0, s.reference_bin_first - 1);
  const long last =
      std::min<long>(static_cast<long>(c.bins()) - 1, s.reference_bin_last - 1);
  return {static_cast<std::size_t>(first), static_cast<std::size_t>(last)};
}

/// Mean relative velocity of ensemble j over the reference bins (m/s); the
/// plan guarantees at least one finite bin there.
Complex referenceMean(const LadcpCast& c, std::size_t j,
                      const std::pair<std::size_t, std::size_t>& ref) {
  Complex r(0, 0);
  int n = 0;
  for (std::size_t b = ref.first; b <= ref.second; ++b)
    if (finiteAt(c, j, b)) {
      r += velocityAt(c, j, b);
      ++n;
    }
  return n ? r / static_cast<double>(n) : Complex(0, 0);
}

/// Points (m) at which the average over [top, bottom] (m) is taken: 1 m spacing.
std::vector<double> layerPoints(double top, double bottom) {
  const double span = bottom - top;
  const int m = std::max(1, static_cast<int>(std::ceil(span / 1.0)));
  std::vector<double> z(m);
  for (int i = 0; i < m; ++i) z[i] = top + (i + 0.5) * span / m;
  return z;
}

/// The depths over which a window's LADCP side is averaged, the same as its
/// SADCP side's (docs/design.md §3): each SADCP profile's span of the layer
/// (SadcpCoverage), every distinct span with its share of the profiles;
/// the whole layer where no profile is used (the LADCP-only evidence).
struct ComparisonLayer {
  struct Span {
    double top_m, bottom_m, share;
    std::vector<double> z;  // layerPoints(top_m, bottom_m)
  };
  std::vector<Span> spans;
  double top_m = 0, bottom_m = 0;  // the extent of the spans
};

ComparisonLayer comparisonLayer(const ReductionSettings& s, const SadcpCoverage& cov) {
  ComparisonLayer L;
  const std::size_t n = cov.top_m.size();
  for (std::size_t k = 0; k < n; ++k) {
    auto same = [&](const ComparisonLayer::Span& sp) {
      return sp.top_m == cov.top_m[k] && sp.bottom_m == cov.bottom_m[k];
    };
    const auto it = std::find_if(L.spans.begin(), L.spans.end(), same);
    if (it != L.spans.end()) it->share += 1.0;
    else L.spans.push_back({cov.top_m[k], cov.bottom_m[k], 1.0, {}});
  }
  if (L.spans.empty()) L.spans.push_back({s.layer_top_m, s.layer_bottom_m, 1.0, {}});
  L.top_m = L.spans.front().top_m;
  L.bottom_m = L.spans.front().bottom_m;
  for (auto& sp : L.spans) {
    if (n > 0) sp.share /= static_cast<double>(n);
    sp.z = layerPoints(sp.top_m, sp.bottom_m);
    L.top_m = std::min(L.top_m, sp.top_m);
    L.bottom_m = std::max(L.bottom_m, sp.bottom_m);
  }
  return L;
}

/// Record in *vc the depths window's two sides are compared over and the
/// used SADCP profiles' mean share of the layer (1 where none is used).
void noteComparedDepths(const ReductionSettings& s, const ComparisonLayer& layer, bool sadcp_used,
                        VirtualCast* vc) {
  vc->sadcp_top_m = layer.top_m;
  vc->sadcp_bottom_m = layer.bottom_m;
  vc->sadcp_layer_share = 1;
  if (!sadcp_used) return;
  double share = 0;
  for (const auto& sp : layer.spans)
    share += sp.share * (sp.bottom_m - sp.top_m) / (s.layer_bottom_m - s.layer_top_m);
  vc->sadcp_layer_share = share;
}

/// The heads whose shear enters the profile: the primary (the plan's
/// ensembles, which also carry the barotropic reference) and optionally a
/// second head.  Data of head h, position pos, bin b sit at
/// offset + pos * bins + b in the data vector.
struct HeadSet {
  struct Head {
    const LadcpCast* cast = nullptr;
    std::vector<std::size_t> ens;  // usable ensembles
    std::vector<int> phase;        // 0 down, 1 up
    std::size_t offset = 0;
  };
  std::vector<Head> heads;
  std::size_t total = 0;
};

HeadSet headSet(const LadcpCast& cast, const CastPlan& plan, const LadcpCast* second) {
  HeadSet H;
  HeadSet::Head h0;
  h0.cast = &cast;
  h0.ens = plan.ensemble;
  h0.phase = plan.phase;
  H.heads.push_back(h0);
  H.total = plan.ensemble.size() * cast.bins();
  if (second) {
    HeadSet::Head h1;
    h1.cast = second;
    h1.offset = H.total;
    double last = -INFINITY;
    for (std::size_t j = 0; j < second->ensembles(); ++j) {
      const double t = second->time[j];
      if (!std::isfinite(t) || !std::isfinite(second->depth[j]) ||
          !std::isfinite(second->heading[j]))
        continue;
      if (t < plan.edge.front() || t > plan.edge.back() || t <= last) continue;
      last = t;
      h1.ens.push_back(j);
      h1.phase.push_back(t <= plan.bottom_time ? 0 : 1);
    }
    H.total += h1.ens.size() * second->bins();
    H.heads.push_back(h1);
  }
  return H;
}

/// Shear sample bookkeeping shared by the two processing routes: which
/// (ensemble, bin) pairs make a sample and in which cell it falls.
struct ShearLayout {
  double dz = 0;
  int cells = 0;                      // K
  std::array<std::vector<int>, 2> count;  // [phase][cell]
  std::array<int, 2> first_node{{0, 0}}, last_node{{-1, -1}};
  std::array<int, 2> profile_of{{0, 1}};  // phase -> phase whose profile it uses
  struct Sample {
    std::size_t index;     // data index of bin b; bin b+1 is index + 1
    int phase, cell;
    double inv_dz;         // 1 / (z_{b+1} - z_b)
  };
  std::vector<Sample> samples;
};

ShearLayout layoutShear(const HeadSet& H, const ReductionSettings& s) {
  ShearLayout L;
  L.dz = s.depth_cell_m;
  int max_cell = -1;
  for (const auto& h : H.heads) {
    const LadcpCast& cast = *h.cast;
    const std::size_t B = cast.bins();
    for (std::size_t pos = 0; pos < h.ens.size(); ++pos) {
      const std::size_t j = h.ens[pos];
      for (std::size_t b = 0; b + 1 < B; ++b) {
        double z0, z1;
        if (binPair(cast, j, b, &z0, &z1) != BinPair::kSample) continue;
        const double zm = 0.5 * (z0 + z1);
        const int k = static_cast<int>(std::floor(zm / L.dz));
        L.samples.push_back({h.offset + pos * B + b, h.phase[pos], k, 1.0 / (z1 - z0)});
        max_cell = std::max(max_cell, k);
      }
    }
  }
  L.cells = max_cell + 1;
  for (int p = 0; p < 2; ++p) L.count[p].assign(std::max(L.cells, 0), 0);
  for (const auto& smp : L.samples) ++L.count[smp.phase][smp.cell];
  for (int p = 0; p < 2; ++p) {
    int f = -1, l = -1;
    for (int k = 0; k < L.cells; ++k)
      if (L.count[p][k] > 0) {
        if (f < 0) f = k;
        l = k;
      }
    if (f >= 0) {
      L.first_node[p] = f;
      L.last_node[p] = l + 1;
    }
  }
  const bool has0 = L.last_node[0] >= L.first_node[0];
  const bool has1 = L.last_node[1] >= L.first_node[1];
  if (!has0 && has1) L.profile_of[0] = 1;
  if (!has1 && has0) L.profile_of[1] = 0;
  return L;
}

/// Linear-interpolation weights of node values at depth z, clamped to the
/// covered nodes [f, l].  Adds w * weight into row (size K+1).
void addInterp(double z, double dz, int f, int l, double w, double* row) {
  if (l < f) return;
  double x = z / dz;
  x = std::min(std::max(x, static_cast<double>(f)), static_cast<double>(l));
  int k = static_cast<int>(std::floor(x));
  if (k >= l) {
    row[l] += w;
    return;
  }
  const double fr = x - k;
  row[k] += w * (1.0 - fr);
  row[k + 1] += w * fr;
}

double layerCoverage(const std::vector<double>& pts, double dz, int f, int l) {
  if (l < f || pts.empty()) return 0.0;
  int in = 0;
  for (double z : pts)
    if (z >= f * dz - 1e-9 && z <= l * dz + 1e-9) ++in;
  return static_cast<double>(in) / pts.size();
}

/// The fraction of a comparison layer nodes [f, l] cover, each span by its share.
double layerCoverage(const ComparisonLayer& layer, double dz, int f, int l) {
  double c = 0;
  for (const auto& sp : layer.spans) c += sp.share * layerCoverage(sp.z, dz, f, l);
  return c;
}

/// The heading-oscillation evidence's regressors at a heading: cos and sin
/// of it and of twice it.  The first two enter the regression always; the
/// second harmonic's two where reduction.oscillation_harmonics says, as a
/// nuisance.  A package spins evenly in its true heading, so its measured
/// headings sample C unevenly (density 1 + dC/dtheta), and the first
/// harmonic alone regressed on them takes up a product of the first and
/// second harmonics of C where there is soft iron (0.5 deg at (a, b) = (10,
/// 5) deg beside a second harmonic of (4, 2) deg); the nuisance removes
/// that bias at a cost in variance (docs/design.md §3).
constexpr int kMaxOscRegressors = 4;
using OscRegressors = std::array<double, kMaxOscRegressors>;

OscRegressors oscRegressors(double heading_deg) {
  const double c = std::cos(heading_deg * kDegToRad), s = std::sin(heading_deg * kDegToRad);
  return {c, s, c * c - s * s, 2 * s * c};
}

/// Running means over a window of +-half seconds about each ensemble
/// (two-pointer sums): of the flow w and of the regressors h (none where h
/// is null: mean_h empty), and each window's span [first, past).
struct RunningWindows {
  std::vector<Complex> mean_w;
  std::vector<OscRegressors> mean_h;
  std::vector<std::size_t> first, past;
};
RunningWindows runningWindows(const std::vector<double>& t, const std::vector<Complex>& w,
                              const std::vector<OscRegressors>* h, double half) {
  const std::size_t J = t.size();
  RunningWindows R{std::vector<Complex>(J), std::vector<OscRegressors>(h ? J : 0),
                   std::vector<std::size_t>(J), std::vector<std::size_t>(J)};
  std::size_t lo = 0, hi = 0;
  Complex sw(0, 0);
  OscRegressors sh{0, 0, 0, 0};
  for (std::size_t pos = 0; pos < J; ++pos) {
    for (; hi < J && t[hi] <= t[pos] + half; ++hi) {
      sw += w[hi];
      if (h)
        for (int k = 0; k < kMaxOscRegressors; ++k) sh[k] += (*h)[hi][k];
    }
    for (; t[lo] < t[pos] - half; ++lo) {
      sw -= w[lo];
      if (h)
        for (int k = 0; k < kMaxOscRegressors; ++k) sh[k] -= (*h)[lo][k];
    }
    const double n = static_cast<double>(hi - lo);
    R.first[pos] = lo;
    R.past[pos] = hi;
    R.mean_w[pos] = sw / n;
    if (h)
      for (int k = 0; k < kMaxOscRegressors; ++k) R.mean_h[pos][k] = sh[k] / n;
  }
  return R;
}

/// Passes of the heading-oscillation regression at most (each turns the flow
/// by the estimate so far; it stops once a pass changes the estimate by
/// < 1e-4 deg).
constexpr int kOscillationPasses = 12;

/// A cast's ensembles as the heading-oscillation evidence sees them (in
/// plan order): the flow past the package w (reference-layer mean, m/s), time
/// (s), the regressors of the heading, the heading unwrapped (deg), and the
/// heading relative to the flow past it, unwrapped (deg; NaN before the
/// first ensemble with flow enough to give it a direction).
struct OscillationInputs {
  std::vector<Complex> w;
  std::vector<OscRegressors> h;
  std::vector<double> t, unwrapped, relative;
};

OscillationInputs oscillationInputs(const LadcpCast& cast, const CastPlan& plan,
                                    const ReductionSettings& s) {
  OscillationInputs in;
  const auto ref = referenceBins(cast, s);
  const std::size_t J = plan.ensemble.size();
  in.w.resize(J);
  in.t.resize(J);
  in.h.resize(J);
  in.unwrapped.resize(J);
  for (std::size_t pos = 0; pos < J; ++pos) {
    const std::size_t j = plan.ensemble[pos];
    in.unwrapped[pos] = pos == 0 ? cast.heading[j]
                                 : in.unwrapped[pos - 1] +
                                       wrap180(cast.heading[j] - cast.heading[plan.ensemble[pos - 1]]);
    in.w[pos] = referenceMean(cast, j, ref);
    in.t[pos] = cast.time[j];
    in.h[pos] = oscRegressors(cast.heading[j]);
  }
  // the package's heading relative to the flow past it, unwrapped: the
  // compass error shows only where the package turns relative to the flow.
  // A kiting package's heading follows the flow; where the flow itself
  // turns (or is weak and veers), its heading turns with it, and the flow's
  // change of direction would be taken for a compass error (docs/design.md
  // §14).
  // Only ensembles with flow enough to give it a direction count: a weak
  // flow's direction is noise and would unwrap into turns of its own.
  in.relative.assign(J, NAN);
  double last = NAN;
  for (std::size_t pos = 0; pos < J; ++pos) {
    if (std::abs(in.w[pos]) >= s.oscillation_min_flow_ms) {
      // heading (clockwise from north) minus the flow's bearing, 90 - arg(w)
      const double r = in.unwrapped[pos] + std::arg(in.w[pos]) * kRadToDeg;
      last = std::isfinite(last) ? last + wrap180(r - last) : r;
    }
    in.relative[pos] = last;
  }
  return in;
}

/// An ensemble that counts: its position, time (s), weight (|flow|^2) and
/// centred regressors (each minus its running mean).
struct OscillationSample {
  std::size_t pos;
  double t, wt;
  OscRegressors x;
};

/// The ensembles that count: only while the package spins (1.5 net turns
/// in the window, in heading and relative to the flow past it), with flow
/// enough and not much weaker than its running mean.
std::vector<OscillationSample> spinningSamples(const OscillationInputs& in,
                                               const RunningWindows& win,
                                               const ReductionSettings& s) {
  std::vector<OscillationSample> samples;
  for (std::size_t pos = 0; pos < in.w.size(); ++pos) {
    const std::size_t lo = win.first[pos], hi = win.past[pos];
    if (hi - lo < 10) continue;
    if (std::fabs(in.unwrapped[hi - 1] - in.unwrapped[lo]) < 540.0) continue;
    if (!(std::fabs(in.relative[hi - 1] - in.relative[lo]) >= 540.0)) continue;
    const double flow = std::abs(win.mean_w[pos]);
    // skip ensembles whose flow is much weaker than its running mean: their
    // direction is dominated by the package's own swinging, not the compass
    if (!(flow >= s.oscillation_min_flow_ms) || std::abs(in.w[pos]) < 0.5 * flow) continue;
    OscillationSample q{pos, in.t[pos], flow * flow, {}};  // direction noise ~ sigma / |flow|
    for (int k = 0; k < kMaxOscRegressors; ++k) q.x[k] = in.h[pos][k] - win.mean_h[pos][k];
    samples.push_back(q);
  }
  return samples;
}

/// The regression in K regressors (2: the first harmonic; 4: and the
/// second).
template <int K>
struct OscRegression {
  using Vec = Eigen::Matrix<double, K, 1>;
  using Mat = Eigen::Matrix<double, K, K>;

  static Vec regressors(const OscillationSample& q) {
    return Eigen::Map<const Vec>(q.x.data());
  }

  /// Is the weighted normal matrix M positive definite with room?
  static bool wellPosed(const Mat& M) {
    const double smallest =
        Eigen::SelfAdjointEigenSolver<Mat>(M, Eigen::EigenvaluesOnly).eigenvalues()(0);
    return smallest > 1e-9 * M.trace();
  }

  static Mat normalMatrix(const std::vector<OscillationSample>& samples) {
    Mat N = Mat::Zero();
    for (const OscillationSample& q : samples) N += q.wt * regressors(q) * regressors(q).transpose();
    return N;
  }

  /// The circular M-estimate into H (docs/design.md §14).  The direction of
  /// the measured flow relative to its running mean, degrees: w_measured =
  /// w_true exp(+iC), so its angle (counterclockwise) is larger by C than
  /// the true flow's.  That angle is known only modulo 360 deg: where the
  /// ping noise or the package's swing is comparable to the flow, wrapping
  /// it into (-180, 180] pulls the large values of C - <C> towards zero, the
  /// estimate shrinks (on the simulated cruises by 10% at a station sigma
  /// of 2-3 deg, 30% beyond 5 deg) and its slope is less than one, so its
  /// sigma too small.  So the regression is iterated: each pass turns the
  /// flow back by the current estimate and takes the residual angle e_j of
  /// the turned flow to its running mean; the response is sin e_j (bounded,
  /// no wrap) and the slope of its expectation cos e_j, so each pass's step
  /// is (sum w cos e x x^T)^-1 sum w sin e x, x the centred regressors (the
  /// ordinary regression where the noise is small).  At the fixed point the
  /// turned flow's direction no longer varies with heading: exact also
  /// where C is large.  *e: each sample's response (deg); *A: the last
  /// pass's sum w cos e x x^T.  False, with H's reason, if a pass is
  /// singular.
  static bool circular(const OscillationInputs& in, const std::vector<OscillationSample>& samples,
                       const ReductionSettings& s, HeadingOscillation* H, std::vector<double>* e,
                       Mat* A) {
    const std::size_t J = in.w.size();
    e->assign(samples.size(), 0.0);
    std::vector<Complex> turned(J);
    double p[kMaxOscRegressors] = {H->a_deg, H->b_deg, H->second_a_deg, H->second_b_deg};
    for (int pass = 0; pass < kOscillationPasses; ++pass) {
      for (std::size_t pos = 0; pos < J; ++pos) {
        double c = 0;
        for (int k = 0; k < K; ++k) c += p[k] * in.h[pos][k];
        turned[pos] = in.w[pos] * std::polar(1.0, -c * kDegToRad);
      }
      const RunningWindows tw = runningWindows(in.t, turned, nullptr, 0.5 * s.oscillation_window_s);
      Vec g = Vec::Zero();
      A->setZero();
      for (std::size_t i = 0; i < samples.size(); ++i) {
        const OscillationSample& q = samples[i];
        const double r = std::arg(turned[q.pos] / tw.mean_w[q.pos]);
        (*e)[i] = std::sin(r) * kRadToDeg;  // the response, deg for small angles
        const Vec x = regressors(q);
        *A += q.wt * std::cos(r) * x * x.transpose();
        g += q.wt * (*e)[i] * x;
      }
      if (!wellPosed(*A)) {
        H->reason = "the flow's direction is too noisy for the heading-oscillation regression";
        return false;
      }
      const Vec dp = A->ldlt().solve(g);
      for (int k = 0; k < K; ++k) p[k] += dp(k);
      H->a_deg = p[0];
      H->b_deg = p[1];
      H->second_a_deg = p[2];
      H->second_b_deg = p[3];
      if (dp.norm() < 1e-4) break;
    }
    return true;
  }

  /// The Newey-West "meat" S of the estimate: the direction noise is not
  /// white (the package swings, pendulum and heave, with periods of tens of
  /// seconds, many ensembles; neighbouring ensembles share the running
  /// mean), so S = sum over pairs |t_i - t_j| < L of (1 - |t_i - t_j|/L)
  /// g_i g_j^T, g_j = w_j x_j sin e_j, L the smoothing window (s).
  static Mat neweyWestMeat(const std::vector<OscillationSample>& samples,
                           const std::vector<double>& e, double L) {
    std::vector<Vec> g(samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) g[i] = samples[i].wt * e[i] * regressors(samples[i]);
    // per i, h_i = sum over the later j in the window of their kernel times
    // g_j: each pair costs a vector's work, not a matrix's
    Mat S = Mat::Zero();
    for (std::size_t i = 0; i < samples.size(); ++i) {
      Vec h = Vec::Zero();
      for (std::size_t j = i + 1; j < samples.size() && samples[j].t - samples[i].t < L; ++j)
        h += (1.0 - (samples[j].t - samples[i].t) / L) * g[j];
      S += g[i] * g[i].transpose() + g[i] * h.transpose() + h * g[i].transpose();
    }
    return S;
  }

  /// The evidence of a cast from its samples into H (see
  /// HeadingOscillation); H->ensembles already set.
  static void evidence(const OscillationInputs& in, const std::vector<OscillationSample>& samples,
                       const ReductionSettings& s, HeadingOscillation* H) {
    const Mat N = normalMatrix(samples);
    if (!wellPosed(N)) {
      H->reason = "headings do not vary enough (the package does not turn)";
      return;
    }
    std::vector<double> e;
    Mat A = N;
    if (!circular(in, samples, s, H, &e, &A)) return;
    // residual variance for unit weight (of the response sin e)
    double rss = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) rss += samples[i].wt * e[i] * e[i];
    const double s2 = rss / std::max(1, static_cast<int>(samples.size()) - K);
    H->sigma_deg = std::sqrt(s2);
    if (!(s2 > 0)) {
      H->reason = "no residual scatter";
      return;
    }
    // the HAC sandwich A^-1 S A^-1, never smaller (in the sense of its
    // diagonal in (a, b)) than the white-noise s^2 A^-1 N A^-1; (a, b)'s
    // block of it (the second harmonic marginalised where it is regressed)
    const Mat Ai = A.inverse();
    const Mat C = Ai * neweyWestMeat(samples, e, s.oscillation_window_s) * Ai;
    const Mat W = s2 * Ai * N * Ai;
    const double inflate =
        std::max({1.0, W(0, 0) / std::max(C(0, 0), 1e-300), W(1, 1) / std::max(C(1, 1), 1e-300)});
    const double caa = C(0, 0) * inflate, cab = C(0, 1) * inflate, cbb = C(1, 1) * inflate;
    const double cdet = caa * cbb - cab * cab;
    if (!(cdet > 0) || !std::isfinite(cdet)) {
      H->reason = "covariance of the heading-oscillation estimate not positive definite";
      return;
    }
    H->info[0] = cbb / cdet;
    H->info[1] = -cab / cdet;
    H->info[2] = caa / cdet;
    H->ok = true;
    if (K < kMaxOscRegressors) return;
    H->second_regressed = true;
    H->second_cov[0] = C(K - 2, K - 2) * inflate;
    H->second_cov[1] = C(K - 2, K - 1) * inflate;
    H->second_cov[2] = C(K - 1, K - 1) * inflate;
  }
};

/// The heading-oscillation evidence of a cast (see HeadingOscillation),
/// from one pass over its ensembles: with the first harmonic alone into
/// *first and with the second regressed too into *second (either null: not
/// computed).
void headingOscillation(const LadcpCast& cast, const CastPlan& plan, const ReductionSettings& s,
                        HeadingOscillation* first, HeadingOscillation* second) {
  const OscillationInputs in = oscillationInputs(cast, plan, s);
  const RunningWindows win = runningWindows(in.t, in.w, &in.h, 0.5 * s.oscillation_window_s);
  const std::vector<OscillationSample> samples = spinningSamples(in, win, s);
  const int used = static_cast<int>(samples.size());
  for (HeadingOscillation* H : {first, second}) {
    if (!H) continue;
    *H = HeadingOscillation();
    H->ensembles = used;
    if (used < 200)
      H->reason = std::to_string(used) + " ensembles with flow past a spinning package (1.5 turns in " +
                  std::to_string(static_cast<int>(s.oscillation_window_s)) +
                  " s and relative to the flow) of the 200 needed";
  }
  if (used < 200) return;
  if (first) OscRegression<2>::evidence(in, samples, s, first);
  if (second) OscRegression<4>::evidence(in, samples, s, second);
}

/// A head's evidence as reduction.oscillation_harmonics asks: *used with
/// the first harmonic, or with the second too; under auto both, *used the
/// first's and *with_second the other, for the run to choose per segment.
void headOscillation(const LadcpCast& cast, const CastPlan& plan, const ReductionSettings& s,
                     HeadingOscillation* used, HeadingOscillation* with_second) {
  switch (s.oscillation_harmonics) {
    case OscillationHarmonics::kFirst: headingOscillation(cast, plan, s, used, nullptr); break;
    case OscillationHarmonics::kSecond: headingOscillation(cast, plan, s, nullptr, used); break;
    case OscillationHarmonics::kAuto: headingOscillation(cast, plan, s, used, with_second); break;
  }
}

}  // namespace

Complex ShearProfile::at(int p, double z) const {
  const auto& n = node[p];
  const int f = first_node[p], l = last_node[p];
  if (l < f || n.empty()) return {std::numeric_limits<double>::quiet_NaN(), 0};
  double x = std::min(std::max(z / dz, static_cast<double>(f)),
                      static_cast<double>(l));
  int k = static_cast<int>(std::floor(x));
  if (k >= l) return n[l];
  const double fr = x - k;
  return n[k] * (1.0 - fr) + n[k + 1] * fr;
}

CastPlan planCast(const LadcpCast& cast, const Navigation& nav,
                  const ReductionSettings& s) {
  CastPlan plan;
  const auto ref = referenceBins(cast, s);
  if (cast.bins() < 2) throw std::runtime_error("fewer than 2 depth bins");
  for (std::size_t j = 0; j < cast.ensembles(); ++j) {
    if (!std::isfinite(cast.time[j]) || !std::isfinite(cast.depth[j]) ||
        !std::isfinite(cast.heading[j]))
      continue;
    if (!plan.ensemble.empty() && cast.time[j] <= cast.time[plan.ensemble.back()])
      continue;  // time must increase
    bool any = false;
    for (std::size_t b = ref.first; b <= ref.second; ++b) any |= finiteAt(cast, j, b);
    if (any) plan.ensemble.push_back(j);
  }
  const std::size_t J = plan.ensemble.size();
  if (J < static_cast<std::size_t>(std::max(2, s.min_ensembles)))
    throw std::runtime_error("only " + std::to_string(J) +
                             " usable ensembles (need " +
                             std::to_string(s.min_ensembles) + ")");
  auto t = [&](std::size_t pos) { return cast.time[plan.ensemble[pos]]; };
  plan.edge.resize(J + 1);
  plan.edge[0] = t(0) - 0.5 * (t(1) - t(0));
  for (std::size_t p = 1; p < J; ++p) plan.edge[p] = 0.5 * (t(p - 1) + t(p));
  plan.edge[J] = t(J - 1) + 0.5 * (t(J - 1) - t(J - 2));
  plan.dt.resize(J);
  for (std::size_t p = 0; p < J; ++p) plan.dt[p] = plan.edge[p + 1] - plan.edge[p];
  // phase: down until the deepest ensemble, up after it
  std::size_t bottom = 0;
  for (std::size_t p = 0; p < J; ++p)
    if (cast.depth[plan.ensemble[p]] > cast.depth[plan.ensemble[bottom]]) bottom = p;
  plan.phase.resize(J);
  for (std::size_t p = 0; p < J; ++p) plan.phase[p] = p <= bottom ? 0 : 1;
  plan.bottom_time = cast.time[plan.ensemble[bottom]];

  const double t0 = plan.edge[0], t1 = plan.edge[J];
  auto setWindow = [&](CastWindow which, std::size_t first, std::size_t last) {
    CastPlan::Window& w = plan.window[static_cast<int>(which)];
    w.first = first;
    w.last = last;
    w.lo = plan.edge[first];
    w.hi = plan.edge[last + 1];
    double la0, lo0, la1, lo1;
    const bool at_start = nav.positionAt(w.lo, s.nav_max_gap_s, &la0, &lo0);
    if (!at_start || !nav.positionAt(w.hi, s.nav_max_gap_s, &la1, &lo1)) {
      w.ok = false;
      w.reason = std::string("no navigation at the ") + windowName(which) +
                 " window's start or end (" + isoTime(w.lo) + " - " + isoTime(w.hi) +
                 "): " + nav.whyNoPosition(at_start ? w.hi : w.lo, s.nav_max_gap_s);
      return;
    }
    w.drift = geodesicDisplacement(la0, lo0, la1, lo1) / (w.hi - w.lo);
    w.ok = true;
  };
  std::size_t down_last = 0;
  while (down_last + 1 < J && plan.edge[down_last + 2] - t0 <= s.down_window_s + 1e-9)
    ++down_last;
  std::size_t up_first = J - 1;
  while (up_first > 0 && t1 - plan.edge[up_first - 1] <= s.up_window_s + 1e-9)
    --up_first;
  setWindow(CastWindow::kDown, 0, down_last);
  setWindow(CastWindow::kUp, up_first, J - 1);
  setWindow(CastWindow::kMean, 0, J - 1);
  if (!plan.window[static_cast<int>(CastWindow::kMean)].ok)
    throw std::runtime_error(plan.window[static_cast<int>(CastWindow::kMean)].reason);
  return plan;
}

std::array<Complex, 3> processCast(const LadcpCast& cast, double declination_deg,
                                   const HeadingModel& correction,
                                   const CastPlan& plan,
                                   const ReductionSettings& s,
                                   ShearProfile* profile_out,
                                   Complex* barotropic, const LadcpCast* second,
                                   const HeadingModel* second_correction,
                                   std::array<Complex, 3>* references) {
  const std::size_t B = cast.bins();
  const std::size_t J = plan.ensemble.size();
  const HeadSet H = headSet(cast, plan, second);
  // 1. rotate every usable ensemble of every head by its correction and the
  //    declination
  std::vector<Complex> x(H.total, Complex(0, 0));
  for (const auto& h : H.heads) {
    const std::size_t Bh = h.cast->bins();
    const HeadingModel& model =
        second_correction && &h != &H.heads.front() ? *second_correction : correction;
    for (std::size_t pos = 0; pos < h.ens.size(); ++pos) {
      const std::size_t j = h.ens[pos];
      const Complex turn =
          headingCorrectionFactor(model.correction(h.cast->heading[j]) + declination_deg);
      for (std::size_t b = 0; b < Bh; ++b)
        if (finiteAt(*h.cast, j, b)) x[h.offset + pos * Bh + b] = velocityAt(*h.cast, j, b) * turn;
    }
  }
  // 2. shear samples, gridded per phase
  const ShearLayout L = layoutShear(H, s);
  const int K = L.cells;
  std::array<std::vector<Complex>, 2> shear;
  for (int p = 0; p < 2; ++p) shear[p].assign(std::max(K, 0), Complex(0, 0));
  for (const auto& smp : L.samples) {
    const Complex d = x[smp.index + 1] - x[smp.index];
    shear[smp.phase][smp.cell] += d * smp.inv_dz;
  }
  ShearProfile prof;
  prof.dz = L.dz;
  for (int p = 0; p < 2; ++p) {
    for (int k = 0; k < K; ++k)
      if (L.count[p][k] > 0) shear[p][k] /= static_cast<double>(L.count[p][k]);
    // 3. integrate from the surface, remove the mean over the covered nodes
    std::vector<Complex> P(K + 1, Complex(0, 0));
    for (int k = 0; k < K; ++k) P[k + 1] = P[k] + L.dz * shear[p][k];
    const int f = L.first_node[p], l = L.last_node[p];
    if (l >= f) {
      Complex mean(0, 0);
      for (int n = f; n <= l; ++n) mean += P[n];
      mean /= static_cast<double>(l - f + 1);
      for (auto& v : P) v -= mean;
    }
    prof.node[p] = P;
    prof.first_node[p] = f;
    prof.last_node[p] = l;
  }
  // phases without data use the other phase's profile
  ShearProfile used = prof;
  for (int p = 0; p < 2; ++p) {
    const int q = L.profile_of[p];
    used.node[p] = prof.node[q];
    used.first_node[p] = prof.first_node[q];
    used.last_node[p] = prof.last_node[q];
  }
  // 4. barotropic reference and layer means per window
  const auto ref = referenceBins(cast, s);
  const std::vector<double> pts = layerPoints(s.layer_top_m, s.layer_bottom_m);
  auto layerMean = [&](int p) {
    Complex m(0, 0);
    for (double z : pts) m += used.at(p, z);
    return m / static_cast<double>(pts.size());
  };
  std::array<Complex, 3> V;
  for (int w = 0; w < 3; ++w) {
    const CastPlan::Window& win = barotropicWindow(plan, w, s);
    Complex acc(0, 0);
    double T = 0;
    for (std::size_t pos = win.first; pos <= win.last && pos < J; ++pos) {
      const std::size_t j = plan.ensemble[pos];
      const int p = plan.phase[pos];
      Complex r(0, 0);
      int n = 0;
      for (std::size_t b = ref.first; b <= ref.second; ++b) {
        if (!finiteAt(cast, j, b)) continue;
        r += x[pos * B + b] - used.at(p, cast.binDepth(j, b));
        ++n;
      }
      acc += plan.dt[pos] * r / static_cast<double>(n);
      T += plan.dt[pos];
    }
    const Complex U0 = win.drift + acc / T;
    if (references) (*references)[w] = U0;
    Complex layer;
    if (w == static_cast<int>(CastWindow::kDown)) layer = layerMean(0);
    else if (w == static_cast<int>(CastWindow::kUp)) layer = layerMean(1);
    else layer = 0.5 * (layerMean(0) + layerMean(1));
    V[w] = U0 + layer;
    if (w == static_cast<int>(CastWindow::kMean) && barotropic) *barotropic = U0;
  }
  if (profile_out) *profile_out = used;
  return V;
}

double PackageOffset::windowBiasMs() const {
  const double d = down_s > 0 ? std::abs(down_end_m) / down_s : 0;
  const double u = up_s > 0 ? std::abs(up_start_m) / up_s : 0;
  return std::max(d, u);
}

PackageOffset packageOffset(const CastPlan& plan, const std::array<Complex, 3>& window_references) {
  const int down = static_cast<int>(CastWindow::kDown), up = static_cast<int>(CastWindow::kUp);
  const Complex U0 = window_references[static_cast<int>(CastWindow::kMean)];
  PackageOffset o;
  o.down_s = plan.window[down].hi - plan.window[down].lo;
  o.up_s = plan.window[up].hi - plan.window[up].lo;
  o.down_end_m = o.down_s * (U0 - window_references[down]);
  o.up_start_m = o.up_s * (window_references[up] - U0);
  return o;
}

namespace {

/// Profile k's span of the layer [top, bottom] and the depths of its good
/// cells in it (m), as SadcpCoverage describes; false if it has none.
bool sadcpSpan(const SadcpProfiles& sadcp, std::size_t k, double top, double bottom,
               double span[2], double cells[2]) {
  std::size_t first = sadcp.cells, last = sadcp.cells;
  for (std::size_t c = 0; c < sadcp.cells; ++c) {
    const std::size_t i = k * sadcp.cells + c;
    const double z = sadcp.depth[i];
    if (!(z >= top && z <= bottom) || !std::isfinite(sadcp.u[i]) || !std::isfinite(sadcp.v[i]))
      continue;
    if (first == sadcp.cells || z < sadcp.depth[k * sadcp.cells + first]) first = c;
    if (last == sadcp.cells || z > sadcp.depth[k * sadcp.cells + last]) last = c;
  }
  if (first == sadcp.cells) return false;
  // the spacing of the cells next to cell c (0 for a profile of one cell)
  auto spacing = [&](std::size_t c) {
    const double* d = &sadcp.depth[k * sadcp.cells];
    const double s = c + 1 < sadcp.cells ? d[c + 1] - d[c] : c > 0 ? d[c] - d[c - 1] : 0.0;
    return std::isfinite(s) ? std::fabs(s) : 0.0;
  };
  cells[0] = sadcp.depth[k * sadcp.cells + first];
  cells[1] = sadcp.depth[k * sadcp.cells + last];
  const double d0 = spacing(first), d1 = spacing(last);
  if (!(d0 > 0) || !(d1 > 0)) {  // one cell: its extent unknown, taken as the layer (as before the spans)
    span[0] = top;
    span[1] = bottom;
    return true;
  }
  span[0] = cells[0] - d0 < top ? top : cells[0] - 0.5 * d0;
  span[1] = cells[1] + d1 > bottom ? bottom : cells[1] + 0.5 * d1;
  return true;
}

/// Is profile k's span enough of the layer?  Records it in *cov (if not
/// null) as used or left out.
bool sadcpCoversLayer(const SadcpProfiles& sadcp, std::size_t k, double top, double bottom,
                      double min_coverage, SadcpCoverage* cov) {
  double span[2], cells[2];
  if (!sadcpSpan(sadcp, k, top, bottom, span, cells)) return false;
  const double fraction = (span[1] - span[0]) / (bottom - top);
  if (fraction < min_coverage) {
    if (cov) {
      ++cov->short_profiles;
      if (!(cov->short_bottom_m - cov->short_top_m >= span[1] - span[0])) {
        cov->short_top_m = span[0];
        cov->short_bottom_m = span[1];
        cov->short_cells_top_m = cells[0];
        cov->short_cells_bottom_m = cells[1];
      }
    }
    return false;
  }
  if (cov) {
    cov->top_m.push_back(span[0]);
    cov->bottom_m.push_back(span[1]);
  }
  return true;
}

}  // namespace

int sadcpWindowMean(const SadcpProfiles& sadcp, double t_lo, double t_hi,
                    double top, double bottom, double floor, Complex* mean, double* sigma,
                    const SadcpMatch& match, SadcpCoverage* coverage) {
  if (coverage) *coverage = SadcpCoverage();
  // a profile without a position (NaN or a reader's fill, lat or lon) is
  // left out where other profiles have one: CODAS's absolute velocity needs
  // the ship's navigation, which that profile lacks; an SADCP without any
  // position is matched on time alone, as before
  auto positioned = [&](std::size_t k) {
    return std::isfinite(sadcp.lat[k]) && std::isfinite(sadcp.lon[k]);
  };
  bool any_position = false;
  for (std::size_t k = 0; k < sadcp.profiles() && !any_position; ++k) any_position = positioned(k);
  auto nearEnough = [&](std::size_t k) {
    if (!(match.max_distance_m > 0) || !std::isfinite(match.lat)) return true;
    if (!positioned(k)) return !any_position;
    return std::abs(geodesicDisplacement(match.lat, match.lon, sadcp.lat[k], sadcp.lon[k])) <=
           match.max_distance_m;
  };
  std::vector<std::size_t> pick;
  const double lo = t_lo - match.time_slack_s, hi = t_hi + match.time_slack_s;
  for (std::size_t k = 0; k < sadcp.profiles(); ++k)
    if (sadcp.time[k] >= lo && sadcp.time[k] <= hi && nearEnough(k)) pick.push_back(k);
  if (pick.empty()) {
    double best = 300.0 + match.time_slack_s;
    std::size_t bk = sadcp.profiles();
    for (std::size_t k = 0; k < sadcp.profiles(); ++k) {
      const double d = std::max(t_lo - sadcp.time[k], sadcp.time[k] - t_hi);
      if (d <= best && nearEnough(k)) {
        best = d;
        bk = k;
      }
    }
    if (bk < sadcp.profiles()) pick.push_back(bk);
  }
  std::vector<Complex> means;
  for (std::size_t k : pick) {
    if (!sadcpCoversLayer(sadcp, k, top, bottom, match.min_layer_coverage, coverage)) continue;
    Complex m(0, 0);
    int n = 0;
    for (std::size_t c = 0; c < sadcp.cells; ++c) {
      const std::size_t i = k * sadcp.cells + c;
      const double z = sadcp.depth[i];
      if (!(z >= top && z <= bottom)) continue;
      if (!std::isfinite(sadcp.u[i]) || !std::isfinite(sadcp.v[i])) continue;
      m += Complex(sadcp.u[i], sadcp.v[i]);
      ++n;
    }
    if (n > 0) means.push_back(m / static_cast<double>(n));
  }
  if (means.empty()) return 0;
  Complex mu(0, 0);
  for (const auto& m : means) mu += m;
  mu /= static_cast<double>(means.size());
  double var = 0;
  if (means.size() > 1) {
    for (const auto& m : means) var += std::norm(m - mu);
    var /= (means.size() - 1);
    var /= 2.0;  // per component
    var /= means.size();
  }
  *mean = mu;
  *sigma = std::sqrt(var + floor * floor);
  return static_cast<int>(means.size());
}

namespace {

/// Station-wide numbers of the planned ensembles: depth, turns, flow past
/// the package, heading histogram, oscillation.
void summariseStation(const LadcpCast& cast, const CastPlan& plan,
                      const std::pair<std::size_t, std::size_t>& ref,
                      const ReductionSettings& s, StationReduction* R) {
  const std::size_t J = plan.ensemble.size();
  double turns = 0, flow = 0, last_heading = NAN;
  for (std::size_t pos = 0; pos < J; ++pos) {
    const std::size_t j = plan.ensemble[pos];
    R->max_depth_m = std::max(R->max_depth_m, cast.depth[j]);
    // from the last ensemble with a heading (one without adds nothing and loses nothing)
    if (std::isfinite(cast.heading[j])) {
      if (std::isfinite(last_heading)) turns += wrap180(cast.heading[j] - last_heading) / 360.0;
      last_heading = cast.heading[j];
    }
    flow += std::abs(referenceMean(cast, j, ref));
    if (std::isfinite(cast.heading[j]))
      ++R->heading_histogram[static_cast<std::size_t>(wrap360(cast.heading[j]) / 10.0) % 36];
  }
  R->package_turns = turns;
  R->flow_past_package_ms = flow / J;
  headOscillation(cast, plan, s, &R->oscillation, &R->oscillation_with_second);
}

/// What left a cast without shear samples (layoutShear): no two adjacent
/// bins with a velocity, or bins all at one distance from the package (a
/// cell size of 0), or above the sea surface.
std::string noShearCause(const HeadSet& H) {
  std::size_t pairs = 0, same = 0, above = 0;
  for (const auto& h : H.heads)
    for (std::size_t j : h.ens)
      for (std::size_t b = 0; b + 1 < h.cast->bins(); ++b) {
        double z0, z1;
        const BinPair p = binPair(*h.cast, j, b, &z0, &z1);
        pairs += p != BinPair::kNotGood;
        same += p == BinPair::kOneDepth;
        above += p == BinPair::kAboveSurface;
      }
  const LadcpCast& c = *H.heads.front().cast;
  char text[200];
  if (pairs == 0)
    return ": no usable ensemble has a velocity in two adjacent bins";
  if (same == pairs) {
    std::snprintf(text, sizeof text,
                  ": all %zu pairs of adjacent good bins lie at one depth (bin 1 at %g m, bin 2 at "
                  "%g m from the package: a cell size of 0?)",
                  pairs, c.bin_distance[0], c.bin_distance[1]);
    return text;
  }
  std::snprintf(text, sizeof text,
                ": of %zu pairs of adjacent good bins %zu lie at one depth, %zu above the sea "
                "surface",
                pairs, same, above);
  return text;
}

/// The explicit linear operators of the shear method (docs/design.md).
struct ShearOperators {
  /// Shear: samples x data, +-1/(z_{b+1}-z_b).
  Eigen::SparseMatrix<double, Eigen::RowMajor> shear;
  /// Grid: (2K) x samples, 1/count of the cell.
  Eigen::SparseMatrix<double, Eigen::RowMajor> grid;
  /// Integrate + demean: per phase (K+1) x K, dense.
  std::array<Eigen::MatrixXd, 2> integ;
};

/// The shear operator in compressed row storage, written directly: row i
/// (sample i) holds -1/dz at its bin's data index and +1/dz at the next
/// (what setFromTriplets gave, without its sort and transpose).
void fillShear(const ShearLayout& L, Eigen::Index Nw,
               Eigen::SparseMatrix<double, Eigen::RowMajor>* shear) {
  const Eigen::Index Ns = static_cast<Eigen::Index>(L.samples.size());
  shear->resize(Ns, Nw);
  shear->resizeNonZeros(2 * Ns);
  int* outer = shear->outerIndexPtr();
  int* inner = shear->innerIndexPtr();
  double* value = shear->valuePtr();
  for (Eigen::Index i = 0; i < Ns; ++i) {
    const auto& smp = L.samples[static_cast<std::size_t>(i)];
    const int col = static_cast<int>(smp.index);
    outer[i] = static_cast<int>(2 * i);
    inner[2 * i] = col;
    value[2 * i] = -smp.inv_dz;
    inner[2 * i + 1] = col + 1;
    value[2 * i + 1] = smp.inv_dz;
  }
  outer[Ns] = static_cast<int>(2 * Ns);
}

/// The grid operator (2K x samples) in compressed row storage: row
/// phase * K + cell holds 1/count at each of its samples, in sample order.
void fillGrid(const ShearLayout& L, Eigen::SparseMatrix<double, Eigen::RowMajor>* grid) {
  const int K = L.cells;
  const Eigen::Index Ns = static_cast<Eigen::Index>(L.samples.size());
  grid->resize(2 * K, Ns);
  grid->resizeNonZeros(Ns);
  int* outer = grid->outerIndexPtr();
  int* inner = grid->innerIndexPtr();
  double* value = grid->valuePtr();
  std::vector<int> next(static_cast<std::size_t>(2 * K) + 1, 0);
  for (const auto& smp : L.samples) ++next[static_cast<std::size_t>(smp.phase * K + smp.cell) + 1];
  for (std::size_t r = 1; r < next.size(); ++r) next[r] += next[r - 1];
  std::copy(next.begin(), next.end(), outer);
  for (Eigen::Index i = 0; i < Ns; ++i) {
    const auto& smp = L.samples[static_cast<std::size_t>(i)];
    const int at = next[static_cast<std::size_t>(smp.phase * K + smp.cell)]++;
    inner[at] = static_cast<int>(i);
    value[at] = 1.0 / L.count[smp.phase][smp.cell];
  }
}

ShearOperators shearOperators(const ShearLayout& L, Eigen::Index Nw) {
  const int K = L.cells;
  ShearOperators op;
  fillShear(L, Nw, &op.shear);
  fillGrid(L, &op.grid);
  for (int p = 0; p < 2; ++p) {
    op.integ[p] = Eigen::MatrixXd::Zero(K + 1, K);
    const int f = L.first_node[p], l = L.last_node[p];
    Eigen::RowVectorXd c = Eigen::RowVectorXd::Zero(K);
    if (l >= f) {
      for (int k = 0; k < K; ++k) {
        int cnt = 0;
        for (int n = f; n <= l; ++n) cnt += (k < n);
        c[k] = static_cast<double>(cnt) / (l - f + 1);
      }
    }
    for (int n = 0; n <= K; ++n)
      for (int k = 0; k < K; ++k) op.integ[p](n, k) = L.dz * ((k < n ? 1.0 : 0.0) - c[k]);
  }
  return op;
}

/// The row of window w's virtual-cast operator over all data (E_v *
/// Integrate * Grid * Shear + the direct reference term) and the window's
/// coverage of the SADCP layer (fraction).
Eigen::VectorXd windowRow(const LadcpCast& cast, const CastPlan& plan, int w,
                          const std::pair<std::size_t, std::size_t>& ref,
                          const ShearLayout& L, const ShearOperators& op, Eigen::Index Nw,
                          const ComparisonLayer& pts, const ReductionSettings& s,
                          double* coverage) {
  const CastPlan::Window& win = barotropicWindow(plan, w, s);
  const int K = L.cells;
  const std::size_t B = cast.bins();
  // the profile each phase uses
  auto used = [&](int p) { return L.profile_of[p]; };
  // node-space row per (profile) phase: E_v
  std::array<Eigen::RowVectorXd, 2> E{Eigen::RowVectorXd::Zero(K + 1),
                                      Eigen::RowVectorXd::Zero(K + 1)};
  Eigen::VectorXd direct = Eigen::VectorXd::Zero(Nw);
  double T = 0;
  for (std::size_t pos = win.first; pos <= win.last; ++pos) T += plan.dt[pos];
  for (std::size_t pos = win.first; pos <= win.last; ++pos) {
    const std::size_t j = plan.ensemble[pos];
    const int q = used(plan.phase[pos]);
    int n = 0;
    for (std::size_t b = ref.first; b <= ref.second; ++b) n += finiteAt(cast, j, b);
    const double wt = plan.dt[pos] / T / n;
    for (std::size_t b = ref.first; b <= ref.second; ++b) {
      if (!finiteAt(cast, j, b)) continue;
      direct[static_cast<Eigen::Index>(pos * B + b)] += wt;
      addInterp(cast.binDepth(j, b), L.dz, L.first_node[q], L.last_node[q], -wt, E[q].data());
    }
  }
  auto addLayer = [&](int p, double factor) {
    const int q = used(p);
    for (const auto& sp : pts.spans)
      for (double z : sp.z)
        addInterp(z, L.dz, L.first_node[q], L.last_node[q], factor * sp.share / sp.z.size(),
                  E[q].data());
  };
  if (w == static_cast<int>(CastWindow::kDown)) {
    addLayer(0, 1.0);
    *coverage = layerCoverage(pts, L.dz, L.first_node[used(0)], L.last_node[used(0)]);
  } else if (w == static_cast<int>(CastWindow::kUp)) {
    addLayer(1, 1.0);
    *coverage = layerCoverage(pts, L.dz, L.first_node[used(1)], L.last_node[used(1)]);
  } else {
    addLayer(0, 0.5);
    addLayer(1, 0.5);
    *coverage =
        std::min(layerCoverage(pts, L.dz, L.first_node[used(0)], L.last_node[used(0)]),
                 layerCoverage(pts, L.dz, L.first_node[used(1)], L.last_node[used(1)]));
  }
  // E_v * Integrate * Grid * Shear, composed right to left as row vectors
  Eigen::RowVectorXd cells(2 * K);
  for (int p = 0; p < 2; ++p) cells.segment(p * K, K) = E[p] * op.integ[p];
  const Eigen::VectorXd per_sample = op.grid.transpose() * cells.transpose();
  return op.shear.transpose() * per_sample + direct;
}

/// c_vj = sum_b row[j,b] * exp(-iD) w_jb for every ensemble of every head.
void applyRow(const HeadSet& H, const Eigen::VectorXd& row, const Complex& decl,
              VirtualCast* vc) {
  vc->heading_deg.clear();
  vc->second_count = H.heads.size() > 1 ? H.heads[1].ens.size() : 0;
  vc->weight.clear();
  for (const auto& h : H.heads) {
    const std::size_t Bh = h.cast->bins();
    for (std::size_t pos = 0; pos < h.ens.size(); ++pos) {
      const std::size_t j = h.ens[pos];
      Complex c(0, 0);
      for (std::size_t b = 0; b < Bh; ++b) {
        const double r = row[static_cast<Eigen::Index>(h.offset + pos * Bh + b)];
        if (r != 0.0) c += r * velocityAt(*h.cast, j, b);
      }
      vc->heading_deg.push_back(h.cast->heading[j]);
      vc->weight.push_back(c * decl);
    }
  }
  vc->compress();
}

/// The depths (m) the shear profile of window w spans, for the coverage
/// message: "the down window's shear profile spans 40-1200 m".  The mean
/// window averages the down and the up profile, so where they differ it
/// names both: "the mean window's down profile spans 10-1250 m, its up
/// profile 1120-1250 m" (a cast cut short on the way up).
std::string profileSpan(const ShearLayout& L, const ComparisonLayer& layer, int w) {
  const int q0 = L.profile_of[w == static_cast<int>(CastWindow::kUp) ? 1 : 0];
  const int q1 = L.profile_of[w == static_cast<int>(CastWindow::kDown) ? 0 : 1];
  char span[200];
  if (q0 != q1 && (L.first_node[q0] != L.first_node[q1] || L.last_node[q0] != L.last_node[q1])) {
    std::snprintf(span, sizeof span,
                  " %.0f-%.0f m (the %s window's down profile spans %.0f-%.0f m, its up profile "
                  "%.0f-%.0f m)",
                  layer.top_m, layer.bottom_m, windowName(static_cast<CastWindow>(w)),
                  L.dz * L.first_node[q0], L.dz * L.last_node[q0], L.dz * L.first_node[q1],
                  L.dz * L.last_node[q1]);
    return span;
  }
  std::snprintf(span, sizeof span, " %.0f-%.0f m (the %s window's shear profile spans %.0f-%.0f m)",
                layer.top_m, layer.bottom_m, windowName(static_cast<CastWindow>(w)),
                L.dz * L.first_node[q0], L.dz * L.last_node[q0]);
  return span;
}

/// The SADCP side of window w: its mean over the profiles that cover enough
/// of the layer (ReductionSettings::min_layer_coverage, as the LADCP side),
/// and how they cover it.
SadcpCoverage sadcpSide(const SadcpProfiles& sadcp, const ReductionSettings& s,
                        const CastPlan::Window& win, StationReduction* R, VirtualCast* vc) {
  SadcpCoverage cov;
  vc->sadcp_profiles =
      sadcpWindowMean(sadcp, win.lo, win.hi, s.layer_top_m, s.layer_bottom_m,
                      s.sadcp_sigma_floor, &vc->sadcp, &vc->sadcp_sigma,
                      SadcpMatch{s.sadcp_time_slack_s, s.sadcp_max_distance_km * 1000.0,
                                 R->lat, R->lon, s.min_layer_coverage},
                      &cov);
  return cov;
}

/// Why window w has no SADCP, none near it in time: "no SADCP profile
/// within the window's time +- slack; the nearest at <time>, <h> from it
/// (the SADCP covers A to B)", or in time but farther than
/// sadcp_max_distance_km from the station at (lat, lon), deg.
std::string noNearSadcp(const SadcpProfiles& sadcp, const ReductionSettings& s,
                        const CastPlan::Window& win, const std::string& where, double lat,
                        double lon) {
  if (sadcp.profiles() == 0) return "no SADCP profile in " + where + ": no SADCP given (sadcp: none)";
  const double in_time_s = 300.0 + s.sadcp_time_slack_s;  // as sadcpWindowMean's nearest
  double nearest_dt = INFINITY, nearest_km = INFINITY, t_near = NAN, t0 = INFINITY, t1 = -INFINITY;
  int in_time = 0;
  for (std::size_t k = 0; k < sadcp.profiles(); ++k) {
    const double t = sadcp.time[k];
    if (!std::isfinite(t)) continue;
    t0 = std::min(t0, t);
    t1 = std::max(t1, t);
    const double dt = std::max({0.0, win.lo - t, t - win.hi});
    if (dt < nearest_dt) {
      nearest_dt = dt;
      t_near = t;
    }
    if (dt > in_time_s) continue;
    ++in_time;
    if (std::isfinite(lat) && std::isfinite(sadcp.lat[k]))
      nearest_km = std::min(
          nearest_km, std::abs(geodesicDisplacement(lat, lon, sadcp.lat[k], sadcp.lon[k])) / 1000);
  }
  char text[400];
  if (in_time == 0) {
    const bool days = nearest_dt > 2 * 86400;
    std::snprintf(text, sizeof text,
                  "no SADCP profile in %s or within %.0f s of it (virtual_casts.sadcp_time_slack_s "
                  "+ 300 s): the nearest is at %s, %.1f %s away (the SADCP covers %s to %s)",
                  where.c_str(), in_time_s, isoTime(t_near).c_str(),
                  days ? nearest_dt / 86400 : nearest_dt / 3600, days ? "days" : "h",
                  isoTime(t0).c_str(), isoTime(t1).c_str());
    return text;
  }
  std::snprintf(text, sizeof text,
                "no SADCP profile in %s within %s km of the station: %d in time, the nearest %.0f "
                "km away (virtual_casts.sadcp_max_distance_km)",
                where.c_str(), numberText(s.sadcp_max_distance_km).c_str(), in_time, nearest_km);
  return text;
}

/// Why window w has no SADCP: none near it (noNearSadcp), or only profiles
/// too shallow for the layer.
std::string noSadcpReason(const SadcpProfiles& sadcp, const ReductionSettings& s,
                          const CastPlan::Window& win, int w, const SadcpCoverage& cov,
                          const StationReduction& R) {
  const std::string where = std::string("the ") + windowName(static_cast<CastWindow>(w)) +
                            " window " + isoTime(win.lo) + " - " + isoTime(win.hi);
  if (cov.short_profiles == 0) return noNearSadcp(sadcp, s, win, where, R.lat, R.lon);
  char text[300];
  std::snprintf(text, sizeof text,
                "the SADCP covers only %.0f-%.0f m of the %.0f-%.0f m layer (%.0f%%, at least "
                "%.0f%% needed; good cells in it at %.0f-%.0f m) in %s (%d profile%s; "
                "virtual_casts.sadcp_layer_m sets the layer)",
                cov.short_top_m, cov.short_bottom_m, s.layer_top_m, s.layer_bottom_m,
                std::floor(100 * (cov.short_bottom_m - cov.short_top_m) /
                           (s.layer_bottom_m - s.layer_top_m)),
                100 * s.min_layer_coverage, cov.short_cells_top_m, cov.short_cells_bottom_m,
                where.c_str(), cov.short_profiles, cov.short_profiles == 1 ? "" : "s");
  return text;
}

/// A bin 1 farther from the package, or cells longer, than any LADCP's
/// (blanking and one cell are 5-30 m, cells 1-32 m), named as the likely
/// cause of a profile that misses the layer: "; its bin 1 lies 655 m from
/// the package, its cells are 8 m" ("" if both are nearer than 100 m).
std::string binsTooFar(const LadcpCast& cast) {
  constexpr double kFarBinM = 100;
  if (cast.bins() < 2) return "";
  const double first = std::fabs(cast.bin_distance[0]);
  const double cell = std::fabs(cast.bin_distance[1] - cast.bin_distance[0]);
  if (!(first > kFarBinM) && !(cell > kFarBinM)) return "";
  char text[100];
  std::snprintf(text, sizeof text, "; its bin 1 lies %.0f m from the package, its cells are %.0f m",
                first, cell);
  return text;
}

/// Whether window w's virtual cast is usable, from the LADCP's coverage of
/// the comparison layer and the SADCP side.
void judgeWindow(const LadcpCast& cast, const SadcpProfiles& sadcp, const ReductionSettings& s,
                 const CastPlan::Window& win, int w, double coverage,
                 const std::string& span, const SadcpCoverage& cov, StationReduction* R) {
  if (coverage < s.min_layer_coverage) {
    R->cast_reason[w] = "LADCP covers only " + std::to_string(static_cast<int>(coverage * 100)) +
                        "% of the SADCP layer" + span + binsTooFar(cast);
    return;
  }
  R->ladcp_ok[w] = true;
  if (R->cast[w].sadcp_profiles == 0) R->cast_reason[w] = noSadcpReason(sadcp, s, win, w, cov, *R);
  else R->cast_ok[w] = true;
}

}  // namespace

StationReduction reduceStation(const LadcpCast& cast, double declination_deg,
                               const Navigation& nav, const SadcpProfiles& sadcp,
                               const ReductionSettings& s, const LadcpCast* second) {
  StationReduction R;
  R.ensembles_total = static_cast<int>(cast.ensembles());
  if (s.reference_bin_first < 1 || static_cast<std::size_t>(s.reference_bin_last) > cast.bins()) {
    R.ok = false;
    R.reason = "reduction.reference_bins [" + std::to_string(s.reference_bin_first) + ", " +
               std::to_string(s.reference_bin_last) + "] reach beyond the cast's " +
               std::to_string(cast.bins()) + " bins";
    return R;
  }
  CastPlan plan;
  try {
    plan = planCast(cast, nav, s);
  } catch (const std::exception& e) {
    R.ok = false;
    R.reason = e.what();
    return R;
  }
  R.ensembles_used = static_cast<int>(plan.ensemble.size());
  R.t_start = plan.edge.front();
  R.t_end = plan.edge.back();
  nav.positionAt(R.t_start, s.nav_max_gap_s, &R.lat, &R.lon);
  const auto ref = referenceBins(cast, s);
  summariseStation(cast, plan, ref, s, &R);
  if (second) {
    // the second head's own evidence, on its own ensembles and headings
    try {
      headOscillation(*second, planCast(*second, nav, s), s, &R.second_oscillation,
                      &R.second_oscillation_with_second);
    } catch (const std::exception& e) {
      R.second_oscillation.reason = R.second_oscillation_with_second.reason = e.what();
    }
  }

  const HeadSet H = headSet(cast, plan, second);
  const ShearLayout L = layoutShear(H, s);
  if (L.cells <= 0 || L.samples.empty()) {
    R.reason = "no shear data (no two adjacent good bins)" + noShearCause(H);
    return R;
  }
  const Eigen::Index Nw = static_cast<Eigen::Index>(H.total);
  const ShearOperators op = shearOperators(L, Nw);
  const Complex decl = std::polar(1.0, -declination_deg * kDegToRad);
  for (int w = 0; w < 3; ++w) {
    const CastPlan::Window& win = plan.window[w];
    VirtualCast& vc = R.cast[w];
    vc.window = static_cast<CastWindow>(w);
    vc.t_start = win.lo;
    vc.t_end = win.hi;
    if (!win.ok) {
      R.cast_reason[w] = win.reason;
      continue;
    }
    // the LADCP side over the depths the SADCP side covers (docs/design.md §3)
    const SadcpCoverage cov = sadcpSide(sadcp, s, win, &R, &vc);
    const ComparisonLayer layer = comparisonLayer(s, cov);
    noteComparedDepths(s, layer, !cov.top_m.empty(), &vc);
    double coverage = 0;
    const Eigen::VectorXd row = windowRow(cast, plan, w, ref, L, op, Nw, layer, s, &coverage);
    vc.drift = barotropicWindow(plan, w, s).drift;
    applyRow(H, row, decl, &vc);
    judgeWindow(cast, sadcp, s, win, w, coverage, profileSpan(L, layer, w), cov, &R);
  }
  const int mean = static_cast<int>(CastWindow::kMean);
  // a station without SADCP stays usable (its LADCP-only evidence, docs/design.md §14);
  // so does one whose mean window is not, if another window is: a recorder
  // that stopped on the way up leaves its down window (the run says so)
  R.ok = R.ladcp_ok[0] || R.ladcp_ok[1] || R.ladcp_ok[2];
  if (!R.ok) R.reason = "mean cast unusable: " + R.cast_reason[mean];
  return R;
}

}  // namespace compasscal
