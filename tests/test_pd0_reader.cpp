// Tests of the PD0 reader against the peer decoders' output (dolfyn,
// pycurrents) on real files, robustness cases, the real LADCP cast, the
// LadcpCast conversion and the netCDF writer.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <iostream>
#include <string>

#include "compasscal/app/station_warnings.h"
#include "compasscal/core/conventions.h"
#include "compasscal/io/pd0_cast.h"
#include "compasscal/core/pressure_depth.h"
#include "compasscal/io/pd0_netcdf.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/io/rdi_transform.h"
#include "pd0_test_util.h"

using namespace compasscal;
using pd0test::Diff;
using pd0test::readNc;

namespace {

void report(const std::string& what, const Diff& d) {
  std::cout << "[agreement] " << what << ": max|diff| = " << d.max_abs << " over " << d.compared
            << " values, NaN mismatches " << d.nan_mismatch << "\n";
}

// Compare per-ensemble scalar `name` (time) of an expected file.
template <class F>
Diff compareScalar(const std::string& nc, const std::string& name, const Pd0File& f, F get) {
  const pd0test::NcArray a = readNc(nc, name);
  Diff d;
  EXPECT_LE(a.data.size(), f.ensembles.size()) << name;
  for (std::size_t j = 0; j < a.data.size() && j < f.ensembles.size(); ++j)
    d.add(get(f.ensembles[j]), a.data[j]);
  return d;
}

// Compare dolfyn's vel(dir, range, time) with ensembles x cells x 4 values.
Diff compareVel(const std::string& nc, const std::string& name, const Pd0Velocities& v) {
  const pd0test::NcArray a = readNc(nc, name);
  EXPECT_EQ(a.shape.size(), 3u);
  const std::size_t nk = a.shape[0], nr = a.shape[1], nt = a.shape[2];
  EXPECT_EQ(nr, v.cells);
  EXPECT_LE(nt, v.ensembles);
  Diff d;
  for (std::size_t k = 0; k < nk && k < 4; ++k)
    for (std::size_t c = 0; c < nr && c < v.cells; ++c)
      for (std::size_t j = 0; j < nt && j < v.ensembles; ++j)
        d.add(v.at(j, c, k), a.data[(k * nr + c) * nt + j]);
  return d;
}

}  // namespace

TEST(Pd0Reader, RdiTest01MatchesDolfyn) {
  PD0_REQUIRE_DATA("pd0/RDI_test01.000");
  const std::string nc = pd0test::dataDir() + "/pd0/expected/RDI_test01.nc";
  const Pd0File f = readPd0File(data_path);
  const Pd0Config& c = f.config;
  EXPECT_EQ(f.ensembles.size(), 22u);
  EXPECT_EQ(c.beams, 4);
  EXPECT_EQ(c.cells, 36);
  EXPECT_DOUBLE_EQ(c.frequency_khz, 600);
  EXPECT_DOUBLE_EQ(c.beam_angle_deg, 20);
  EXPECT_TRUE(c.convex);
  EXPECT_TRUE(c.looks_up);
  EXPECT_EQ(c.coordinates, Pd0Coordinates::Beam);
  EXPECT_NEAR(c.cell_size_m, 0.5, 1e-12);
  EXPECT_NEAR(c.blank_m, 1.35, 1e-12);
  EXPECT_NEAR(c.heading_bias_deg, 17.0, 1e-12);  // dolfyn: magnetic_var_deg = 17
  EXPECT_NEAR(c.heading_alignment_deg, 0.0, 1e-12);
  EXPECT_EQ(c.serial_number, 14545u);
  EXPECT_EQ(c.firmware_version, 51);
  EXPECT_EQ(c.firmware_revision, 38);
  EXPECT_EQ(c.sensor_source, 0x7D);
  EXPECT_EQ(c.sensors_available, 0x3D);
  // The file ends inside ensemble 23.
  EXPECT_GT(f.report.truncated_trailing_bytes, 0u);
  EXPECT_EQ(f.report.checksum_failures, 0u);

  const Diff dh = compareScalar(nc, "heading", f, [](const Pd0Ensemble& e) { return e.heading_deg; });
  const Diff dp = compareScalar(nc, "pitch", f, [](const Pd0Ensemble& e) { return e.pitch_deg; });
  const Diff dr = compareScalar(nc, "roll", f, [](const Pd0Ensemble& e) { return e.roll_deg; });
  const Diff dt = compareScalar(nc, "time", f, [](const Pd0Ensemble& e) { return e.time; });
  const Diff dT = compareScalar(nc, "temp", f, [](const Pd0Ensemble& e) { return e.temperature_c; });
  const Diff dP = compareScalar(nc, "pressure", f, [](const Pd0Ensemble& e) { return e.pressure_dbar; });
  const Diff dv = compareVel(nc, "vel", recordedVelocities(f));
  report("RDI_test01 heading (deg)", dh);
  report("RDI_test01 pitch (deg)", dp);
  report("RDI_test01 roll (deg)", dr);
  report("RDI_test01 time (s)", dt);
  report("RDI_test01 temp (degC)", dT);
  report("RDI_test01 pressure (dbar)", dP);
  report("RDI_test01 vel beam (m/s)", dv);
  for (const Diff* d : {&dh, &dp, &dr}) {
    EXPECT_LT(d->max_abs, 1e-4);
    EXPECT_EQ(d->nan_mismatch, 0u);
  }
  EXPECT_LT(dT.max_abs, 1e-4);
  EXPECT_LT(dP.max_abs, 1e-4);
  EXPECT_LT(dt.max_abs, 1e-3);
  EXPECT_LT(dv.max_abs, 1e-6);
  EXPECT_EQ(dv.nan_mismatch, 0u);
  EXPECT_EQ(dv.compared + 0, dv.compared);

  // Echo intensity and correlation (beam, range, time).
  for (const char* name : {"amp", "corr", "prcnt_gd"}) {
    const pd0test::NcArray a = readNc(nc, name);
    const std::size_t nr = a.shape[1], nt = a.shape[2];
    Diff d;
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t cc = 0; cc < nr; ++cc)
        for (std::size_t j = 0; j < nt; ++j) {
          const Pd0Ensemble& e = f.ensembles[j];
          const std::vector<std::uint8_t>& s = std::string(name) == "amp"    ? e.echo_intensity
                                               : std::string(name) == "corr" ? e.correlation
                                                                             : e.percent_good;
          d.add(s[cc * 4 + k], a.data[(k * nr + cc) * nt + j]);
        }
    report(std::string("RDI_test01 ") + name, d);
    EXPECT_EQ(d.max_abs, 0.0) << name;
  }
}

