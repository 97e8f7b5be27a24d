#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <random>

#include "compasscal/reduce/cast_reduction.h"
#include "compasscal/core/navigation.h"
#include "compasscal/simulate/simulator.h"
#include "fixtures.h"

using namespace compasscal;

namespace {
struct Reduced {
  SimulatedCruise sim;
  Navigation nav;
  std::vector<StationReduction> red;
};
const Reduced& reducedCruise() {
  static Reduced r = [] {
    Reduced x;
    x.sim = simulateCruise(compasscal_test::smallScenario(8, 6000, -4000));
    x.nav = x.sim.navigation;
    for (std::size_t k = 0; k < x.sim.stations.size(); ++k)
      x.red.push_back(reduceStation(x.sim.stations[k].cast, x.sim.truth[k].declination_deg,
                                    x.nav, x.sim.sadcp, ReductionSettings()));
    return x;
  }();
  return r;
}
}  // namespace

// V_v(p) read off the explicit linear operators equals the ensemble-by-
// ensemble reprocessing of the rotated data, for random parameters.
TEST(CastReduction, OperatorsEqualFullReprocessing) {
  const Reduced& R = reducedCruise();
  std::mt19937 gen(17);
  std::uniform_real_distribution<double> U(-60, 60);
  const ReductionSettings s;
  double worst = 0;
  for (std::size_t k = 0; k < R.red.size(); ++k) {
    ASSERT_TRUE(R.red[k].ok) << R.red[k].reason;
    const LadcpCast& cast = R.sim.stations[k].cast;
    const CastPlan plan = planCast(cast, R.nav, s);
    for (int trial = 0; trial < 4; ++trial) {
      const HeadingModel p = trial == 3 ? HeadingModel::hardIron(5000, 7000, 18000)
                                        : HeadingModel::sinusoid(U(gen), U(gen));
      const auto full = processCast(cast, R.sim.truth[k].declination_deg, p, plan, s);
      for (int w = 0; w < 3; ++w) {
        const Complex op = R.red[k].cast[w].evaluate(p);
        worst = std::max(worst, std::abs(op - full[w]));
      }
    }
  }
  EXPECT_LT(worst, 1e-9) << "m/s";
}

// With the whole cast's barotropic reference (virtual_casts.barotropic:
// cast) the operators still equal the reprocessing, and the down and up
// casts differ from the mean cast by their shear profiles only: V_down +
// V_up = 2 V_mean for every correction (the mean cast's layer is the mean
// of the two profiles'), which the window's reference does not give.
TEST(CastReduction, CastBarotropicReferenceIsSharedByTheWindows) {
  const Reduced& R = reducedCruise();
  ReductionSettings s;
  s.barotropic = BarotropicReference::kCast;
  double worst = 0, closure = 0, closure_window = 0;
  for (std::size_t k = 0; k < R.sim.stations.size(); ++k) {
    const LadcpCast& cast = R.sim.stations[k].cast;
    const double decl = R.sim.truth[k].declination_deg;
    const StationReduction red = reduceStation(cast, decl, R.nav, R.sim.sadcp, s);
    ASSERT_TRUE(red.ok) << red.reason;
    const CastPlan plan = planCast(cast, R.nav, s);
    for (const HeadingModel& p : {HeadingModel::sinusoid(20, -35), HeadingModel::constant(7)}) {
      const auto full = processCast(cast, decl, p, plan, s);
      Complex V[3], W[3];
      for (int w = 0; w < 3; ++w) {
        V[w] = red.cast[w].evaluate(p);
        W[w] = R.red[k].cast[w].evaluate(p);
        worst = std::max(worst, std::abs(V[w] - full[w]));
      }
      closure = std::max(closure, std::abs(V[0] + V[1] - 2.0 * V[2]));
      closure_window = std::max(closure_window, std::abs(W[0] + W[1] - 2.0 * W[2]));
    }
    // every window carries the whole cast's ship drift
    EXPECT_EQ(red.cast[0].drift, red.cast[2].drift);
    EXPECT_EQ(red.cast[1].drift, red.cast[2].drift);
  }
  EXPECT_LT(worst, 1e-9) << "m/s";
  EXPECT_LT(closure, 1e-12) << "m/s";
  EXPECT_GT(closure_window, 1e-3) << "m/s";
}

