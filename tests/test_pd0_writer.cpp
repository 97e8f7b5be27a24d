// Tests of the PD0 writer: round trip of simulated casts (both heads)
// through the independent reader (readPd0File + pd0ToLadcpCast), the header
// layout against a real Workhorse LADCP file, and input checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <iostream>
#include <string>

#include <yaml-cpp/yaml.h>

#include "compasscal/reduce/cast_reduction.h"
#include "compasscal/io/cnv_writer.h"
#include "compasscal/core/conventions.h"
#include "compasscal/io/ctd_cnv.h"
#include "compasscal/core/navigation.h"
#include "compasscal/io/pd0_cast.h"
#include "compasscal/io/pd0_layout.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/io/pd0_writer.h"
#include "compasscal/core/pressure_depth.h"
#include "compasscal/io/rdi_transform.h"
#include "compasscal/simulate/scenario.h"
#include "compasscal/simulate/simulator.h"
#include "pd0_test_util.h"

using namespace compasscal;

namespace {

/// A one-station dual-head cruise with compass errors on both heads.
SimulatedCruise dualHeadCruise() {
  const std::string text =
      "scenario: pd0-writer\n"
      "seed: 11\n"
      "start_time: 2015-01-13T06:07:35.37Z\n"
      "magnetic: {horizontal_field_nT: 25000, declination_deg: -6.98}\n"
      "compasses:\n"
      "  - {name: C1, stations: 1, spurious_field_nT: {forward: [2000, 2000], starboard: [-1500, -1500]},\n"
      "     up_spurious_field_nT: {forward: [-800, -800], starboard: [2500, 2500]}}\n"
      "cast: {depth_m: [600, 700], ensemble_s: 1.37, noise_m_s: 0.03, dropout: 0.05,\n"
      "       up_looker: true, up_heading_offset_deg: -96}\n";
  const Scenario s = scenarioFromYaml(YAML::Load(text), "pd0-writer", ".");
  return simulateCruise(s);
}

uint16_t u16(const std::vector<unsigned char>& b, std::size_t at) {
  return static_cast<uint16_t>(b[at] | (b[at + 1] << 8));
}

struct RoundTrip {
  double max_time = 0, max_heading = 0, max_pitch = 0, max_roll = 0;
  double max_uvw = 0, rms_uvw = 0, max_err_vel = 0, rms_err_vel = 0;
  std::size_t nan_mismatch = 0, compared = 0, bad_bins = 0;
};

RoundTrip roundTrip(const LadcpCast& cast, const std::string& path, const Pd0WriteOptions& opt) {
  writePd0File(cast, path, opt);
  const Pd0File f = readPd0File(path);
  EXPECT_EQ(f.report.checksum_failures, 0u);
  EXPECT_EQ(f.report.malformed_ensembles, 0u);
  EXPECT_EQ(f.report.resyncs, 0u);
  EXPECT_EQ(f.report.truncated_trailing_bytes, 0u);
  EXPECT_EQ(f.report.impossible_attitude, 0u);
  EXPECT_EQ(f.ensembles.size(), cast.ensembles());
  EXPECT_EQ(f.config.coordinates, Pd0Coordinates::Beam);
  EXPECT_DOUBLE_EQ(f.config.frequency_khz, 300.0);
  EXPECT_DOUBLE_EQ(f.config.beam_angle_deg, 20.0);
  EXPECT_TRUE(f.config.convex);
  EXPECT_EQ(f.config.beams, 4);
  EXPECT_EQ(f.config.cells, static_cast<int>(cast.bins()));
  EXPECT_EQ(f.config.looks_up, !cast.looks_down);
  EXPECT_FALSE(f.config.real_data);  // flagged as simulated
  EXPECT_DOUBLE_EQ(f.config.heading_bias_deg, 0.0);
  for (std::size_t j = 0; j < f.ensembles.size(); ++j)
    EXPECT_EQ(f.ensembles[j].number, opt.first_ensemble + j);
  std::vector<std::string> warnings;
  const LadcpCast back = pd0ToLadcpCast(f, {}, &warnings);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(back.looks_down, cast.looks_down);
  EXPECT_EQ(back.head, cast.head);
  EXPECT_EQ(back.bins(), cast.bins());
  for (std::size_t b = 0; b < cast.bins(); ++b)
    EXPECT_NEAR(back.bin_distance[b], cast.bin_distance[b], 0.005);
  RoundTrip r;
  const std::size_t nj = std::min(back.ensembles(), cast.ensembles()), nb = cast.bins();
  const Pd0Velocities earth = toEarthVelocities(f);
  double ss = 0, se = 0;
  std::size_t ne = 0;
  for (std::size_t j = 0; j < nj; ++j) {
    r.max_time = std::max(r.max_time, std::fabs(back.time[j] - cast.time[j]));
    r.max_heading = std::max(r.max_heading, std::fabs(wrap180(back.heading[j] - cast.heading[j])));
    r.max_pitch = std::max(r.max_pitch, std::fabs(back.pitch[j] - cast.pitch[j]));
    r.max_roll = std::max(r.max_roll, std::fabs(back.roll[j] - cast.roll[j]));
    for (std::size_t b = 0; b < nb; ++b) {
      const std::size_t i = j * nb + b;
      const bool bad_in = !std::isfinite(cast.u[i]);
      r.bad_bins += bad_in;
      for (auto pair : {&LadcpCast::u, &LadcpCast::v, &LadcpCast::w}) {
        const double a = (cast.*pair)[i], c = (back.*pair)[i];
        if (std::isfinite(a) != std::isfinite(c)) {
          ++r.nan_mismatch;
          continue;
        }
        if (!std::isfinite(a)) continue;
        const double d = std::fabs(a - c);
        r.max_uvw = std::max(r.max_uvw, d);
        ss += d * d;
        ++r.compared;
      }
      const double e = earth.at(j, b, 3);
      if (std::isfinite(e)) {
        r.max_err_vel = std::max(r.max_err_vel, std::fabs(e));
        se += e * e;
        ++ne;
      }
    }
  }
  r.rms_uvw = std::sqrt(ss / std::max<std::size_t>(1, r.compared));
  r.rms_err_vel = std::sqrt(se / std::max<std::size_t>(1, ne));
  std::cout << "[pd0 round trip] " << cast.head << ": " << nj << " ensembles, " << r.compared
            << " u/v/w values, " << r.bad_bins << " bad bins; max |dt| " << r.max_time
            << " s, max |d heading| " << r.max_heading << ", pitch " << r.max_pitch << ", roll "
            << r.max_roll << " deg; u/v/w max " << r.max_uvw * 1e3 << " mm/s, rms "
            << r.rms_uvw * 1e3 << " mm/s; error velocity max " << r.max_err_vel * 1e3
            << " mm/s, rms " << r.rms_err_vel * 1e3 << " mm/s\n";
  return r;
}

void expectGood(const RoundTrip& r) {
  EXPECT_GT(r.compared, 1000u);
  EXPECT_GT(r.bad_bins, 0u);
  EXPECT_EQ(r.nan_mismatch, 0u);
  // RTC 0.01 s, attitude 0.01 deg: recovered to half a unit
  EXPECT_LE(r.max_time, 0.005 + 1e-6);
  EXPECT_LE(r.max_heading, 0.005 + 1e-9);
  EXPECT_LE(r.max_pitch, 0.005 + 1e-9);
  EXPECT_LE(r.max_roll, 0.005 + 1e-9);
  // 1 mm/s beam quantum: X = (b1 - b2) / (2 sin 20) has steps of 1.46 mm/s,
  // so the best whole-mm/s beams reproduce u, v, w to <= 0.73 mm/s per
  // instrument axis; rotated by heading that is <= 1.03 mm/s, plus the tilt
  // terms.  0.5 mm/s holds for the rms, not for every value.
  EXPECT_LE(r.max_uvw, 1.25e-3);
  EXPECT_LE(r.rms_uvw, 0.5e-3);
  // error velocity E = (b1 + b2 - b3 - b4) / (2 sqrt2 sin 20): ~0
  EXPECT_LE(r.max_err_vel, 2.1e-3);
  EXPECT_LE(r.rms_err_vel, 0.8e-3);
}

}  // namespace

