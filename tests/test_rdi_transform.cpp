// Tests of the RDI coordinate transformations: dolfyn's rotations of
// RDI_test01 and the properties of RDI's formulas.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>

#include "compasscal/core/conventions.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/io/pd0_writer.h"
#include "compasscal/io/rdi_transform.h"
#include "pd0_test_util.h"

using namespace compasscal;
using pd0test::Diff;
using pd0test::readNc;

namespace {

Diff compareVel(const std::string& nc, const Pd0Velocities& v) {
  const pd0test::NcArray a = readNc(nc, "vel");
  const std::size_t nk = a.shape[0], nr = a.shape[1], nt = a.shape[2];
  EXPECT_EQ(nr, v.cells);
  EXPECT_EQ(nt, v.ensembles);
  Diff d;
  for (std::size_t k = 0; k < nk && k < 4; ++k)
    for (std::size_t c = 0; c < nr; ++c)
      for (std::size_t j = 0; j < nt; ++j) d.add(v.at(j, c, k), a.data[(k * nr + c) * nt + j]);
  return d;
}

void report(const std::string& what, const Diff& d) {
  std::cout << "[agreement] " << what << ": max|diff| = " << d.max_abs << " over " << d.compared
            << " values, NaN mismatches " << d.nan_mismatch << "\n";
}

}  // namespace

TEST(RdiTransform, BeamToInstrumentMatchesDolfyn) {
  PD0_REQUIRE_DATA("pd0/RDI_test01.000");
  const Pd0File f = readPd0File(data_path);
  Pd0TransformOptions four;
  four.three_beam = false;  // dolfyn uses 4-beam solutions only
  const Pd0Velocities inst = toInstrumentVelocities(f, four);
  const Diff d = compareVel(pd0test::dataDir() + "/pd0/expected/RDI_test01_rotate_beam2inst.nc", inst);
  report("RDI_test01 beam->inst vel (m/s)", d);
  EXPECT_GT(d.compared, 3000u);
  EXPECT_LT(d.max_abs, 1e-6);
  EXPECT_EQ(d.nan_mismatch, 0u);
  // dolfyn's stored beam2inst matrix is RDI's convex 20 deg matrix.
  const pd0test::NcArray m =
      readNc(pd0test::dataDir() + "/pd0/expected/RDI_test01.nc", "beam2inst_orientmat");
  const Matrix4 b = beamToInstrumentMatrix(20.0, true);
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(b[i][k], m.data[i * 4 + k], 1e-6);
}

TEST(RdiTransform, InstrumentToEarthMatchesDolfynUpLooker) {
  PD0_REQUIRE_DATA("pd0/RDI_test01.000");
  const Pd0File f = readPd0File(data_path);
  ASSERT_TRUE(f.config.looks_up);
  Pd0TransformOptions four;
  four.three_beam = false;
  const Pd0Velocities earth = toEarthVelocities(f, four);
  const Diff d = compareVel(pd0test::dataDir() + "/pd0/expected/RDI_test01_rotate_inst2earth.nc", earth);
  report("RDI_test01 inst->earth vel (m/s)", d);
  EXPECT_GT(d.compared, 3000u);
  EXPECT_LT(d.max_abs, 1e-6);
  EXPECT_EQ(d.nan_mismatch, 0u);
  // dolfyn's orientmat(earth, inst, time) holds the transpose of our M
  // (its element [i][k] = M[k][i]): it rotates earth -> instrument.
  const pd0test::NcArray om = readNc(pd0test::dataDir() + "/pd0/expected/RDI_test01.nc", "orientmat");
  const std::size_t nt = om.shape[2];
  double worst = 0;
  for (std::size_t j = 0; j < nt; ++j) {
    const Pd0Ensemble& e = f.ensembles[j];
    const Matrix3 m = instrumentToEarthMatrix(e.heading_deg, e.pitch_deg, e.roll_deg, true);
    for (std::size_t a = 0; a < 3; ++a)
      for (std::size_t b = 0; b < 3; ++b)
        worst = std::max(worst, std::fabs(m[b][a] - om.data[(a * 3 + b) * nt + j]));
  }
  std::cout << "[agreement] RDI_test01 orientmat vs M: max|diff| = " << worst << "\n";
  EXPECT_LT(worst, 1e-6);
  // The other choices are measurably different on this file.
  const Pd0Ensemble& e = f.ensembles[0];
  const Matrix3 mu = instrumentToEarthMatrix(e.heading_deg, e.pitch_deg, e.roll_deg, true);
  const Matrix3 md = instrumentToEarthMatrix(e.heading_deg, e.pitch_deg, e.roll_deg, false);
  EXPECT_GT(std::fabs(mu[2][2] - md[2][2]), 1.9);  // up: z flips
}