// A package that trails the ship by 150 m (the simulator's package_lag_m,
// opposite to the ship's drift, building up on the way down and unwinding
// on the way up): taking the package to move with the ship over a window
// puts that offset over the window's length into the down and up casts,
// along the drift; the whole cast's reference, over which the package
// does start and end at the ship, does not.  At the true correction.
TEST(CastReduction, PackageTrailingTheShipBiasesOnlyTheWindowsOwnReference) {
  Scenario sc = compasscal_test::smallScenario(6, 6000, -4000, 11);
  sc.package_lag_m = 150;
  const SimulatedCruise sim = simulateCruise(sc);
  ReductionSettings cast_ref;
  cast_ref.barotropic = BarotropicReference::kCast;
  double window_rms = 0, cast_rms = 0;
  int n = 0;
  for (std::size_t k = 0; k < sim.stations.size(); ++k) {
    const LadcpCast& cast = sim.stations[k].cast;
    const double decl = sim.truth[k].declination_deg;
    const StationReduction a =
        reduceStation(cast, decl, sim.navigation, sim.sadcp, ReductionSettings());
    const StationReduction b = reduceStation(cast, decl, sim.navigation, sim.sadcp, cast_ref);
    for (int w : {0, 1}) {
      ASSERT_TRUE(a.cast_ok[w] && b.cast_ok[w]);
      window_rms += std::norm(a.cast[w].evaluate(sim.truth[k].model()) - a.cast[w].sadcp);
      cast_rms += std::norm(b.cast[w].evaluate(sim.truth[k].model()) - b.cast[w].sadcp);
      ++n;
    }
  }
  window_rms = std::sqrt(window_rms / n);
  cast_rms = std::sqrt(cast_rms / n);
  // 75-225 m over a 20-minute window is 6-19 cm/s
  EXPECT_GT(window_rms, 0.05) << "m/s";
  EXPECT_LT(cast_rms, 0.3 * window_rms) << "m/s";
}

// The LADCP's own estimate of the package's offset from the ship at the
// end of the down window and the start of the up window (packageOffset):
// against the simulator's offset sin(pi t / T) L, L its package_lag_m draw
// against the ship's drift (no swing here), at the true correction.
TEST(CastReduction, PackageOffsetFromTheShipIsTheSimulatedOne) {
  Scenario sc = compasscal_test::smallScenario(6, 6000, -4000, 11);
  sc.package_lag_m = 150;
  sc.pendulum_m = 0;
  const SimulatedCruise sim = simulateCruise(sc);
  const ReductionSettings s;
  double worst = 0;
  for (std::size_t k = 0; k < sim.stations.size(); ++k) {
    const LadcpCast& cast = sim.stations[k].cast;
    const TruthRow& tr = sim.truth[k];
    const CastPlan plan = planCast(cast, sim.navigation, s);
    std::array<Complex, 3> refs;
    processCast(cast, tr.declination_deg, tr.model(), plan, s, nullptr, nullptr, nullptr, nullptr,
                &refs);
    const PackageOffset o = packageOffset(plan, refs);
    const Complex L(tr.package_offset_east_m, tr.package_offset_north_m);
    ASSERT_GT(std::abs(L), 74.0);
    auto truthAt = [&](double t) { return std::sin(kPi * (t - tr.time) / tr.cast_s) * L; };
    const Complex down = truthAt(plan.window[0].hi), up = truthAt(plan.window[1].lo);
    worst = std::max({worst, std::abs(o.down_end_m - down) / std::abs(down),
                      std::abs(o.up_start_m - up) / std::abs(up)});
    EXPECT_NEAR(o.windowBiasMs(), std::max(std::abs(down) / o.down_s, std::abs(up) / o.up_s),
                0.2 * o.windowBiasMs());
  }
  EXPECT_LT(worst, 0.1);  // (0.037 when written)
}

// The compressed (moment) evaluation matches the direct sum on real reductions.
TEST(CastReduction, CompressedMatchesDirect) {
  const Reduced& R = reducedCruise();
  double worst = 0;
  for (const auto& red : R.red)
    for (int w = 0; w < 3; ++w)
      for (double a : {-70.0, -12.0, 33.0})
        for (double b : {-44.0, 5.0, 61.0})
          worst = std::max(worst, std::abs(red.cast[w].evaluate(HeadingModel::sinusoid(a, b)) -
                                           red.cast[w].evaluateSinusoid(a, b)));
  EXPECT_LT(worst, 1e-6);
}