TEST(Pd0Writer, RoundTripDownAndUpHeads) {
  const SimulatedCruise cruise = dualHeadCruise();
  ASSERT_EQ(cruise.stations.size(), 1u);
  const SimulatedStation& st = cruise.stations[0];
  ASSERT_TRUE(st.has_up);
  pd0test::TempDir dir;
  Pd0WriteOptions opt;
  opt.first_ensemble = 65530;  // crosses the 16-bit ensemble number (MSB byte)
  expectGood(roundTrip(st.cast, dir.file("STA_001_01m.000"), opt));
  expectGood(roundTrip(st.up, dir.file("STA_001_01s.000"), opt));
}

TEST(Pd0Writer, RecordedPressureGivesPackageDepth) {
  const SimulatedCruise cruise = dualHeadCruise();
  const LadcpCast& cast = cruise.stations[0].cast;
  Pd0WriteOptions opt;
  opt.record_pressure = true;
  opt.latitude_deg = 27.0;
  const std::vector<std::uint8_t> bytes = encodePd0(cast, opt);
  const Pd0File f = decodePd0(bytes.data(), bytes.size(), "<pressure>");
  ASSERT_EQ(f.ensembles.size(), cast.ensembles());
  EXPECT_TRUE((f.config.sensors_available & 0x20) != 0);
  double max_unesco = 0, max_reader = 0;
  Pd0CastOptions copt;
  copt.latitude_deg = 27.0;
  const LadcpCast back = pd0ToLadcpCast(f, copt);
  for (std::size_t j = 0; j < f.ensembles.size(); ++j) {
    // UNESCO 1983 (the formula the writer inverts): pressure to 0.001 dbar
    max_unesco = std::max(max_unesco, std::fabs(depthFromPressureUnesco1983(
                                                    f.ensembles[j].pressure_dbar, 27.0) -
                                                cast.depth[j]));
    // the reader's depth from the recorded pressure (UNESCO 1983 as well)
    max_reader = std::max(max_reader, std::fabs(back.depth[j] - cast.depth[j]));
    EXPECT_NEAR(f.ensembles[j].depth_m, cast.depth[j], 0.05 + 1e-9);  // ED, 0.1 m
  }
  std::cout << "[pd0 pressure] max depth error: UNESCO inverse " << max_unesco * 1e3
            << " mm, reader " << max_reader * 1e3 << " mm (max depth "
            << *std::max_element(cast.depth.begin(), cast.depth.end()) << " m)\n";
  EXPECT_LE(max_unesco, 1e-3);
  EXPECT_LE(max_reader, 1e-3);
}