TEST(Pd0Reader, RdiWithBottomTrackMatchesDolfyn) {
  PD0_REQUIRE_DATA("pd0/RDI_withBT.000");
  const std::string nc = pd0test::dataDir() + "/pd0/expected/RDI_withBT.nc";
  const Pd0File f = readPd0File(data_path);
  EXPECT_EQ(f.ensembles.size(), 1721u);
  EXPECT_EQ(f.config.coordinates, Pd0Coordinates::Earth);
  EXPECT_FALSE(f.config.looks_up);
  EXPECT_EQ(f.config.cells, 17);
  EXPECT_NEAR(f.config.bin1_distance_m, 2.09, 1e-12);
  EXPECT_EQ(f.report.checksum_failures, 0u);
  EXPECT_EQ(f.report.malformed_ensembles, 0u);
  EXPECT_GT(f.report.truncated_trailing_bytes, 0u);  // the 1 MB cut ends mid-ensemble

  const Diff dh = compareScalar(nc, "heading", f, [](const Pd0Ensemble& e) { return e.heading_deg; });
  const Diff dp = compareScalar(nc, "pitch", f, [](const Pd0Ensemble& e) { return e.pitch_deg; });
  const Diff dr = compareScalar(nc, "roll", f, [](const Pd0Ensemble& e) { return e.roll_deg; });
  const Diff dt = compareScalar(nc, "time", f, [](const Pd0Ensemble& e) { return e.time; });
  const Pd0Velocities rec = recordedVelocities(f);
  const Diff dv = compareVel(nc, "vel", rec);
  // The earth transform of earth data is the identity.
  const Diff de = compareVel(nc, "vel", toEarthVelocities(f));
  Diff dbt, ddist;
  {
    const pd0test::NcArray a = readNc(nc, "vel_bt");
    const std::size_t nt = a.shape[1];
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t j = 0; j < nt; ++j) {
        // dolfyn keeps RDI's bad value in vel_bt as -32.768 m/s; we give NaN.
        const double ref = a.data[k * nt + j] == -32.768f ? NAN : a.data[k * nt + j];
        dbt.add(rec.bt[j * 4 + k], ref);
      }
    const pd0test::NcArray b = readNc(nc, "dist_bt");
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t j = 0; j < nt; ++j) ddist.add(f.ensembles[j].bt_range_m[k], b.data[k * nt + j]);
  }
  report("RDI_withBT heading (deg)", dh);
  report("RDI_withBT pitch (deg)", dp);
  report("RDI_withBT roll (deg)", dr);
  report("RDI_withBT time (s)", dt);
  report("RDI_withBT vel earth (m/s)", dv);
  report("RDI_withBT vel_bt (m/s)", dbt);
  report("RDI_withBT dist_bt (m)", ddist);
  for (const Diff* d : {&dh, &dp, &dr}) {
    EXPECT_LT(d->max_abs, 1e-4);
    EXPECT_EQ(d->nan_mismatch, 0u);
  }
  EXPECT_LT(dt.max_abs, 1e-3);
  EXPECT_LT(dv.max_abs, 1e-6);
  EXPECT_EQ(dv.nan_mismatch, 0u);
  EXPECT_LT(de.max_abs, 1e-6);
  // dolfyn's file holds the first 100 ensembles only, and in those (the
  // instrument still at the surface) every water and bottom-track velocity is
  // bad in both decodes: agreement there is of the NaN pattern (1700 + 400
  // values) and of dist_bt.  Later in the file the bottom is tracked.
  EXPECT_EQ(dv.nan_mismatch + dv.compared, 0u + dv.compared);
  std::size_t bt_valid = 0, vel_valid = 0;
  for (std::size_t j = 0; j < rec.ensembles; ++j) {
    if (std::isfinite(rec.bt[j * 4]) && f.ensembles[j].bt_range_m[0] > 0) ++bt_valid;
    if (std::isfinite(rec.at(j, 0, 0))) ++vel_valid;
  }
  std::cout << "[info] RDI_withBT: " << bt_valid << " ensembles with valid bottom track, "
            << vel_valid << " with a valid first-cell velocity\n";
  EXPECT_GT(bt_valid, 500u);
  EXPECT_GT(vel_valid, 500u);
  EXPECT_LT(dbt.max_abs, 1e-6);
  EXPECT_EQ(dbt.nan_mismatch, 0u);
  EXPECT_LT(ddist.max_abs, 1e-5);
  EXPECT_EQ(ddist.nan_mismatch, 0u);
}