// With the true correction the LADCP-SADCP misfit is at the noise level; the
// uncorrected data are far off (the spurious field is 40% of H here).
TEST(CastReduction, TrueCorrectionReachesNoiseLevel) {
  const Reduced& R = reducedCruise();
  double rms_true = 0, rms_orig = 0, sig = 0;
  int n = 0;
  for (std::size_t k = 0; k < R.red.size(); ++k) {
    const VirtualCast& vc = R.red[k].cast[static_cast<int>(CastWindow::kMean)];
    rms_true += std::norm(vc.evaluate(R.sim.truth[k].model()) - vc.sadcp);
    rms_orig += std::norm(vc.evaluateConstant(0) - vc.sadcp);
    sig += vc.sadcp_sigma * vc.sadcp_sigma;
    ++n;
  }
  rms_true = std::sqrt(rms_true / n);
  rms_orig = std::sqrt(rms_orig / n);
  sig = std::sqrt(sig / n);
  // noise: SADCP sigma ~1 cm/s, LADCP ping noise 3 cm/s averaged over
  // hundreds of ensembles, plus the package lag: expect a few cm/s at most
  EXPECT_LT(rms_true, 0.03);
  EXPECT_GT(rms_orig, 4 * rms_true);
  EXPECT_LT(sig, 0.02);
}

TEST(CastReduction, DiagnosticsAreSane) {
  const Reduced& R = reducedCruise();
  for (std::size_t k = 0; k < R.red.size(); ++k) {
    const auto& red = R.red[k];
    EXPECT_GT(red.ensembles_used, 500);
    EXPECT_GT(red.max_depth_m, 590);
    EXPECT_GT(red.flow_past_package_ms, 0.0);
    if (R.sim.truth[k].package == "spin") {
      EXPECT_GT(std::fabs(red.package_turns), 3.0);
    }
    for (int w = 0; w < 3; ++w) EXPECT_TRUE(red.cast_ok[w]) << red.cast_reason[w];
    EXPECT_GE(red.cast[0].sadcp_profiles, 3);
  }
}

TEST(CastReduction, SkipsUnusableCastWithReason) {
  const Reduced& R = reducedCruise();
  LadcpCast tiny = R.sim.stations[0].cast;
  tiny.time.resize(5);
  tiny.depth.resize(5);
  tiny.heading.resize(5);
  const auto red = reduceStation(tiny, 0, R.nav, R.sim.sadcp, ReductionSettings());
  EXPECT_FALSE(red.ok);
  EXPECT_NE(red.reason.find("usable ensembles"), std::string::npos) << red.reason;
  // a cast outside the navigation record
  LadcpCast late = R.sim.stations[0].cast;
  for (double& t : late.time) t += 86400 * 365;
  const auto red2 = reduceStation(late, 0, R.nav, R.sim.sadcp, ReductionSettings());
  EXPECT_FALSE(red2.ok);
  EXPECT_NE(red2.reason.find("navigation"), std::string::npos) << red2.reason;
}

// A recorder that stopped on the way up (memory full, a battery): the cast
// ends a quarter of the way back, far below the SADCP layer.  The station
// stays usable on its down window, which is the whole cast's down virtual
// cast to rounding; the up and mean windows say why they are not, naming
// the depths each profile spans.
TEST(CastReduction, CastCutShortOnTheWayUpKeepsItsDownWindow) {
  const Reduced& R = reducedCruise();
  const LadcpCast& full = R.sim.stations[2].cast;
  const std::size_t J = full.ensembles(), B = full.bins();
  std::size_t bottom = 0;  // the deepest ensemble (depth may hold NaN)
  for (std::size_t j = 0; j < J; ++j)
    if (full.depth[j] > full.depth[bottom] || !(full.depth[bottom] == full.depth[bottom]))
      bottom = j;
  const std::size_t n = bottom + (J - bottom) / 4;
  ASSERT_GT(n, bottom);
  LadcpCast cut = full;
  for (auto* x : {&cut.time, &cut.depth, &cut.heading, &cut.pitch, &cut.roll})
    if (x->size() == J) x->resize(n);
  for (auto* x : {&cut.u, &cut.v, &cut.w})
    if (x->size() == J * B) x->resize(n * B);
  ASSERT_GT(cut.depth.back(), 300.0) << "the cut must leave the up cast below the layer";
  const double decl = R.sim.truth[2].declination_deg;
  // a down window that ends before the bottom (the default 1200 s reaches
  // past it on this 1160 m cast, and what follows the bottom is referenced
  // to the up profile, which the cut shortens)
  ReductionSettings s;
  s.down_window_s = 600;
  const StationReduction red = reduceStation(cut, decl, R.nav, R.sim.sadcp, s);
  const StationReduction whole = reduceStation(full, decl, R.nav, R.sim.sadcp, s);
  const int d = static_cast<int>(CastWindow::kDown), u = static_cast<int>(CastWindow::kUp),
            m = static_cast<int>(CastWindow::kMean);
  EXPECT_TRUE(red.ok) << red.reason;
  EXPECT_TRUE(red.cast_ok[d]) << red.cast_reason[d];
  EXPECT_FALSE(red.ladcp_ok[u]);
  EXPECT_FALSE(red.ladcp_ok[m]);
  EXPECT_NE(red.cast_reason[u].find("LADCP covers only 0% of the SADCP layer"), std::string::npos)
      << red.cast_reason[u];
  EXPECT_NE(red.cast_reason[m].find("the mean window's down profile spans"), std::string::npos)
      << red.cast_reason[m];
  EXPECT_NE(red.cast_reason[m].find(", its up profile"), std::string::npos) << red.cast_reason[m];
  // the down virtual cast is the uncut cast's
  const VirtualCast& a = red.cast[d];
  const VirtualCast& b = whole.cast[d];
  EXPECT_NEAR(std::abs(a.sadcp - b.sadcp), 0.0, 1e-12);
  double worst = 0;
  for (double ea : {-40.0, 0.0, 25.0})
    for (double eb : {-30.0, 10.0})
      worst = std::max(worst, std::abs(a.evaluate(HeadingModel::sinusoid(ea, eb)) -
                                       b.evaluate(HeadingModel::sinusoid(ea, eb))));
  EXPECT_LT(worst, 1e-9) << "m/s";
  EXPECT_GT(std::abs(b.evaluate(HeadingModel::sinusoid(25, 10)) -
                     b.evaluate(HeadingModel::sinusoid(0, 0))),
            1e-3);  // the comparison above can tell models apart
}