TEST(RdiTransform, ThreeBeamSolutionAgreesWithFourBeamWhenErrorIsZero) {
  // Build beam velocities of a known instrument-frame flow with zero error.
  const double th = 20.0 * kDegToRad;
  const double x = 0.3, y = -0.2, z = 0.05;
  // Inverse of RDI's convex formulas for e = 0.
  const double b1 = x * std::sin(th) + z * std::cos(th);
  const double b2 = -x * std::sin(th) + z * std::cos(th);
  const double b3 = -y * std::sin(th) + z * std::cos(th);
  const double b4 = y * std::sin(th) + z * std::cos(th);
  const Vector4 full = beamToInstrument({b1, b2, b3, b4}, 20.0, true, true);
  EXPECT_NEAR(full[0], x, 1e-12);
  EXPECT_NEAR(full[1], y, 1e-12);
  EXPECT_NEAR(full[2], z, 1e-12);
  EXPECT_NEAR(full[3], 0.0, 1e-12);
  for (int bad = 0; bad < 4; ++bad) {
    Vector4 b{b1, b2, b3, b4};
    b[bad] = NAN;
    const Vector4 three = beamToInstrument(b, 20.0, true, true);
    EXPECT_NEAR(three[0], x, 1e-12) << bad;
    EXPECT_NEAR(three[1], y, 1e-12) << bad;
    EXPECT_NEAR(three[2], z, 1e-12) << bad;
    EXPECT_TRUE(std::isnan(three[3]));
    const Vector4 none = beamToInstrument(b, 20.0, true, false);
    EXPECT_TRUE(std::isnan(none[0]));
  }
  Vector4 two{b1, NAN, NAN, b4};
  EXPECT_TRUE(std::isnan(beamToInstrument(two, 20.0, true, true)[0]));
  // Concave flips the horizontal components.
  const Vector4 cc = beamToInstrument({b1, b2, b3, b4}, 20.0, false, true);
  EXPECT_NEAR(cc[0], -x, 1e-12);
  EXPECT_NEAR(cc[1], -y, 1e-12);
  EXPECT_NEAR(cc[2], z, 1e-12);
}

TEST(RdiTransform, EarthMatrixIsARotationWithRdiConventions) {
  // Level, heading 0: identity for a down-looker.
  Matrix3 m = instrumentToEarthMatrix(0, 0, 0, false);
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(m[i][k], i == k ? 1.0 : 0.0, 1e-15);
  // Heading 90: instrument Y (towards beam 3) points east.
  m = instrumentToEarthMatrix(90, 0, 0, false);
  const Vector4 e = instrumentToEarth({0, 1, 0, 0.1}, m);
  EXPECT_NEAR(e[0], 1.0, 1e-12);
  EXPECT_NEAR(e[1], 0.0, 1e-12);
  EXPECT_NEAR(e[3], 0.1, 1e-15);
  // Up-looker, level: X and Z flip (roll 180 deg), Y stays.
  m = instrumentToEarthMatrix(0, 0, 0, true);
  EXPECT_NEAR(m[0][0], -1.0, 1e-12);
  EXPECT_NEAR(m[1][1], 1.0, 1e-12);
  EXPECT_NEAR(m[2][2], -1.0, 1e-12);
  // Orthonormal with det +1 at any attitude.
  for (double h : {0.0, 37.0, 181.0, 359.0})
    for (double p : {-15.0, 0.0, 8.0})
      for (double r : {-12.0, 0.0, 5.0})
        for (bool up : {false, true}) {
          m = instrumentToEarthMatrix(h, p, r, up);
          for (int i = 0; i < 3; ++i)
            for (int k = 0; k < 3; ++k) {
              double s = 0;
              for (int l = 0; l < 3; ++l) s += m[i][l] * m[k][l];
              EXPECT_NEAR(s, i == k ? 1.0 : 0.0, 1e-12);
            }
          const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                             m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                             m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
          EXPECT_NEAR(det, 1.0, 1e-12);
        }
  // Pitch correction: P = atan(tan p cos r).
  m = instrumentToEarthMatrix(0, 10, 30, false);
  EXPECT_NEAR(m[2][1], std::sin(std::atan(std::tan(10 * kDegToRad) * std::cos(30 * kDegToRad))), 1e-12);
}