TEST(Pd0Reader, SentinelA1MatchesPycurrentsAndFlagsLastEnsemble) {
  PD0_REQUIRE_DATA("pd0/a1_20050503_20050504_0221m.000");
  const std::string nc =
      pd0test::dataDir() + "/pd0/expected/a1_20050503_20050504_0221m.adcp.L0.nc";
  const Pd0File f = readPd0File(data_path);
  const Pd0Config& c = f.config;
  EXPECT_EQ(c.firmware_version, 16);
  EXPECT_EQ(c.firmware_revision, 20);
  EXPECT_DOUBLE_EQ(c.frequency_khz, 300);
  EXPECT_EQ(c.cells, 30);
  EXPECT_NEAR(c.cell_size_m, 4.0, 1e-12);
  EXPECT_NEAR(c.bin1_distance_m, 6.03, 1e-12);
  EXPECT_EQ(c.pings_per_ensemble, 30);
  EXPECT_EQ(c.coordinates, Pd0Coordinates::Earth);
  EXPECT_FALSE(c.looks_up);  // majority: on deck it reported up
  EXPECT_EQ(c.system_config & 0xFF7F, 0x414A);

  // The last ensemble passes the checksum but is garbage: flagged.
  ASSERT_EQ(f.ensembles.size(), 203u);
  const Pd0Ensemble& last = f.ensembles.back();
  EXPECT_FALSE(last.attitude_ok);
  EXPECT_NEAR(last.pitch_deg, -287.86, 1e-9);
  EXPECT_EQ(f.report.impossible_attitude, 1u);
  bool named = false;
  for (const std::string& w : f.report.warnings)
    named = named || (w.find("impossible attitude") != std::string::npos &&
                      w.find("a1_20050503") != std::string::npos &&
                      w.find(std::to_string(last.byte_offset)) != std::string::npos);
  EXPECT_TRUE(named) << "no warning naming the file and offset of the bad ensemble";
  for (std::size_t j = 0; j + 1 < f.ensembles.size(); ++j) EXPECT_TRUE(f.ensembles[j].attitude_ok);
  // 8 KiB of zeros at the end are skipped and reported.
  EXPECT_EQ(f.report.skipped_bytes, 8192u);

  const Diff dh = compareScalar(nc, "HEADCM01", f, [](const Pd0Ensemble& e) { return e.heading_deg; });
  const Diff dp = compareScalar(nc, "PTCHGP01", f, [](const Pd0Ensemble& e) { return e.pitch_deg; });
  const Diff dr = compareScalar(nc, "ROLLGP01", f, [](const Pd0Ensemble& e) { return e.roll_deg; });
  const Diff dT = compareScalar(nc, "TEMPPR01", f, [](const Pd0Ensemble& e) { return e.temperature_c; });
  const Diff dP = compareScalar(nc, "PRESPR01", f, [](const Pd0Ensemble& e) { return e.pressure_dbar; });
  const Diff dt = compareScalar(nc, "time", f, [](const Pd0Ensemble& e) { return e.time; });
  const Pd0Velocities v = toEarthVelocities(f);
  Diff dvel[4];
  const char* names[4] = {"VEL_MAGNETIC_EAST", "VEL_MAGNETIC_NORTH", "LRZAAP01", "LERRAP01"};
  for (int k = 0; k < 4; ++k) {
    const pd0test::NcArray a = readNc(nc, names[k]);  // (distance, time)
    const std::size_t nr = a.shape[0], nt = a.shape[1];
    ASSERT_EQ(nr, 30u);
    ASSERT_EQ(nt, 202u);
    for (std::size_t cc = 0; cc < nr; ++cc)
      for (std::size_t j = 0; j < nt; ++j) dvel[k].add(v.at(j, cc, static_cast<std::size_t>(k)), a.data[cc * nt + j]);
    report(std::string("a1 ") + names[k] + " (m/s)", dvel[k]);
    EXPECT_LT(dvel[k].max_abs, 1e-6);
    EXPECT_EQ(dvel[k].nan_mismatch, 0u);
    EXPECT_GT(dvel[k].compared, 1000u);
  }
  report("a1 heading (deg)", dh);
  report("a1 pitch (deg)", dp);
  report("a1 roll (deg)", dr);
  report("a1 temperature (degC)", dT);
  report("a1 pressure (dbar)", dP);
  report("a1 time (s)", dt);
  for (const Diff* d : {&dh, &dp, &dr, &dT}) {
    EXPECT_LT(d->max_abs, 1e-4);
    EXPECT_EQ(d->nan_mismatch, 0u);
  }
  EXPECT_LT(dP.max_abs, 1e-4);
  EXPECT_LE(dt.max_abs, 1.0);  // pycurrents stores whole seconds, truncated
}

TEST(Pd0Reader, CorruptedChecksumSkipsOneEnsemble) {
  PD0_REQUIRE_DATA("pd0/RDI_withBT.000");
  std::vector<unsigned char> bytes = pd0test::readBytes(data_path);
  const Pd0File good = decodePd0(bytes.data(), bytes.size(), "good");
  ASSERT_GT(good.ensembles.size(), 10u);
  const std::size_t k = 5;
  const std::size_t off = good.ensembles[k].byte_offset;
  // Flip a velocity byte inside ensemble 5 (offset 200 is inside its data).
  bytes[off + 200] ^= 0x5A;
  pd0test::TempDir tmp;
  const std::string path = tmp.file("corrupt.000");
  pd0test::writeBytes(path, bytes);
  const Pd0File f = readPd0File(path);
  EXPECT_EQ(f.report.checksum_failures, 1u);
  EXPECT_EQ(f.report.resyncs, 0u);  // the next ensemble starts right after it
  ASSERT_EQ(f.ensembles.size(), good.ensembles.size() - 1);
  EXPECT_EQ(f.ensembles[k - 1].number, good.ensembles[k - 1].number);
  EXPECT_EQ(f.ensembles[k].number, good.ensembles[k + 1].number);
  EXPECT_EQ(f.ensembles[k].byte_offset, good.ensembles[k + 1].byte_offset);
  EXPECT_EQ(f.ensembles[k].heading_deg, good.ensembles[k + 1].heading_deg);
  ASSERT_FALSE(f.report.warnings.empty());
  const std::string& w = f.report.warnings.front();
  EXPECT_NE(w.find(path), std::string::npos) << w;
  EXPECT_NE(w.find(std::to_string(off)), std::string::npos) << w;
  EXPECT_NE(w.find("checksum"), std::string::npos) << w;

  // A damaged header id: the decoder resynchronises on the next header.
  std::vector<unsigned char> b2 = pd0test::readBytes(data_path);
  b2[good.ensembles[k].byte_offset] = 0x00;
  const Pd0File g = decodePd0(b2.data(), b2.size(), "hdr");
  EXPECT_EQ(g.report.resyncs, 1u);
  EXPECT_EQ(g.ensembles.size(), good.ensembles.size() - 1);
  EXPECT_EQ(g.ensembles[k].number, good.ensembles[k + 1].number);

  // Junk in front of the first ensemble.
  std::vector<unsigned char> b3(37, 0xAB);
  b3.insert(b3.end(), b2.begin(), b2.begin() + 20000);
  const Pd0File h = decodePd0(b3.data(), b3.size(), "junk");
  EXPECT_EQ(h.report.skipped_bytes >= 37u, true);
  EXPECT_EQ(h.ensembles.front().number, good.ensembles.front().number);
}