TEST(CastReduction, SadcpWindowMeanAndError) {
  SadcpProfiles s;
  s.cells = 2;
  for (int k = 0; k < 4; ++k) {
    s.time.push_back(100.0 * k);
    s.lat.push_back(0);
    s.lon.push_back(0);
    for (int c = 0; c < 2; ++c) {
      s.depth.push_back(50 + 100 * c);
      s.u.push_back(k % 2 ? 0.2 : 0.0);
      s.v.push_back(0.1);
    }
  }
  Complex m;
  double sigma;
  EXPECT_EQ(sadcpWindowMean(s, 0, 300, 0, 200, 0.01, &m, &sigma), 4);
  EXPECT_NEAR(m.real(), 0.1, 1e-12);
  EXPECT_NEAR(m.imag(), 0.1, 1e-12);
  // profile means u = 0, .2, 0, .2: var_u = 0.04/3, var_v = 0; per component
  // mean variance (0.04/3)/2, standard error over 4 profiles
  EXPECT_NEAR(sigma, std::sqrt(0.04 / 3 / 2 / 4 + 1e-4), 1e-12);
  EXPECT_EQ(sadcpWindowMean(s, 5000, 6000, 0, 200, 0.01, &m, &sigma), 0);
  // a time slack widens the window; a distance limit drops far profiles
  EXPECT_EQ(sadcpWindowMean(s, 150, 160, 0, 200, 0.01, &m, &sigma, SadcpMatch{60, 0, NAN, NAN}), 2);
  EXPECT_EQ(sadcpWindowMean(s, 0, 300, 0, 200, 0.01, &m, &sigma, SadcpMatch{0, 1000, 0.0, 0.0}), 4);
  EXPECT_EQ(sadcpWindowMean(s, 0, 300, 0, 200, 0.01, &m, &sigma, SadcpMatch{0, 1000, 1.0, 0.0}), 0);
  // a profile without a position (a fill read as NaN, in lat or lon alone)
  // is left out where others have one; with none positioned, time decides
  SadcpProfiles one_lost = s;
  one_lost.lon[1] = NAN;
  EXPECT_EQ(sadcpWindowMean(one_lost, 0, 300, 0, 200, 0.01, &m, &sigma, SadcpMatch{0, 1000, 0.0, 0.0}), 3);
  EXPECT_NEAR(m.real(), 0.2 / 3, 1e-12);  // u = 0, 0, 0.2 of profiles 0, 2, 3
  SadcpProfiles none = s;
  for (std::size_t k = 0; k < 4; ++k) none.lat[k] = NAN;
  EXPECT_EQ(sadcpWindowMean(none, 0, 300, 0, 200, 0.01, &m, &sigma, SadcpMatch{0, 1000, 0.0, 0.0}), 4);
}

namespace {
/// The SADCP with every cell deeper than bottom_m set bad (an instrument
/// whose range ends there), in profiles k with k % every == 0.
SadcpProfiles sadcpReaching(const SadcpProfiles& in, double bottom_m, std::size_t every = 1) {
  SadcpProfiles s = in;
  for (std::size_t k = 0; k < s.profiles(); k += every)
    for (std::size_t c = 0; c < s.cells; ++c)
      if (s.depth[k * s.cells + c] > bottom_m) s.u[k * s.cells + c] = s.v[k * s.cells + c] = NAN;
  return s;
}
}  // namespace