namespace {

// rms |horizontal earth velocity, down-looker bin 1 - up-looker bin 1| over
// ensembles of the two heads no more than 0.6 s apart.  Both heads hang on
// the same package and see water 8 m below / above it, so with the right
// conventions they agree to the single-ping noise.  `variant`: 0 = RDI
// (H P R, up-looker roll + 180), 1 = up-looker without roll + 180,
// 2 = transposed matrices.
double headsDisagreement(const Pd0File& m, const Pd0File& s, int variant) {
  const Pd0Velocities im = toInstrumentVelocities(m), is = toInstrumentVelocities(s);
  auto matrix = [variant](const Pd0Ensemble& e, bool up) {
    Matrix3 r = instrumentToEarthMatrix(e.heading_deg, e.pitch_deg, e.roll_deg,
                                        variant == 1 ? false : up);
    if (variant == 2) {
      Matrix3 t;
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) t[i][k] = r[k][i];
      r = t;
    }
    return r;
  };
  double sum = 0;
  std::size_t n = 0, k = 0;
  for (std::size_t j = 0; j < m.ensembles.size(); ++j) {
    const double t = m.ensembles[j].time;
    while (k + 1 < s.ensembles.size() &&
           std::fabs(s.ensembles[k + 1].time - t) <= std::fabs(s.ensembles[k].time - t))
      ++k;
    if (std::fabs(s.ensembles[k].time - t) > 0.6) continue;
    const Vector4 a = instrumentToEarth({im.at(j, 0, 0), im.at(j, 0, 1), im.at(j, 0, 2), 0},
                                        matrix(m.ensembles[j], false));
    const Vector4 b = instrumentToEarth({is.at(k, 0, 0), is.at(k, 0, 1), is.at(k, 0, 2), 0},
                                        matrix(s.ensembles[k], true));
    if (!std::isfinite(a[0]) || !std::isfinite(b[0])) continue;
    sum += (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]);
    ++n;
  }
  EXPECT_GT(n, 1000u);
  return std::sqrt(sum / static_cast<double>(n));
}

}  // namespace

TEST(RdiTransform, RealCastHeadsAgreeOnlyWithRdiConventions) {
  PD0_REQUIRE_DATA("ladcp/WS1501_004_01m.000");
  const Pd0File m = readPd0File(data_path);
  const Pd0File s = readPd0File(pd0test::dataDir() + "/ladcp/WS1501_004_01s.000");
  const double rdi = headsDisagreement(m, s, 0);
  const double no_flip = headsDisagreement(m, s, 1);
  const double transposed = headsDisagreement(m, s, 2);
  std::cout << "[convention] WS1501 rms |down bin1 - up bin1| horizontal: RDI " << rdi
            << " m/s, up-looker without roll+180 " << no_flip << " m/s, transposed "
            << transposed << " m/s\n";
  EXPECT_LT(rdi, 0.45);  // single-ping noise of two 8 m cells 16 m apart
  EXPECT_GT(no_flip, rdi + 0.3);
  EXPECT_GT(transposed, rdi + 0.1);
}

// A fixed leader whose system configuration says "other" beam angle with a
// beam-angle byte of 90 or 0 deg (no Janus head): the beam to instrument
// transform refuses it, naming the file, the ensemble and the value.  Before,
// 90 deg gave velocities of 1e15 cm/s (1 / cos 90) and 0 deg none, silently.
// The byte at 20 deg decodes as the code for 20 deg does, to the bit.
TEST(RdiTransform, ImpossibleBeamAngleIsRefusedByName) {
  LadcpCast cast;
  const std::size_t nj = 6, nc = 3;
  cast.bin_distance = {10, 18, 26};
  for (std::size_t j = 0; j < nj; ++j) {
    cast.time.push_back(1.42e9 + 1.5 * j);
    cast.heading.push_back(40.0 * j);
    cast.pitch.push_back(1.5);
    cast.roll.push_back(-2.0);
    for (std::size_t c = 0; c < nc; ++c) {
      cast.u.push_back(0.1 + 0.01 * c);
      cast.v.push_back(-0.2);
      cast.w.push_back(0.05 * j);
    }
  }
  const std::vector<std::uint8_t> clean = encodePd0(cast);
  const Pd0File f = decodePd0(clean.data(), clean.size(), "cast.000");
  ASSERT_DOUBLE_EQ(f.config.beam_angle_deg, 20.0);
  const Pd0Velocities want = toInstrumentVelocities(f);
  auto withAngle = [&](std::uint8_t deg) {
    std::vector<std::uint8_t> b = clean;
    pd0test::setOtherBeamAngle(&b, f, deg);
    return decodePd0(b.data(), b.size(), "cast.000");
  };
  const Pd0File twenty = withAngle(20);
  EXPECT_EQ(twenty.config.system_config & 0x0300u, 0x0300u);
  const Pd0Velocities got = toInstrumentVelocities(twenty);
  ASSERT_EQ(got.vel.size(), want.vel.size());
  for (std::size_t i = 0; i < got.vel.size(); ++i)
    EXPECT_EQ(std::memcmp(&got.vel[i], &want.vel[i], sizeof(double)), 0) << i;
  for (const std::uint8_t deg : {std::uint8_t{90}, std::uint8_t{0}, std::uint8_t{61}}) {
    const Pd0File bad = withAngle(deg);
    ASSERT_EQ(bad.ensembles.size(), nj);  // decoded as recorded, refused where used
    try {
      toInstrumentVelocities(bad);
      ADD_FAILURE() << "beam angle " << int(deg) << " accepted";
    } catch (const Pd0Error& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("cast.000: byte offset 0: beam angle " + std::to_string(deg) + " deg", 0), 0u)
          << what;
      EXPECT_NE(what.find("fixed leader of ensemble 1) outside 1..60 deg"), std::string::npos) << what;
    }
    EXPECT_THROW(toEarthVelocities(bad), Pd0Error);
  }
}