// A file whose ensembles go back in time (here the second half written
// first: a clock reset, or two files joined out of order) is refused with
// the file, both ensembles (number and byte offset) and their times, not
// reduced into a cast that covers 0% of the SADCP layer.
TEST(Pd0Writer, EnsemblesOutOfTimeOrderAreRefusedByName) {
  const SimulatedCruise cruise = dualHeadCruise();
  const std::vector<std::uint8_t> bytes = encodePd0(cruise.stations[0].cast);
  const Pd0File f = decodePd0(bytes.data(), bytes.size(), "<joined>");
  ASSERT_GT(f.ensembles.size(), 10u);
  EXPECT_NO_THROW(pd0ToLadcpCast(f));
  const std::size_t half = f.ensembles[f.ensembles.size() / 2].byte_offset;
  std::vector<std::uint8_t> joined(bytes.begin() + half, bytes.end());
  joined.insert(joined.end(), bytes.begin(), bytes.begin() + half);
  const Pd0File g = decodePd0(joined.data(), joined.size(), "<joined>");
  ASSERT_EQ(g.ensembles.size(), f.ensembles.size());
  const std::size_t k = f.ensembles.size() - f.ensembles.size() / 2;  // the first of the old start
  try {
    pd0ToLadcpCast(g);
    FAIL() << "no exception";
  } catch (const Pd0Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.byteOffset(), g.ensembles[k].byte_offset);
    EXPECT_EQ(m.rfind("<joined>: byte offset " + std::to_string(g.ensembles[k].byte_offset) +
                          ": ensemble " + std::to_string(g.ensembles[k].number) + " at " +
                          isoTime(g.ensembles[k].time) + " is not after ensemble " +
                          std::to_string(g.ensembles[k - 1].number) + " (byte offset " +
                          std::to_string(g.ensembles[k - 1].byte_offset) + ")",
                      0),
              0u)
        << m;
    EXPECT_NE(m.find("must be in time order"), std::string::npos) << m;
  }
}