// An SADCP reaching only part of the comparison layer is compared over the
// depths it covers, on both sides (docs/design.md §3): its cells every 8 m
// from 20 m, range ending at 200 m (last good cell 196 m), with the layer
// [30, 300] give the same virtual casts as the full SADCP with the layer
// [30, 200] (200 = 196 + half a cell: the SADCP cells 36..196 and the LADCP
// over 30..200 in both), to rounding.  Before, the LADCP side was averaged
// over 30..300 against the SADCP's 36..196.
TEST(CastReduction, SadcpCoveringPartOfTheLayerIsComparedOverItsDepths) {
  const Reduced& R = reducedCruise();
  ASSERT_DOUBLE_EQ(R.sim.sadcp.depth[1] - R.sim.sadcp.depth[0], 8.0);
  ASSERT_DOUBLE_EQ(R.sim.sadcp.depth[0], 20.0);
  const SadcpProfiles shallow = sadcpReaching(R.sim.sadcp, 200);
  ReductionSettings narrow;
  narrow.layer_bottom_m = 200;
  const HeadingModel p = HeadingModel::sinusoid(7, -4);
  double worst = 0, shift = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    const LadcpCast& cast = R.sim.stations[k].cast;
    const double decl = R.sim.truth[k].declination_deg;
    const StationReduction a = reduceStation(cast, decl, R.nav, shallow, ReductionSettings());
    const StationReduction b = reduceStation(cast, decl, R.nav, R.sim.sadcp, narrow);
    for (int w = 0; w < 3; ++w) {
      ASSERT_TRUE(a.cast_ok[w]) << a.cast_reason[w];
      ASSERT_TRUE(b.cast_ok[w]) << b.cast_reason[w];
      EXPECT_EQ(a.cast[w].sadcp_profiles, b.cast[w].sadcp_profiles);
      // the compared depths and their share of the layer, as the run warns them
      EXPECT_DOUBLE_EQ(a.cast[w].sadcp_top_m, 30.0);
      EXPECT_DOUBLE_EQ(a.cast[w].sadcp_bottom_m, 200.0);
      EXPECT_DOUBLE_EQ(a.cast[w].sadcp_layer_share, 170.0 / 270.0);
      EXPECT_DOUBLE_EQ(R.red[k].cast[w].sadcp_layer_share, 1.0);
      EXPECT_DOUBLE_EQ(R.red[k].cast[w].sadcp_bottom_m, 300.0);
      const Complex da = a.cast[w].evaluate(p) - a.cast[w].sadcp;
      const Complex db = b.cast[w].evaluate(p) - b.cast[w].sadcp;
      worst = std::max(worst, std::abs(da - db));
      // the whole layer's LADCP differs (the simulated shear is not zero)
      shift = std::max(shift, std::abs(a.cast[w].evaluate(p) - R.red[k].cast[w].evaluate(p)));
    }
  }
  EXPECT_LT(worst, 1e-12) << "m/s";
  EXPECT_GT(shift, 1e-4) << "m/s";
}

// Where the window's profiles cover the layer differently (every other one
// ends at 200 m), the LADCP side is the mean over the profiles of the LADCP
// over each one's span, as the SADCP side is the mean of their means: with
// n profiles of which m short, V = ((n - m) V[30, 300] + m V[30, 200]) / n.
TEST(CastReduction, SadcpProfilesOfDifferentSpansAreEachMatched) {
  const Reduced& R = reducedCruise();
  const SadcpProfiles mixed = sadcpReaching(R.sim.sadcp, 200, 2);
  ReductionSettings narrow;
  narrow.layer_bottom_m = 200;
  const HeadingModel p = HeadingModel::sinusoid(7, -4);
  const LadcpCast& cast = R.sim.stations[1].cast;
  const double decl = R.sim.truth[1].declination_deg;
  const StationReduction a = reduceStation(cast, decl, R.nav, mixed, ReductionSettings());
  const StationReduction b = reduceStation(cast, decl, R.nav, R.sim.sadcp, narrow);
  for (int w = 0; w < 3; ++w) {
    ASSERT_TRUE(a.cast_ok[w]) << a.cast_reason[w];
    SadcpCoverage cov;
    Complex mean;
    double sigma;
    const int n = sadcpWindowMean(mixed, a.cast[w].t_start, a.cast[w].t_end, 30, 300, 0.01, &mean,
                                  &sigma, SadcpMatch{0, 20000, a.lat, a.lon, 0.5}, &cov);
    ASSERT_EQ(n, a.cast[w].sadcp_profiles);
    const double m = static_cast<double>(std::count(cov.bottom_m.begin(), cov.bottom_m.end(), 200.0));
    ASSERT_GT(m, 0);
    ASSERT_LT(m, n);
    const Complex expect = ((n - m) * R.red[1].cast[w].evaluate(p) + m * b.cast[w].evaluate(p)) / double(n);
    EXPECT_LT(std::abs(a.cast[w].evaluate(p) - expect), 1e-12) << "window " << w;
    EXPECT_NEAR(a.cast[w].sadcp_layer_share, ((n - m) + m * 170.0 / 270.0) / n, 1e-14);
  }
}