TEST(Pd0Reader, TruncatedFileCountsTrailingBytes) {
  PD0_REQUIRE_DATA("ladcp/WS1501_004_01m.000");
  std::vector<unsigned char> bytes = pd0test::readBytes(data_path);
  const Pd0File good = decodePd0(bytes.data(), bytes.size(), "good");
  const std::size_t cut = good.ensembles[10].byte_offset + 300;  // inside ensemble 11
  bytes.resize(cut);
  pd0test::TempDir tmp;
  const std::string path = tmp.file("trunc.000");
  pd0test::writeBytes(path, bytes);
  const Pd0File f = readPd0File(path);
  EXPECT_EQ(f.ensembles.size(), 10u);
  EXPECT_EQ(f.report.truncated_trailing_bytes, 300u);
  EXPECT_EQ(f.report.checksum_failures, 0u);
  ASSERT_FALSE(f.report.warnings.empty());
  const std::string& w = f.report.warnings.back();
  EXPECT_NE(w.find(path), std::string::npos) << w;
  EXPECT_NE(w.find(std::to_string(good.ensembles[10].byte_offset)), std::string::npos) << w;
  EXPECT_NE(w.find("truncated"), std::string::npos) << w;
  // Cut inside the header of the last one, too.
  const Pd0File g = decodePd0(bytes.data(), good.ensembles[10].byte_offset + 3, "cut3");
  EXPECT_EQ(g.ensembles.size(), 10u);
  EXPECT_EQ(g.report.skipped_bytes + g.report.truncated_trailing_bytes, 3u);
}

TEST(Pd0Reader, EmptyAndNonPd0FilesThrowNamingFileAndOffset) {
  pd0test::TempDir tmp;
  const std::string empty = tmp.file("empty.000");
  pd0test::writeBytes(empty, {});
  try {
    readPd0File(empty);
    FAIL() << "no exception for an empty file";
  } catch (const Pd0Error& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find(empty), std::string::npos) << w;
    EXPECT_NE(w.find("byte offset 0"), std::string::npos) << w;
    EXPECT_NE(w.find("empty"), std::string::npos) << w;
  }
  const std::string text = tmp.file("notes.txt");
  std::string s = "This is a text file, not an ADCP recording.\n";
  for (int i = 0; i < 6; ++i) s += s;
  pd0test::writeBytes(text, std::vector<unsigned char>(s.begin(), s.end()));
  try {
    readPd0File(text);
    FAIL() << "no exception for a text file";
  } catch (const std::runtime_error& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find(text), std::string::npos) << w;
    EXPECT_NE(w.find("byte offset 0"), std::string::npos) << w;
    EXPECT_NE(w.find("not a PD0"), std::string::npos) << w;
  }
  // A header id followed by garbage: names the offset of the header.
  std::vector<unsigned char> g(500, 0x11);
  g[123] = 0x7F;
  g[124] = 0x7F;
  try {
    decodePd0(g.data(), g.size(), "garbage.bin");
    FAIL() << "no exception for garbage";
  } catch (const Pd0Error& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("garbage.bin"), std::string::npos) << w;
    EXPECT_NE(w.find("byte offset 123"), std::string::npos) << w;
    EXPECT_EQ(e.byteOffset(), 123u);
  }
  EXPECT_THROW(readPd0File(tmp.path() + "/does_not_exist.000"), Pd0Error);
}