// A configuration change partway through a file (here the EX byte from the
// 31st ensemble on, after one ensemble whose checksum is broken): the
// changed ensembles are skipped and said once, with their count, their
// positions in the file (counting the bad one) and the field that changed,
// not one warning per ensemble with the same number.
TEST(Pd0Writer, ConfigurationChangeIsSaidOnceWithTheFieldAndTheRange) {
  const SimulatedCruise cruise = dualHeadCruise();
  std::vector<std::uint8_t> bytes = encodePd0(cruise.stations[0].cast);
  const Pd0File f = decodePd0(bytes.data(), bytes.size(), "<changed>");
  const std::size_t n = f.ensembles.size();
  ASSERT_GT(n, 40u);
  bytes[f.ensembles[9].byte_offset + 40] ^= 0x55;  // the 10th ensemble's checksum fails
  for (std::size_t k = 30; k < n; ++k) pd0test::flipCoordinateTransform(&bytes, f.ensembles[k].byte_offset);
  const Pd0File g = decodePd0(bytes.data(), bytes.size(), "<changed>");
  EXPECT_EQ(g.ensembles.size(), 29u);
  EXPECT_EQ(g.report.checksum_failures, 1u);
  EXPECT_EQ(g.report.config_changed_ensembles, n - 30);
  EXPECT_EQ(g.report.malformed_ensembles, n - 30);
  int said = 0;
  for (const std::string& w : g.report.warnings) {
    if (w.find("configuration changed") == std::string::npos) continue;
    ++said;
    const unsigned ex0 = f.config.coord_transform, ex1 = ex0 ^ 0x04u;
    EXPECT_EQ(w, "<changed>: " + std::to_string(n - 30) + " ensembles (#31 to #" +
                     std::to_string(n) + ", byte offsets " +
                     std::to_string(f.ensembles[30].byte_offset) + " to " +
                     std::to_string(f.ensembles[n - 1].byte_offset) +
                     ") skipped: configuration changed from the first ensemble's (coordinate "
                     "transformation (EX) " +
                     std::to_string(ex0) + " -> " + std::to_string(ex1) + ")");
  }
  EXPECT_EQ(said, 1);
  // the checksum warning names the bad ensemble's position in the file
  EXPECT_NE(g.report.warnings.front().find("<changed>: ensemble #10 at byte offset " +
                                           std::to_string(f.ensembles[9].byte_offset) +
                                           ": checksum mismatch"),
            std::string::npos)
      << g.report.warnings.front();
}

// Thirty ensembles of thirty different configurations: twenty changes are
// said one by one, the other ten together, so that a file whose every
// ensemble is another configuration costs no search over all of them.
TEST(Pd0Writer, ManyDistinctConfigurationChangesAreSaidTogetherPastTwenty) {
  const SimulatedCruise cruise = dualHeadCruise();
  std::vector<std::uint8_t> bytes = encodePd0(cruise.stations[0].cast);
  const Pd0File f = decodePd0(bytes.data(), bytes.size(), "<many>");
  ASSERT_GT(f.ensembles.size(), 70u);
  for (std::size_t k = 30; k < 60; ++k)
    pd0test::setCoordinateTransform(&bytes, f.ensembles[k].byte_offset, [&](unsigned) {
      return f.config.coord_transform + 1 + (k - 30);
    });
  const Pd0File g = decodePd0(bytes.data(), bytes.size(), "<many>");
  EXPECT_EQ(g.report.config_changed_ensembles, 30u);
  int said = 0;
  std::string last;
  for (const std::string& w : g.report.warnings)
    if (w.find("configuration changed") != std::string::npos) {
      ++said;
      last = w;
    }
  EXPECT_EQ(said, 21);
  EXPECT_NE(last.find("10 ensembles (#51 to #60,"), std::string::npos) << last;
  EXPECT_NE(last.find("(other fields or values than the changes above)"), std::string::npos) << last;
}