// An SADCP covering less than min_layer_coverage of the layer (range ending
// at 46 m: good cells 36 and 44 m in the layer, 30-48 m of 30-300 m, 6%) is
// not compared: the windows have no SADCP, with a reason naming its span
// and the layer; the LADCP-only evidence remains.
TEST(CastReduction, SadcpCoveringTooLittleOfTheLayerIsNotCompared) {
  const Reduced& R = reducedCruise();
  const SadcpProfiles shallow = sadcpReaching(R.sim.sadcp, 46);
  const StationReduction a = reduceStation(R.sim.stations[0].cast, R.sim.truth[0].declination_deg,
                                           R.nav, shallow, ReductionSettings());
  ASSERT_TRUE(a.ok) << a.reason;
  EXPECT_FALSE(a.hasSadcp());
  for (int w = 0; w < 3; ++w) {
    EXPECT_TRUE(a.ladcp_ok[w]);
    EXPECT_NE(a.cast_reason[w].find("the SADCP covers only 30-48 m of the 30-300 m layer (6%, at "
                                    "least 50% needed; good cells in it at 36-44 m)"),
              std::string::npos)
        << a.cast_reason[w];
  }
}

// An SADCP of one cell per profile (a cell at about 100 m) says nothing of
// its extent, so it stands for the whole layer, as before the spans: the
// same virtual casts as a full SADCP whose every cell holds that cell's
// velocity.  With the spans taken from the cell spacing, which one cell
// does not have, it covered 0% and no station had an SADCP.
TEST(CastReduction, SadcpOfOneCellStandsForTheLayer) {
  const Reduced& R = reducedCruise();
  const SadcpProfiles& full = R.sim.sadcp;
  std::size_t c100 = 0;
  for (std::size_t c = 0; c < full.cells; ++c)
    if (std::fabs(full.depth[c] - 100) < std::fabs(full.depth[c100] - 100)) c100 = c;
  SadcpProfiles one = full, uniform = full;
  one.cells = 1;
  one.depth.clear();
  one.u.clear();
  one.v.clear();
  for (std::size_t k = 0; k < full.profiles(); ++k) {
    const std::size_t i = k * full.cells + c100;
    one.depth.push_back(full.depth[i]);
    one.u.push_back(full.u[i]);
    one.v.push_back(full.v[i]);
    for (std::size_t c = 0; c < full.cells; ++c) {
      uniform.u[k * full.cells + c] = full.u[i];
      uniform.v[k * full.cells + c] = full.v[i];
    }
  }
  const HeadingModel p = HeadingModel::sinusoid(7, -4);
  const LadcpCast& cast = R.sim.stations[0].cast;
  const double decl = R.sim.truth[0].declination_deg;
  const StationReduction a = reduceStation(cast, decl, R.nav, one, ReductionSettings());
  const StationReduction b = reduceStation(cast, decl, R.nav, uniform, ReductionSettings());
  ASSERT_TRUE(a.hasSadcp()) << a.cast_reason[2];
  for (int w = 0; w < 3; ++w) {
    ASSERT_TRUE(a.cast_ok[w]) << a.cast_reason[w];
    ASSERT_TRUE(b.cast_ok[w]) << b.cast_reason[w];
    EXPECT_EQ(a.cast[w].sadcp_profiles, b.cast[w].sadcp_profiles);
    EXPECT_LT(std::abs(a.cast[w].sadcp - b.cast[w].sadcp), 1e-12) << "window " << w;
    EXPECT_LT(std::abs(a.cast[w].evaluate(p) - b.cast[w].evaluate(p)), 1e-12) << "window " << w;
  }
}