TEST(Pd0Reader, InputsBeyondTheSizeLimitAreRefusedNotReadWithoutEnd) {
  auto message = [](auto&& read) {
    try {
      read();
    } catch (const Pd0Error& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  // an endless device, read as a stream: stops past the limit
  const std::string zero = message([] { readPd0File("/dev/zero", 1 << 20); });
  EXPECT_NE(zero.find("/dev/zero"), std::string::npos) << zero;
  EXPECT_NE(zero.find("stream"), std::string::npos) << zero;
  EXPECT_NE(zero.find("more than 1048576 bytes"), std::string::npos) << zero;
  // a device that gives nothing
  const std::string null = message([] { readPd0File("/dev/null"); });
  EXPECT_NE(null.find("/dev/null: byte offset 0: file is empty"), std::string::npos) << null;
  // a regular file beyond the default limit: refused before reading (sparse)
  pd0test::TempDir tmp;
  const std::string huge = tmp.file("huge.000");
  pd0test::writeBytes(huge, {0x7f, 0x7f});
  std::filesystem::resize_file(huge, kMaxPd0FileBytes + 1);
  const std::string big = message([&] { readPd0File(huge); });
  EXPECT_NE(big.find(huge), std::string::npos) << big;
  EXPECT_NE(big.find("holds 1073741825 bytes"), std::string::npos) << big;
  EXPECT_NE(big.find("more than 1073741824 bytes (1024 MiB)"), std::string::npos) << big;
  EXPECT_NE(big.find("20 MB"), std::string::npos) << big;
}

TEST(Pd0Reader, RealLadcpCastDownAndUpLookers) {
  PD0_REQUIRE_DATA("ladcp/WS1501_004_01m.000");
  const Pd0File m = readPd0File(data_path);
  const Pd0File s = readPd0File(pd0test::dataDir() + "/ladcp/WS1501_004_01s.000");
  for (const Pd0File* f : {&m, &s}) {
    const Pd0Config& c = f->config;
    EXPECT_EQ(c.coordinates, Pd0Coordinates::Beam);
    EXPECT_EQ(c.beams, 4);
    EXPECT_EQ(c.cells, 20);
    EXPECT_NEAR(c.cell_size_m, 8.0, 1e-12);
    EXPECT_NEAR(c.bin1_distance_m, 8.26, 1e-12);
    EXPECT_TRUE(c.convex);
    EXPECT_DOUBLE_EQ(c.beam_angle_deg, 20);
    EXPECT_DOUBLE_EQ(c.frequency_khz, 300);
    EXPECT_EQ(c.heading_bias_deg, 0.0);
    EXPECT_EQ(c.heading_alignment_deg, 0.0);
    EXPECT_TRUE(c.headingFromSensor());
    EXPECT_EQ(f->report.checksum_failures, 0u);
    EXPECT_EQ(f->report.impossible_attitude, 0u);
    EXPECT_EQ(f->report.truncated_trailing_bytes, 0u);
    bool bt = true;
    double hmin = 360, hmax = 0;
    for (const Pd0Ensemble& e : f->ensembles) {
      bt = bt && e.has_bottom_track;
      hmin = std::min(hmin, e.heading_deg);
      hmax = std::max(hmax, e.heading_deg);
    }
    EXPECT_TRUE(bt);
    EXPECT_LT(hmin, 5.0);  // heading covers 0..360
    EXPECT_GT(hmax, 355.0);
  }
  EXPECT_EQ(m.ensembles.size(), 1812u);
  EXPECT_EQ(s.ensembles.size(), 1798u);
  EXPECT_FALSE(m.config.looks_up);
  EXPECT_TRUE(s.config.looks_up);
  // 2015-01-13 06:07 .. 06:43 UTC
  EXPECT_NEAR(m.ensembles.front().time, utcSeconds(2015, 1, 13, 6, 7, 35.95), 1e-6);
  EXPECT_NEAR(m.ensembles.back().time, utcSeconds(2015, 1, 13, 6, 43, 38.12), 1e-6);

  std::vector<std::string> notes;
  const LadcpCast cm = pd0ToLadcpCast(m, {}, &notes);
  const LadcpCast cs = pd0ToLadcpCast(s);
  EXPECT_TRUE(notes.empty());
  EXPECT_TRUE(cm.looks_down);
  EXPECT_EQ(cm.head, "down");
  EXPECT_FALSE(cs.looks_down);
  EXPECT_EQ(cs.head, "up");
  ASSERT_EQ(cm.bins(), 20u);
  EXPECT_NEAR(cm.bin_distance[0], 8.26, 1e-12);
  EXPECT_NEAR(cm.bin_distance[19], 8.26 + 19 * 8.0, 1e-12);
  EXPECT_EQ(cm.ensembles(), 1812u);
  EXPECT_EQ(cm.u.size(), 1812u * 20u);
  // The down-looker has no pressure sensor: depth NaN for the pipeline.
  EXPECT_TRUE(std::isnan(cm.depth[100]));
  // Magnitudes: water relative to a lowered package, well below 5 m/s, and
  // most near-bin values valid.
  std::size_t valid = 0;
  for (std::size_t j = 0; j < cm.ensembles(); ++j) {
    const double u = cm.u[j * 20], v = cm.v[j * 20];
    if (std::isfinite(u) && std::isfinite(v)) {
      ++valid;
      EXPECT_LT(std::hypot(u, v), 5.0);
    }
  }
  EXPECT_GT(valid, 1500u);
  // Vertical velocity of the water relative to the package in the first bin
  // mirrors the lowering: mostly upward (w > 0) on the way down.
  double wsum_first_half = 0;
  std::size_t nw = 0;
  for (std::size_t j = 100; j < 700; ++j) {
    const double w = cm.w[j * 20];
    if (std::isfinite(w)) {
      wsum_first_half += w;
      ++nw;
    }
  }
  ASSERT_GT(nw, 100u);
  EXPECT_GT(wsum_first_half / nw, 0.3);
}

TEST(Pd0Reader, HeadingBiasRemovedForTheCast) {
  PD0_REQUIRE_DATA("pd0/RDI_test01.000");
  const Pd0File f = readPd0File(data_path);
  std::vector<std::string> notes;
  const LadcpCast cast = pd0ToLadcpCast(f, {}, &notes);
  ASSERT_FALSE(notes.empty());
  EXPECT_NE(notes.front().find("EB = 17"), std::string::npos) << notes.front();
  EXPECT_NEAR(cast.heading[0], f.ensembles[0].heading_deg - 17.0, 1e-9);
  Pd0CastOptions keep;
  keep.remove_heading_bias = false;
  const LadcpCast raw = pd0ToLadcpCast(f, keep);
  // Removing EB turns every earth vector by +17 deg (w * exp(+i 17 deg)).
  for (std::size_t i = 0; i < 50; ++i) {
    if (!std::isfinite(raw.u[i]) || !std::isfinite(cast.u[i])) continue;
    const Complex a(raw.u[i], raw.v[i]), b(cast.u[i], cast.v[i]);
    EXPECT_NEAR(std::abs(b - a * std::polar(1.0, 17.0 * kDegToRad)), 0.0, 1e-9);
  }
  // pressure sensor present: depth from pressure
  EXPECT_NEAR(cast.depth[0], depthFromPressureUnesco1983(f.ensembles[0].pressure_dbar, 45.0), 1e-9);
}

TEST(Pd0Netcdf, WritesDolfynLayoutAndRoundTrips) {
  PD0_REQUIRE_DATA("pd0/RDI_withBT.000");
  const Pd0File f = readPd0File(data_path);
  pd0test::TempDir tmp;
  const std::string out = tmp.file("withbt.nc");
  tmp.file("withbt.nc.partial");
  writePd0Netcdf(f, out);
  EXPECT_FALSE(pd0test::exists(out + ".partial"));
  const pd0test::NcArray vel = readNc(out, "vel");
  ASSERT_EQ(vel.shape.size(), 3u);
  EXPECT_EQ(vel.shape[0], 4u);
  EXPECT_EQ(vel.shape[1], 17u);
  EXPECT_EQ(vel.shape[2], 1721u);
  // Same layout and values as dolfyn's file for the first 100 ensembles.
  const pd0test::NcArray ref = readNc(pd0test::dataDir() + "/pd0/expected/RDI_withBT.nc", "vel");
  Diff d;
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t c = 0; c < 17; ++c)
      for (std::size_t j = 0; j < 100; ++j)
        d.add(vel.data[(k * 17 + c) * 1721 + j], ref.data[(k * 17 + c) * 100 + j]);
  EXPECT_EQ(d.nan_mismatch, 0u);
  EXPECT_LT(d.max_abs, 1e-6);
  const pd0test::NcArray h = readNc(out, "heading");
  EXPECT_NEAR(h.data[0], f.ensembles[0].heading_deg, 1e-4);
  const pd0test::NcArray t = readNc(out, "time");
  EXPECT_DOUBLE_EQ(t.data[5], f.ensembles[5].time);
  const pd0test::NcArray bt = readNc(out, "vel_bt");
  EXPECT_EQ(bt.shape[0], 4u);
  const pd0test::NcArray be = readNc(out, "vel_bt_earth");
  EXPECT_EQ(be.shape[1], 1721u);
  const pd0test::NcArray ve = readNc(out, "vel_earth");
  EXPECT_EQ(ve.shape[2], 1721u);
  // An unwritable destination gives a clear error naming it.
  try {
    writePd0Netcdf(f, tmp.path() + "/no/such/dir/x.nc");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/dir/x.nc"), std::string::npos) << e.what();
  }
}

TEST(Pd0Reader, HostileInputDecodesInLinearTime) {
  // 4 MB of false headers, each announcing a 64 KiB ensemble: a naive
  // resync would sum 64 KiB per candidate (hours); this must take well under
  // a second and end in a clear error.
  std::vector<unsigned char> b(4u << 20);
  for (std::size_t i = 0; i + 6 <= b.size(); i += 6) {
    b[i] = 0x7F;
    b[i + 1] = 0x7F;
    b[i + 2] = 0xF0;
    b[i + 3] = 0xFF;
    b[i + 4] = 0x00;
    b[i + 5] = 0x01;
  }
  EXPECT_THROW(decodePd0(b.data(), b.size(), "hostile"), Pd0Error);
}

namespace {

// A synthetic PD0 ensemble (4 beams, 2 cells, beam coordinates) with a
// variable leader of `vl_len` bytes, for cases the real files lack.
struct SynthOptions {
  std::size_t vl_len = 65;
  int yy = 15, month = 1, day = 13, hour = 6, minute = 7, second = 35, hundredths = 95;
  int century = 20;
  int rtc_hour = -1;  ///< the pre-Y2K clock's hour where it differs from the Y2K's (-1: same)
  std::uint16_t number = 7;
  int pitch_centi = 150, roll_centi = -250;
  std::uint16_t heading_centi = 12345;
  std::int32_t pressure_dapa = 12345;
  std::uint8_t sysconfig_lsb = 0xCA;  // 300 kHz, convex, up
};

std::vector<unsigned char> synthEnsemble(const SynthOptions& o) {
  const std::size_t cells = 2, beams = 4;
  const std::size_t fl = 59, vl = o.vl_len, vel = 2 + cells * beams * 2;
  const std::size_t ntypes = 3, hdr = 6 + 2 * ntypes;
  const std::size_t nbytes = hdr + fl + vl + vel;
  std::vector<unsigned char> b(nbytes + 2, 0);
  auto put16 = [&](std::size_t at, unsigned v) {
    b[at] = static_cast<unsigned char>(v & 0xFF);
    b[at + 1] = static_cast<unsigned char>((v >> 8) & 0xFF);
  };
  b[0] = b[1] = 0x7F;
  put16(2, static_cast<unsigned>(nbytes));
  b[5] = static_cast<unsigned char>(ntypes);
  put16(6, static_cast<unsigned>(hdr));
  put16(8, static_cast<unsigned>(hdr + fl));
  put16(10, static_cast<unsigned>(hdr + fl + vl));
  const std::size_t f = hdr;  // fixed leader
  put16(f, 0x0000);
  b[f + 2] = 50;
  b[f + 3] = 40;
  b[f + 4] = o.sysconfig_lsb;
  b[f + 5] = 0x41;  // 20 deg, 4-beam Janus
  b[f + 8] = beams;
  b[f + 9] = cells;
  put16(f + 10, 1);
  put16(f + 12, 800);
  put16(f + 14, 0);
  b[f + 25] = 0x07;  // beam coords, tilts, 3-beam, bin mapping
  put16(f + 28, static_cast<unsigned>(static_cast<std::uint16_t>(-150)));  // EB -1.5 deg
  b[f + 30] = 0x1D;
  b[f + 31] = 0x3D;
  put16(f + 32, 826);
  const std::size_t v = hdr + fl;  // variable leader
  put16(v, 0x0080);
  put16(v + 2, o.number);
  b[v + 4] = static_cast<unsigned char>(o.yy);
  b[v + 5] = static_cast<unsigned char>(o.month);
  b[v + 6] = static_cast<unsigned char>(o.day);
  b[v + 7] = static_cast<unsigned char>(o.rtc_hour >= 0 ? o.rtc_hour : o.hour);
  b[v + 8] = static_cast<unsigned char>(o.minute);
  b[v + 9] = static_cast<unsigned char>(o.second);
  b[v + 10] = static_cast<unsigned char>(o.hundredths);
  put16(v + 14, 1500);
  put16(v + 18, o.heading_centi);
  put16(v + 20, static_cast<unsigned>(static_cast<std::uint16_t>(o.pitch_centi)));
  put16(v + 22, static_cast<unsigned>(static_cast<std::uint16_t>(o.roll_centi)));
  put16(v + 24, 35);
  put16(v + 26, 2000);
  if (vl >= 56) {
    const std::uint32_t p = static_cast<std::uint32_t>(o.pressure_dapa);
    put16(v + 48, p & 0xFFFF);
    put16(v + 50, p >> 16);
  }
  if (vl >= 65) {
    b[v + 57] = static_cast<unsigned char>(o.century);
    b[v + 58] = static_cast<unsigned char>(o.yy);
    b[v + 59] = static_cast<unsigned char>(o.month);
    b[v + 60] = static_cast<unsigned char>(o.day);
    b[v + 61] = static_cast<unsigned char>(o.hour);
    b[v + 62] = static_cast<unsigned char>(o.minute);
    b[v + 63] = static_cast<unsigned char>(o.second);
    b[v + 64] = static_cast<unsigned char>(o.hundredths);
  }
  const std::size_t w = hdr + fl + vl;  // velocity
  put16(w, 0x0100);
  const int vals[8] = {100, -200, 300, -32768, 50, 60, 70, 80};
  for (int i = 0; i < 8; ++i) put16(w + 2 + 2 * static_cast<std::size_t>(i), static_cast<unsigned>(static_cast<std::uint16_t>(vals[i])));
  unsigned sum = 0;
  for (std::size_t i = 0; i < nbytes; ++i) sum += b[i];
  put16(nbytes, sum & 0xFFFF);
  return b;
}

}  // namespace

TEST(Pd0Reader, SyntheticEnsembleFieldsClockAndShortLeaders) {
  SynthOptions o;
  std::vector<unsigned char> b = synthEnsemble(o);
  Pd0File f = decodePd0(b.data(), b.size(), "synth");
  ASSERT_EQ(f.ensembles.size(), 1u);
  const Pd0Ensemble& e = f.ensembles[0];
  EXPECT_NEAR(e.time, utcSeconds(2015, 1, 13, 6, 7, 35.95), 1e-6);
  EXPECT_EQ(e.number, 7u);
  EXPECT_NEAR(e.heading_deg, 123.45, 1e-9);
  EXPECT_NEAR(e.pitch_deg, 1.5, 1e-9);
  EXPECT_NEAR(e.roll_deg, -2.5, 1e-9);
  EXPECT_NEAR(e.temperature_c, 20.0, 1e-9);
  EXPECT_NEAR(e.pressure_dbar, 12.345, 1e-9);
  EXPECT_TRUE(e.looks_up);
  EXPECT_NEAR(f.config.heading_bias_deg, -1.5, 1e-12);
  EXPECT_NEAR(f.config.bin1_distance_m, 8.26, 1e-12);
  EXPECT_TRUE(f.config.tilts_used);
  EXPECT_TRUE(f.config.three_beam_used);
  EXPECT_EQ(e.velocity_mm_s[0], 100.0f);
  EXPECT_EQ(e.velocity_mm_s[1], -200.0f);
  EXPECT_TRUE(std::isnan(e.velocity_mm_s[3]));
  // Cell 0 has a bad beam 4: 3-beam solution on, none when off.
  Pd0TransformOptions three, four;
  four.three_beam = false;
  EXPECT_TRUE(std::isfinite(toInstrumentVelocities(f, three).at(0, 0, 0)));
  EXPECT_TRUE(std::isnan(toInstrumentVelocities(f, three).at(0, 0, 3)));
  EXPECT_TRUE(std::isnan(toInstrumentVelocities(f, four).at(0, 0, 0)));
  EXPECT_TRUE(std::isfinite(toInstrumentVelocities(f, four).at(0, 1, 3)));

  // Negative pressure near the surface: two's complement.
  o.pressure_dapa = -244;
  b = synthEnsemble(o);
  EXPECT_NEAR(decodePd0(b.data(), b.size(), "p").ensembles[0].pressure_dbar, -0.244, 1e-12);

  // No Y2K clock (59-byte leader): 2-digit year, pivot 80; pressure present.
  o.vl_len = 59;
  o.yy = 99;
  b = synthEnsemble(o);
  f = decodePd0(b.data(), b.size(), "y2k");
  EXPECT_NEAR(f.ensembles[0].time, utcSeconds(1999, 1, 13, 6, 7, 35.95), 1e-6);
  o.yy = 5;
  b = synthEnsemble(o);
  EXPECT_NEAR(decodePd0(b.data(), b.size(), "y2k").ensembles[0].time,
              utcSeconds(2005, 1, 13, 6, 7, 35.95), 1e-6);

  // Short (Ocean Surveyor-like) leader without pressure: NaN.
  o.vl_len = 40;
  b = synthEnsemble(o);
  f = decodePd0(b.data(), b.size(), "short");
  EXPECT_TRUE(std::isnan(f.ensembles[0].pressure_dbar));
  EXPECT_NEAR(f.ensembles[0].heading_deg, 123.45, 1e-9);

  // A leader too short for attitude: ensemble skipped, reported.
  o.vl_len = 20;
  b = synthEnsemble(o);
  EXPECT_THROW(decodePd0(b.data(), b.size(), "tiny"), Pd0Error);

  // An impossible date: time NaN with a warning naming the offset.
  o = SynthOptions();
  o.month = 13;
  std::vector<unsigned char> two = synthEnsemble(SynthOptions());
  b = synthEnsemble(o);
  two.insert(two.end(), b.begin(), b.end());
  f = decodePd0(two.data(), two.size(), "date");
  ASSERT_EQ(f.ensembles.size(), 2u);
  EXPECT_TRUE(std::isnan(f.ensembles[1].time));
  ASSERT_FALSE(f.report.warnings.empty());
  EXPECT_NE(f.report.warnings[0].find("byte offset " + std::to_string(f.ensembles[1].byte_offset)),
            std::string::npos)
      << f.report.warnings[0];
  // the clock as recorded, zero-padded (it read "2015-13-13 6:7:35.95")
  EXPECT_NE(f.report.warnings[0].find(": real-time clock 2015-13-13 06:07:35.95 is not a valid date"),
            std::string::npos)
      << f.report.warnings[0];

  // Heading 362 deg: impossible attitude, velocities NaN in the cast.
  o = SynthOptions();
  o.heading_centi = 36200;
  b = synthEnsemble(o);
  f = decodePd0(b.data(), b.size(), "att");
  EXPECT_FALSE(f.ensembles[0].attitude_ok);
  EXPECT_EQ(f.report.impossible_attitude, 1u);
  const LadcpCast cast = pd0ToLadcpCast(f);
  EXPECT_TRUE(std::isnan(cast.u[1]));
  EXPECT_FALSE(cast.looks_down);
}

namespace {
std::vector<unsigned char> synthEnsembles(const std::vector<SynthOptions>& each) {
  std::vector<unsigned char> all;
  for (const SynthOptions& o : each) {
    const std::vector<unsigned char> b = synthEnsemble(o);
    all.insert(all.end(), b.begin(), b.end());
  }
  return all;
}
}  // namespace

// Both clocks recorded, the pre-Y2K one an hour later in ensembles 2 and 3
// (as a tool that edits only those bytes leaves them): the Y2K clock is
// used, and one warning gives the count, the first ensemble and both times.
TEST(Pd0Reader, DisagreeingRtcAndY2kClocksAreSaidOnce) {
  SynthOptions same, later;
  later.rtc_hour = later.hour + 1;
  const std::vector<unsigned char> b = synthEnsembles({same, later, later});
  const Pd0File f = decodePd0(b.data(), b.size(), "clocks.000");
  ASSERT_EQ(f.ensembles.size(), 3u);
  for (const Pd0Ensemble& e : f.ensembles)
    EXPECT_NEAR(e.time, utcSeconds(2015, 1, 13, 6, 7, 35.95), 1e-6);  // the Y2K clock
  ASSERT_EQ(f.report.warnings.size(), 1u);
  const std::string& w = f.report.warnings[0];
  EXPECT_NE(w.find("clocks.000: 2 ensembles whose Y2K clock and pre-Y2K real-time clock disagree"),
            std::string::npos) << w;
  EXPECT_NE(w.find("first #2: Y2K 2015-01-13 06:07:35.95, RTC 2015-01-13 07:07:35.95)"), std::string::npos) << w;
  EXPECT_NE(w.find("the Y2K clock is used"), std::string::npos) << w;
  EXPECT_EQ(warningKind(w), "clock_disagreement");
  // clocks within the hundredths: nothing said
  const std::vector<unsigned char> agree = synthEnsembles({same, same});
  EXPECT_TRUE(decodePd0(agree.data(), agree.size(), "same.000").report.warnings.empty());
}

// 29 February is a date only in a leap year (2016, 2000; not 2015, 1900):
// otherwise the invalid-clock path (time NaN, a warning as recorded).
TEST(Pd0Reader, TwentyNinthFebruaryOnlyInLeapYears) {
  struct Case {
    int century, yy;
    bool valid;
  };
  for (const Case c : {Case{20, 16, true}, Case{20, 0, true}, Case{20, 15, false},
                       Case{19, 0, false}}) {
    SynthOptions o;
    o.century = c.century;
    o.yy = c.yy;
    o.month = 2;
    o.day = 29;
    const std::vector<unsigned char> b = synthEnsemble(o);
    const Pd0File f = decodePd0(b.data(), b.size(), "feb29.000");
    ASSERT_EQ(f.ensembles.size(), 1u);
    const int year = c.century * 100 + c.yy;
    if (c.valid) {
      EXPECT_NEAR(f.ensembles[0].time, utcSeconds(year, 2, 29, 6, 7, 35.95), 1e-6) << year;
      EXPECT_TRUE(f.report.warnings.empty()) << year;
    } else {
      EXPECT_TRUE(std::isnan(f.ensembles[0].time)) << year;
      ASSERT_EQ(f.report.warnings.size(), 1u) << year;
      EXPECT_NE(f.report.warnings[0].find("real-time clock " + std::to_string(year) +
                                          "-02-29 06:07:35.95 is not a valid date"),
                std::string::npos) << f.report.warnings[0];
      EXPECT_EQ(warningKind(f.report.warnings[0]), "invalid_clock");
    }
  }
}