// Fields of the fixed leader that set the cells' geometry or the heading,
// changed from the 31st ensemble on, each on its own: the changed ensembles
// are skipped as a configuration change naming the field and both values.
// Before, only beams, cells, EX, system configuration and cell size were
// compared: a heading bias EB of 90 deg from mid-file was ignored (the
// first ensemble's EB used throughout, a 47 deg wrong constant offset on a
// simulated station).  A bin-1 distance moved by 5 cm (firmware does, by
// cm) is no change.
TEST(Pd0Writer, GeometryAndHeadingFieldChangesAreConfigurationChanges) {
  using F = pd0::FixedLeader;
  const SimulatedCruise cruise = dualHeadCruise();
  const std::vector<std::uint8_t> clean = encodePd0(cruise.stations[0].cast);
  const Pd0File f = decodePd0(clean.data(), clean.size(), "<fields>");
  const std::size_t n = f.ensembles.size();
  ASSERT_GT(n, 40u);
  ASSERT_DOUBLE_EQ(f.config.heading_bias_deg, 0.0);
  auto add16 = [](std::uint8_t* at, int d) { pd0::put16(at, pd0::u16(at) + d); };
  struct Change {
    std::function<void(std::uint8_t*)> edit;
    std::string said;  ///< "" for no change
    bool other_angle_code = false;
  };
  const std::string bin1 = numberText(f.config.bin1_distance_m);
  const std::string blank = numberText(f.config.blank_m);
  const std::vector<Change> changes = {
      {[&](std::uint8_t* fl) { add16(fl + F::kHeadingBias, 9000); }, "heading bias (EB) deg 0 -> 90"},
      {[&](std::uint8_t* fl) { add16(fl + F::kHeadingAlignment, -4500); },
       "heading alignment (EA) deg 0 -> -45"},
      {[&](std::uint8_t* fl) { add16(fl + F::kBlank, 50); },
       "blank after transmit (WF) m " + blank + " -> " + numberText(f.config.blank_m + 0.5)},
      {[&](std::uint8_t* fl) { add16(fl + F::kBin1Distance, 100); },
       "bin-1 distance m " + bin1 + " -> " + numberText(f.config.bin1_distance_m + 1.0)},
      {[&](std::uint8_t* fl) { add16(fl + F::kBin1Distance, 5); }, ""},
      // (the whole file with the "other" beam-angle code, byte 58 first 20)
      {[&](std::uint8_t* fl) { fl[F::kBeamAngle] = 25; }, "beam angle deg 20 -> 25", true},
      {[&](std::uint8_t* fl) { fl[F::kSensorSource] &= ~0x10u; }, "heading source (EZ) compass -> EH"},
  };
  for (const Change& c : changes) {
    std::vector<std::uint8_t> bytes = clean;
    if (c.other_angle_code) pd0test::setOtherBeamAngle(&bytes, f, 20);
    for (std::size_t k = 30; k < n; ++k) pd0test::editFixedLeader(&bytes, f.ensembles[k].byte_offset, c.edit);
    const Pd0File g = decodePd0(bytes.data(), bytes.size(), "<fields>");
    if (c.said.empty()) {
      EXPECT_EQ(g.report.config_changed_ensembles, 0u);
      EXPECT_EQ(g.ensembles.size(), n);
      continue;
    }
    EXPECT_EQ(g.report.config_changed_ensembles, n - 30) << c.said;
    EXPECT_EQ(g.ensembles.size(), 30u) << c.said;
    int named = 0;
    for (const std::string& w : g.report.warnings)
      named += w.find("skipped: configuration changed from the first ensemble's (" + c.said + ")") !=
               std::string::npos;
    EXPECT_EQ(named, 1) << c.said << (g.report.warnings.empty() ? "" : ": " + g.report.warnings.back());
  }
}