// What made a cast's bins unusable is named: bins all at one distance from
// the package (a cell size of 0) leave no shear; a bin 1 655 m from the
// package leaves the profile below the layer.
TEST(CastReduction, UnusableBinsAreNamed) {
  const Reduced& R = reducedCruise();
  const double decl = R.sim.truth[0].declination_deg;
  LadcpCast flat = R.sim.stations[0].cast;
  const double d0 = flat.bin_distance[0];
  flat.bin_distance.assign(flat.bins(), d0);
  const StationReduction a = reduceStation(flat, decl, R.nav, R.sim.sadcp, ReductionSettings());
  ASSERT_FALSE(a.ok);
  char said[120];
  std::snprintf(said, sizeof said,
                "lie at one depth (bin 1 at %g m, bin 2 at %g m from the package: a cell size of 0?)",
                d0, d0);
  EXPECT_EQ(a.reason.rfind("no shear data (no two adjacent good bins): all ", 0), 0u) << a.reason;
  EXPECT_NE(a.reason.find(said), std::string::npos) << a.reason;
  LadcpCast far = R.sim.stations[0].cast;
  const double cell = far.bin_distance[1] - far.bin_distance[0];
  for (double& d : far.bin_distance) d += 655.0 - d0;
  const StationReduction b = reduceStation(far, decl, R.nav, R.sim.sadcp, ReductionSettings());
  ASSERT_FALSE(b.ok);
  std::snprintf(said, sizeof said, "; its bin 1 lies 655 m from the package, its cells are %.0f m",
                cell);
  EXPECT_NE(b.reason.find("LADCP covers only 0% of the SADCP layer"), std::string::npos) << b.reason;
  EXPECT_NE(b.reason.find(said), std::string::npos) << b.reason;
  // a regular cast's reason does not blame its bins
  EXPECT_EQ(R.red[0].cast_reason[0].find("its bin 1"), std::string::npos);
}

// With a second head (bins above the package) the operators still equal the
// ensemble-by-ensemble reprocessing, and its ensembles join every virtual cast.
TEST(CastReduction, SecondHeadOperatorsEqualReprocessing) {
  const Reduced& R = reducedCruise();
  const LadcpCast& down = R.sim.stations[1].cast;
  LadcpCast up = down;  // a synthetic up-looker: other times, bins above
  up.head = "up";
  up.looks_down = false;
  for (double& t : up.time) t += 0.7;
  for (double& h : up.heading) h = wrap360(h + 37.0);
  const ReductionSettings s;
  const StationReduction red =
      reduceStation(down, R.sim.truth[1].declination_deg, R.nav, R.sim.sadcp, s, &up);
  ASSERT_TRUE(red.ok) << red.reason;
  const StationReduction one =
      reduceStation(down, R.sim.truth[1].declination_deg, R.nav, R.sim.sadcp, s);
  EXPECT_GT(red.cast[2].weight.size(), one.cast[2].weight.size() + 500);
  const CastPlan plan = planCast(down, R.nav, s);
  double worst = 0;
  for (const HeadingModel& p : {HeadingModel::sinusoid(25, -40), HeadingModel::constant(12),
                                HeadingModel::hardIron(-3000, 6000, 18000)}) {
    const auto full = processCast(down, R.sim.truth[1].declination_deg, p, plan, s, nullptr,
                                  nullptr, &up);
    for (int w = 0; w < 3; ++w) worst = std::max(worst, std::abs(red.cast[w].evaluate(p) - full[w]));
  }
  EXPECT_LT(worst, 1e-9);
}

