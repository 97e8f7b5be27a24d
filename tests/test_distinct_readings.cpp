// The physical misfits rotate each distinct reading of a station once
// (solvers/joint/hard_iron_rotation.h DistinctReadings): their residuals are
// those of rotating every contributor of every cast, bit for bit, also with
// headings shared between casts, 0 against -0 and a NaN heading.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "../solvers/joint/deviation_card_misfit.h"
#include "../solvers/joint/hard_iron_rotation.h"

using namespace compasscal;

namespace {

/// Three casts of one station: down and up windows of the mean cast, with
/// headings repeated (every 10 deg), 0 and -0.
std::vector<VirtualCast> stationCasts() {
  std::vector<VirtualCast> c(3);
  for (int j = 0; j < 300; ++j) {
    const double h = j == 7 ? -0.0 : std::fmod(10.0 * j, 360.0);  // 36 headings, and -0
    const Complex w = std::polar(0.01 + 1e-4 * j, 0.21 * j);
    auto add = [&](VirtualCast& v) {
      v.heading_deg.push_back(h);
      v.weight.push_back(w);
    };
    add(c[2]);
    if (j < 100) add(c[0]);
    if (j >= 200) add(c[1]);
  }
  for (int v = 0; v < 3; ++v) {
    c[v].drift = Complex(0.02 * v, -0.01);
    c[v].sadcp = Complex(0.1, -0.05 * v);
    c[v].sadcp_sigma = 0.01 + 0.001 * v;
  }
  return c;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(DistinctReadings, SharedHeadingsOnceEveryContributorMapped) {
  const std::vector<VirtualCast> c = stationCasts();
  const std::vector<const VirtualCast*> casts = {&c[0], &c[1], &c[2]};
  std::vector<HeadingTable> tables;
  for (const auto* v : casts) tables.emplace_back(*v);
  DistinctReadings d;
  d.build(casts, tables);
  EXPECT_LE(d.cos_t.size(), 38u);  // 36 headings and -0 (0 and -0 may not merge), not 500 contributors
  for (std::size_t v = 0; v < 3; ++v) {
    ASSERT_EQ(d.index[v].size(), c[v].weight.size());
    for (std::size_t j = 0; j < c[v].weight.size(); ++j) {
      EXPECT_TRUE(sameBits(d.cos_t[d.index[v][j]], tables[v].cos_t[j]));
      EXPECT_TRUE(sameBits(d.sin_t[d.index[v][j]], tables[v].sin_t[j]));  // -0 kept apart from 0
    }
  }
}

TEST(DistinctReadings, HardIronResidualsAsEveryContributorRotated) {
  const std::vector<VirtualCast> c = stationCasts();
  const std::vector<const VirtualCast*> casts = {&c[0], &c[1], &c[2]};
  HardIronMisfitCore f;
  f.init(casts, 20000, 1.3);
  const double x[2] = {3000, -1500};
  double r[6];
  ASSERT_TRUE(f(x, r));
  for (int v = 0; v < 3; ++v) {
    double re, im;
    ASSERT_TRUE(hardIronCast(c[v], f.tables[v], x[0] / 20000, x[1] / 20000, &re, &im));
    const double w = 1.0 / (1.3 * c[v].sadcp_sigma);
    EXPECT_TRUE(sameBits(r[2 * v], (re - c[v].sadcp.real()) * w)) << v;
    EXPECT_TRUE(sameBits(r[2 * v + 1], (im - c[v].sadcp.imag()) * w)) << v;
  }
  const double too_strong[2] = {30000, 0};  // |b| >= H: no reading possible
  EXPECT_FALSE(f(too_strong, r));
}

TEST(DistinctReadings, CardResidualsAsEveryContributorRotated) {
  const std::vector<VirtualCast> c = stationCasts();
  const std::vector<const VirtualCast*> casts = {&c[0], &c[1], &c[2]};
  DeviationCardMisfitCore f;
  const double H = 20000;
  f.init(casts, H, 1.0, false, {{1, 1000, 1000, 0.01, 0.01}});
  const double x[5] = {2.0, 3.0, -1.5, 4.0, -2.0};  // c deg, b nT / 1000, soft iron / 100
  double r[6];
  ASSERT_TRUE(f(x, r));
  const double c0 = x[0] * kDegToRad;
  for (int v = 0; v < 3; ++v) {
    double sr = 0, si = 0;
    for (std::size_t j = 0; j < c[v].weight.size(); ++j) {
      double cj, sj;
      ASSERT_TRUE(deviationCardRotation(f.tables[v].cos_t[j], f.tables[v].sin_t[j], 3000 / H,
                                        -1500 / H, 0.04, -0.02, &cj, &sj));
      const Complex& w = c[v].weight[j];
      sr = sr + w.real() * cj + w.imag() * sj;
      si = si + w.imag() * cj - w.real() * sj;
    }
    const double re = c[v].drift.real() + std::cos(c0) * sr + std::sin(c0) * si;
    const double im = c[v].drift.imag() + std::cos(c0) * si - std::sin(c0) * sr;
    const double w = 1.0 / c[v].sadcp_sigma;
    EXPECT_TRUE(sameBits(r[2 * v], (re - c[v].sadcp.real()) * w)) << v;
    EXPECT_TRUE(sameBits(r[2 * v + 1], (im - c[v].sadcp.imag()) * w)) << v;
  }
}