TEST(Pd0Writer, LayoutMatchesRealWorkhorseFile) {
  PD0_REQUIRE_DATA("ladcp/WS1501_004_01m.000");
  const std::vector<unsigned char> real = pd0test::readBytes(data_path);
  ASSERT_GT(real.size(), 700u);
  // a cast with the real file's geometry: 20 cells of 8 m, first at 8.26 m
  LadcpCast cast;
  cast.head = "down";
  for (int b = 0; b < 20; ++b) cast.bin_distance.push_back(8.26 + 8.0 * b);
  for (int j = 0; j < 3; ++j) {
    cast.time.push_back(utcSeconds(2015, 1, 13, 6, 7, 35.95 + j));
    cast.depth.push_back(10 + j);
    cast.heading.push_back(182.39);
    cast.pitch.push_back(-2.87);
    cast.roll.push_back(-2.87);
    for (int b = 0; b < 20; ++b) {
      cast.u.push_back(0.1);
      cast.v.push_back(-1.3);
      cast.w.push_back(0.9);
    }
  }
  for (const bool down : {true, false}) {
    cast.looks_down = down;
    const std::string real_path =
        pd0test::dataDir() + (down ? "/ladcp/WS1501_004_01m.000" : "/ladcp/WS1501_004_01s.000");
    const std::vector<unsigned char> r = pd0test::readBytes(real_path);
    const std::vector<std::uint8_t> w = encodePd0(cast);
    // header: id, byte count, number of data types, offsets and their ids
    EXPECT_EQ(w[0], 0x7F);
    EXPECT_EQ(w[1], 0x7F);
    EXPECT_EQ(u16(w, 2), u16(r, 2)) << "byte count";
    EXPECT_EQ(w[5], r[5]) << "number of data types";
    const std::size_t nbytes = u16(w, 2);
    EXPECT_EQ(w.size(), 3 * (nbytes + 2));
    for (std::size_t k = 0; k < r[5]; ++k) {
      const std::size_t off = u16(r, 6 + 2 * k);
      EXPECT_EQ(u16(w, 6 + 2 * k), off) << "offset of data type " << k;
      EXPECT_EQ(u16(w, u16(w, 6 + 2 * k)), u16(r, off)) << "id of data type " << k;
    }
    // fixed leader: system configuration word (300 kHz, convex, 20 deg,
    // 4-beam Janus, up bit), beams, cells, cell size, bin 1, EX, beam angle
    const std::size_t f = u16(r, 6);
    EXPECT_EQ(u16(w, f + 4), u16(r, f + 4)) << "system configuration";
    for (std::size_t byte : {8u, 9u, 10u, 11u, 12u, 13u, 16u, 25u, 32u, 33u, 58u})
      EXPECT_EQ(w[f + byte], r[f + byte]) << "fixed leader byte " << byte;
    // checksum: sum of the ensemble's bytes modulo 65536
    unsigned sum = 0;
    for (std::size_t i = 0; i < nbytes; ++i) sum += w[i];
    EXPECT_EQ(sum & 0xFFFFu, u16(w, nbytes));
    // the reader decodes the same set-up from both
    const Pd0File fr = readPd0File(real_path);
    const Pd0File fw = decodePd0(w.data(), w.size(), "<written>");
    EXPECT_EQ(fw.config.system_config, fr.config.system_config);
    EXPECT_EQ(fw.config.cells, fr.config.cells);
    EXPECT_DOUBLE_EQ(fw.config.cell_size_m, fr.config.cell_size_m);
    EXPECT_DOUBLE_EQ(fw.config.bin1_distance_m, fr.config.bin1_distance_m);
    EXPECT_EQ(fw.config.coord_transform, fr.config.coord_transform);
    EXPECT_EQ(fw.config.looks_up, fr.config.looks_up);
    EXPECT_TRUE(fw.ensembles[0].has_bottom_track);
    EXPECT_EQ(fw.ensembles[0].bt_range_m[0], 0.0);
    EXPECT_NEAR(fw.ensembles[0].heading_deg, 182.39, 1e-9);
    EXPECT_NEAR(fw.ensembles[0].time, utcSeconds(2015, 1, 13, 6, 7, 35.95), 1e-6);
  }
}

TEST(Pd0Writer, RejectsUnencodableCasts) {
  LadcpCast cast;
  EXPECT_THROW(encodePd0(cast), std::invalid_argument);  // no ensembles
  cast.bin_distance = {8, 16, 25};
  cast.time = {utcSeconds(2015, 1, 1)};
  cast.depth = {10};
  cast.heading = {10};
  cast.pitch = {1};
  cast.roll = {1};
  cast.u = cast.v = cast.w = {0.1, 0.1, 0.1};
  EXPECT_THROW(encodePd0(cast), std::invalid_argument);  // unequal spacing
  cast.bin_distance = {8, 16, 24};
  EXPECT_NO_THROW(encodePd0(cast));
  cast.pitch = {95};
  EXPECT_THROW(encodePd0(cast), std::invalid_argument);
  cast.pitch = {1};
  cast.time = {utcSeconds(2090, 1, 1)};
  EXPECT_THROW(encodePd0(cast), std::invalid_argument);  // beyond the 2-digit RTC
  cast.time = {utcSeconds(2015, 1, 1)};
  Pd0WriteOptions opt;
  opt.frequency_khz = 250;
  EXPECT_THROW(encodePd0(cast, opt), std::invalid_argument);
  EXPECT_EQ(pd0WriterOffsets(20, true), (std::vector<std::uint16_t>{20, 79, 144, 306, 388, 470, 552}));
}