// A package spins evenly in its true heading, so its measured headings
// sample C unevenly (density 1 + dC/dtheta).  With soft iron (a second
// harmonic of 5 deg beside a first of 23 deg) the regression on the first
// harmonic alone takes up their product: the stations'
// median error is 0.7 deg.  With reduction.oscillation_harmonics: second the
// second harmonic is regressed as a nuisance and the estimate is the first
// harmonic of C over the measured heading, the simulator's truth
// (docs/design.md §3).
TEST(CastReduction, HeadingOscillationIsUnbiasedBesideASecondHarmonicWhenItIsRegressed) {
  const std::string text =
      "scenario: softiron_spin\nseed: 11\nstart_time: 2001-05-01T00:00:00Z\n"
      "station_interval_h: 3\ntrack: [[50, -30], [52, -32]]\n"
      "magnetic: {horizontal_field_nT: 18000, declination_deg: -12.5}\n"
      "compasses:\n"
      "  - {name: C1, stations: 60, spurious_field_nT: {forward: [6000, 6000], "
      "starboard: [-4000, -4000]}, soft_iron: {start: [0.10, 0.04, -0.03, -0.08]}, "
      "mounting_deg: 3}\n"
      "cast: {depth_m: [600, 1200], ensemble_s: 2.0, noise_m_s: 0.01, dropout: 0.02}\n"
      "sadcp: {noise_m_s: 0.01}\n"
      "package: {spin_probability_slow: 1, spin_probability_fast: 1}\n"
      "drift: {mean_m_s: 0.4, sd_m_s: 0.1}\n";
  const SimulatedCruise sim = simulateCruise(scenarioFromYaml(YAML::Load(text), "softiron", "."));
  ASSERT_GT(std::hypot(sim.truth[0].a2_deg, sim.truth[0].b2_deg), 4.0);
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  // the median errors of (a, b) over the stations with the evidence, deg
  auto medianErrors = [&](bool second_harmonic) {
    ReductionSettings s;
    s.oscillation_harmonics =
        second_harmonic ? OscillationHarmonics::kSecond : OscillationHarmonics::kFirst;
    std::vector<double> ea, eb;
    for (std::size_t k = 0; k < sim.stations.size(); ++k) {
      const StationReduction r = reduceStation(sim.stations[k].cast, sim.truth[k].declination_deg,
                                               sim.navigation, sim.sadcp, s);
      if (!r.oscillation.ok) continue;
      ea.push_back(r.oscillation.a_deg - sim.truth[k].a_deg);
      eb.push_back(r.oscillation.b_deg - sim.truth[k].b_deg);
    }
    EXPECT_GE(ea.size(), 50u);
    return std::make_pair(median(ea), median(eb));
  };
  const auto first_only = medianErrors(false);
  EXPECT_GT(std::max(std::abs(first_only.first), std::abs(first_only.second)), 0.5)
      << "the bias the second harmonic's regressors remove";
  const auto both = medianErrors(true);
  EXPECT_LT(std::abs(both.first), 0.3) << "median error of a, deg";
  EXPECT_LT(std::abs(both.second), 0.3) << "median error of b, deg";
}

// docs/design.md §3's second source of information, from the LADCP alone: on
// spinning packages in a steady flow past them, the oscillation of the flow
// direction with heading gives (a, b), phase included, without the SADCP.
TEST(CastReduction, HeadingOscillationRecoversSinusoidOnSpinningCasts) {
  const SimulatedCruise sim = simulateCruise(compasscal_test::smallScenario(
      8, 5000, -3000, 5, 0.03,
      "package: {spin_probability_slow: 1, spin_probability_fast: 1}\n"
      "drift: {mean_m_s: 0.4, sd_m_s: 0.1}\n"));
  int ok = 0, within = 0;
  std::vector<double> err;
  for (std::size_t k = 0; k < sim.stations.size(); ++k) {
    const StationReduction r = reduceStation(sim.stations[k].cast, sim.truth[k].declination_deg,
                                             sim.navigation, sim.sadcp, ReductionSettings());
    const HeadingOscillation& o = r.oscillation;
    if (!o.ok) continue;
    ++ok;
    const double det = o.info[0] * o.info[2] - o.info[1] * o.info[1];
    const double da = o.a_deg - sim.truth[k].a_deg, db = o.b_deg - sim.truth[k].b_deg;
    // Mahalanobis distance^2 against chi-square(2) at 99.9%
    const double d2 = (o.info[0] * da * da + 2 * o.info[1] * da * db + o.info[2] * db * db);
    within += d2 < 13.8;
    err.push_back(std::hypot(da, db));
    (void)det;
  }
  EXPECT_GE(ok, 6);
  // most stations agree with the truth within their uncertainty; one whose
  // flow turned with the package can be confidently wrong (the joint fit
  // takes this evidence under a Cauchy loss)
  EXPECT_GE(within, ok - 1);
  std::sort(err.begin(), err.end());
  EXPECT_LT(err[err.size() / 2], 2.0) << "median error, deg";
  // a kiting package gives no such evidence (its heading follows the flow)
  const SimulatedCruise kite = simulateCruise(compasscal_test::smallScenario(
      3, 5000, -3000, 6, 0.03,
      "package: {spin_probability_slow: 0, spin_probability_fast: 0}\n"
      "drift: {mean_m_s: 0.4, sd_m_s: 0.1}\n"));
  for (std::size_t k = 0; k < kite.stations.size(); ++k) {
    const StationReduction r = reduceStation(kite.stations[k].cast, kite.truth[k].declination_deg,
                                             kite.navigation, kite.sadcp, ReductionSettings());
    EXPECT_FALSE(r.oscillation.ok) << r.oscillation.reason;
    // the reason says how many ensembles counted (stations.csv osc_note)
    if (r.oscillation.ensembles < 200) {
      EXPECT_EQ(r.oscillation.reason.rfind(std::to_string(r.oscillation.ensembles) +
                                               " ensembles with flow past a spinning package",
                                           0),
                0u)
          << r.oscillation.reason;
    }
  }
}