// The raw route loses nothing the reduction needs: casts rebuilt from the
// written files (PD0 velocities and attitude, package depth from the CTD
// .cnv with its clock offset undone) reduce to the same virtual casts as the
// simulator's in-memory casts.
TEST(Pd0Writer, RawCastsReduceLikeTheSimulatedOnes) {
  const std::string text =
      "scenario: raw-reduce\n"
      "seed: 3\n"
      "start_time: 2001-05-01T00:00:00Z\n"
      "station_interval_h: 3\n"
      "track: [[50, -30], [52, -32]]\n"
      "magnetic: {horizontal_field_nT: 18000, declination_deg: -12.5}\n"
      "compasses:\n"
      "  - {name: C1, stations: 4, spurious_field_nT: {forward: [3000, 3000], starboard: [-2000, -2000]}}\n"
      "cast: {depth_m: [600, 1200], ensemble_s: 2.0, noise_m_s: 0.03, ctd_clock_offset_s: 4.2}\n";
  const Scenario sc = scenarioFromYaml(YAML::Load(text), "raw-reduce", ".");
  const SimulatedCruise sim = simulateCruise(sc);
  const Navigation& nav = sim.navigation;
  const ReductionSettings rs;
  pd0test::TempDir dir;
  double worst = 0;
  int compared = 0;
  for (std::size_t k = 0; k < sim.stations.size(); ++k) {
    const LadcpCast& mem = sim.stations[k].cast;
    const double lat = sim.truth[k].lat;
    const std::string pd0 = dir.file("STA_" + std::to_string(k) + "_01m.000");
    const std::string cnv = dir.file("STA_" + std::to_string(k) + "_time.cnv");
    writePd0File(mem, pd0);
    writeCtdCnv(ctdSeriesFromCast(mem, lat, sim.truth[k].lon, 1.0, sc.ctd_clock_offset_s), cnv);
    LadcpCast raw = pd0ToLadcpCast(readPd0File(pd0));
    const CtdCast ctd = readCtdCnv(cnv);
    // package depth at the ensembles from the CTD, on the LADCP clock
    std::size_t i = 0;
    for (std::size_t j = 0; j < raw.ensembles(); ++j) {
      const double t = raw.time[j] + sc.ctd_clock_offset_s;
      while (i + 2 < ctd.scans() && ctd.time[i + 1] < t) ++i;
      const double f = std::clamp((t - ctd.time[i]) / (ctd.time[i + 1] - ctd.time[i]), 0.0, 1.0);
      const double p = ctd.pressure_dbar[i] + f * (ctd.pressure_dbar[i + 1] - ctd.pressure_dbar[i]);
      raw.depth[j] = depthFromPressureUnesco1983(p, lat);
    }
    const double D = sim.truth[k].declination_deg;
    const StationReduction a = reduceStation(mem, D, nav, sim.sadcp, rs);
    const StationReduction b = reduceStation(raw, D, nav, sim.sadcp, rs);
    ASSERT_EQ(a.ok, b.ok) << a.reason << " / " << b.reason;
    if (!a.ok) continue;
    for (int w = 0; w < 3; ++w) {
      ASSERT_EQ(a.cast_ok[w], b.cast_ok[w]);
      if (!a.cast_ok[w]) continue;
      for (const auto& ab : {std::pair<double, double>{0, 0},
                             {sim.truth[k].a_deg, sim.truth[k].b_deg}}) {
        const Complex va = a.cast[w].evaluateSinusoid(ab.first, ab.second);
        const Complex vb = b.cast[w].evaluateSinusoid(ab.first, ab.second);
        worst = std::max(worst, std::abs(va - vb));
        ++compared;
      }
      EXPECT_EQ(a.cast[w].sadcp, b.cast[w].sadcp);
    }
  }
  std::cout << "[raw route] " << compared << " virtual-cast velocities: max |raw - simulated| "
            << worst * 1e3 << " mm/s\n";
  EXPECT_GE(compared, 12);
  EXPECT_LT(worst, 1e-3);
}
