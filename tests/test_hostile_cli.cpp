// The command line facing mistakes (issue 12): each case's message and exit
// code.  Exit codes: 0 success, 1 data file, 2 config or arguments, 3 not
// converged, 4 nothing usable.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>
#include <map>
#include <set>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/io/codas_netcdf.h"
#include "compasscal/io/folder_lock.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/report/output_tables.h"
#include "fixtures.h"

namespace {

struct CliResult {
  int rc = -1;
  std::string out;  ///< stdout and stderr together
};

CliResult cli(const std::string& args) {
  static int n = 0;
  const std::string log = "/tmp/compasscal_hcli_" + std::to_string(::getpid()) + "_" +
                          std::to_string(n++) + ".log";
  const std::string cmd = std::string(COMPASSCAL_BINARY) + " " + args + " >" + log + " 2>&1";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log);
  r.out.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  std::remove(log.c_str());
  return r;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// A small simulated cruise in a folder of its own: `stations` stations of
/// one compass with the given spurious field (forward and starboard, nT,
/// first and last station), from `start`; `format` "" (netCDF layout) or
/// "--format pd0" (raw PD0 and CNV).  Returns the simulation's folder
/// (cruise.yaml, sadcp.nc, truth.csv and ladcp/ or raw/).
std::string simulatedCruise(const std::string& tag, int stations, int seed,
                            const std::string& field, const std::string& start,
                            const std::string& format) {
  const std::string dir = compasscal_test::tempFolder("hcli_" + tag);
  std::ofstream(dir + "/scn.yaml")
      << "scenario: " << tag << "\nseed: " << seed << "\nstart_time: " << start << "\n"
      << "track: [[50, -30], [51, -31]]\n"
         "magnetic: {horizontal_field_nT: 18000, declination_deg: -10}\n"
         "compasses:\n  - {name: A, stations: "
      << stations << ", spurious_field_nT: " << field << "}\n"
      << "cast: {depth_m: [500, 700], ensemble_s: 3}\n";
  const CliResult r = cli("simulate " + dir + "/scn.yaml --out " + dir + "/sim " + format);
  EXPECT_EQ(r.rc, 0) << r.out;
  return dir + "/sim";
}

/// A three-station simulated cruise (netCDF layout); start is the
/// scenario's start time.
std::string simulated(const std::string& tag, const std::string& start) {
  return simulatedCruise(tag, 3, 3, "{forward: [3000, 3000], starboard: [0, 0]}", start, "");
}

/// A small simulated cruise of raw files (PD0 and CNV) from 2001-05-01.
std::string simulatedRaw(const std::string& tag, int stations, int seed,
                         const std::string& field) {
  return simulatedCruise(tag, stations, seed, field, "2001-05-01T00:00:00Z", "--format pd0");
}

const std::string& cruise() {
  static const std::string d = simulated("a", "2001-05-01T00:00:00Z");
  return d;
}

#define EXPECT_HAS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

}  // namespace

TEST(HostileCli, VersionFromCMakeAndGit) {
  const CliResult r = cli("--version");
  EXPECT_EQ(r.rc, 0);
  EXPECT_TRUE(std::regex_search(r.out, std::regex("^compasscal [0-9]+\\.[0-9]+\\.[0-9]+ \\(git ([0-9a-f]{7,}|unknown)\\)")))
      << r.out;
  // the commit the source tree is at (the binary is built from it before
  // the tests run), where the tree is a git checkout: read at build time,
  // not at the last configure
  const std::string head_file = "/tmp/compasscal_test_head_" + std::to_string(::getpid());
  if (std::system(("git -C '" + compasscal_test::sourceDir() + "' rev-parse --short=12 HEAD > " +
                   head_file + " 2>/dev/null").c_str()) == 0) {
    std::string head = slurp(head_file);
    head.erase(head.find_last_not_of("\n") + 1);
    EXPECT_NE(r.out.find("(git " + head + ")"), std::string::npos) << r.out << " against HEAD " << head;
  }
  std::remove(head_file.c_str());
}

// Issue 12: "A subcommand is required" for an unknown subcommand.
TEST(HostileCli, UnknownSubcommandIsNamed) {
  const CliResult r = cli("calibrate x.yaml");
  EXPECT_EQ(r.rc, 2);
  EXPECT_HAS(r.out, "compasscal: unknown subcommand 'calibrate' (subcommands: ");
  EXPECT_HAS(r.out, "run, simulate");
}

// Issue 11: simulate --format is an enum the library names; an unknown
// value is refused before any work, naming the valid ones.
TEST(HostileCli, SimulateRefusesAnUnknownFormatNamingTheValidOnes) {
  CliResult r = cli("simulate no_such.yaml --out /tmp/never_written --format nc");
  EXPECT_EQ(r.rc, 2);
  EXPECT_HAS(r.out, "unknown value 'nc' (valid: netcdf or pd0)");
  r = cli("simulate no_such.yaml --out /tmp/never_written --format pd0 --coordinates ship");
  EXPECT_EQ(r.rc, 2);
  EXPECT_HAS(r.out, "unknown value 'ship' (valid: beam or earth)");
}

// Issue 12: `run` given a folder said basic_filebuf::underflow.
TEST(HostileCli, RunGivenAFolder) {
  const CliResult r = cli("run " + cruise());
  EXPECT_EQ(r.rc, 2);
  EXPECT_HAS(r.out, cruise() + ": is a folder, not a YAML file");
}

// Issue 12: pd0 --out into a missing folder said "Permission denied";
// pd0 X --out X overwrote the raw file.
TEST(HostileCli, Pd0OutputIntoAMissingFolderOrOntoTheInput) {
  REQUIRE_SHARED();
  const std::string dir = compasscal_test::tempFolder("hcli_pd0");
  const std::string raw = dir + "/x.000";
  {
    std::ofstream(raw, std::ios::binary) << slurp(compasscal_test::sharedData() + "/pd0/RDI_test01.000");
  }
  const std::string before = slurp(raw);
  CliResult r = cli("pd0 " + raw + " --out " + dir + "/no/such/x.nc");
  EXPECT_EQ(r.rc, 2);
  EXPECT_HAS(r.out, "--out " + dir + "/no/such/x.nc: the folder " + dir + "/no/such does not exist");
  r = cli("pd0 " + raw + " --out " + raw);
  EXPECT_EQ(r.rc, 2);
  EXPECT_HAS(r.out, "is the input file: it would be overwritten");
  r = cli("pd0 " + raw + " --out " + dir + "/./x.000");
  EXPECT_EQ(r.rc, 2);
  EXPECT_EQ(slurp(raw), before);
  EXPECT_EQ(cli("pd0 " + raw + " --out " + dir + "/x.nc").rc, 0);
}

// Issue 12: a missing magnetic model was exit 1 (it is a config problem).
TEST(HostileCli, MissingMagneticModelIsAConfigError) {
  const std::string cfg = cruise() + "/nomodel.yaml";
  std::string text = slurp(cruise() + "/cruise.yaml");
  text.replace(text.find("magnetic: {declination_deg: -10}"), std::string("magnetic: {declination_deg: -10}").size(),
               "magnetic: {model: nosuchmodel, model_path: ladcp}");
  std::ofstream(cfg) << text;
  const CliResult r = cli("run " + cfg + " --quiet");
  EXPECT_EQ(r.rc, 2);
  EXPECT_HAS(r.out, "key 'magnetic.model': cannot load magnetic model 'nosuchmodel'");
}

// Issue 12: every station skipped was exit 0.
TEST(HostileCli, NothingUsableIsExitFour) {
  const std::string cfg = cruise() + "/noneusable.yaml";
  std::ofstream(cfg) << slurp(cruise() + "/cruise.yaml") << "reduction: {min_ensembles: 1000000}\n";
  const std::string out = cruise() + "/../out_none";
  const CliResult r = cli("run " + cfg + " --quiet --out " + out);
  EXPECT_EQ(r.rc, 4) << r.out;
  EXPECT_HAS(r.out, "compasscal: no usable station: all 3 were skipped");
  const std::string stations = slurp(out + "/stations.csv");
  EXPECT_HAS(stations, "usable ensembles");  // each row's reason
}

// Issue 12: every station skipped was exit 0, for each of its causes: no
// station in any segment, a pattern whose files are all missing (4: nothing
// usable), an all-fill SADCP (1: the file is refused, naming it).
TEST(HostileCli, NothingUsableForEachCause) {
  std::string text = slurp(cruise() + "/cruise.yaml");
  const std::string seg = "stations: [1, 3]";
  ASSERT_NE(text.find(seg), std::string::npos) << text;
  std::ofstream(cruise() + "/noseg.yaml") << text.replace(text.find(seg), seg.size(),
                                                          "stations: [100, 200]");
  CliResult r = cli("run " + cruise() + "/noseg.yaml --quiet --out " + cruise() + "/../out_noseg");
  EXPECT_EQ(r.rc, 4) << r.out;
  EXPECT_HAS(r.out, "station 1 is in no compass segment");
  EXPECT_HAS(r.out, "compasscal: no usable station: all 3 were skipped");

  std::ofstream(cruise() + "/pattern.yaml")
      << "cruise: pattern\ninputs:\n  ladcp:\n    format: pd0\n    head: down\n"
         "    pattern: {down: \"raw/{station:03d}_01m.000\", ctd: \"ctd/{station:03d}.cnv\", "
         "stations: [1, 3]}\n"
         "  sadcp: {format: codas_netcdf, file: sadcp.nc}\n  navigation: sadcp\n"
         "magnetic: {declination_deg: -10}\nsegments:\n  - {name: A, stations: [1, 3]}\n";
  r = cli("run " + cruise() + "/pattern.yaml --quiet --out " + cruise() + "/../out_pattern");
  EXPECT_EQ(r.rc, 4) << r.out;
  EXPECT_HAS(r.out, "skipped station 1 (" + cruise() + "/raw/001_01m.000)");
  EXPECT_HAS(r.out, "skipped station 1 (" + cruise() + "/raw/001_01m.000): missing file(s): " +
                       cruise() + "/raw/001_01m.000, " + cruise() + "/ctd/001.cnv");  // both named, the station once
  // said once, in the skipped list (it was a run warning as well)
  EXPECT_EQ(r.out.find("warning: skipped"), std::string::npos) << r.out;
  EXPECT_HAS(r.out, "compasscal: no usable station: all 3 were skipped");

  compasscal::SadcpProfiles s = compasscal::readCodasNetcdf(cruise() + "/sadcp.nc");
  s.u.assign(s.u.size(), NAN);
  s.v.assign(s.v.size(), NAN);
  const std::string fill = compasscal_test::tempFolder("hcli_fill");
  compasscal::writeCodasNetcdf(s, "x", fill + "/sadcp.nc");
  text = slurp(cruise() + "/cruise.yaml");
  text.replace(text.find("file: sadcp.nc"), 14, "file: " + fill + "/sadcp.nc");
  std::ofstream(cruise() + "/fill.yaml") << text;
  r = cli("run " + cruise() + "/fill.yaml --quiet --out " + cruise() + "/../out_fill");
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_HAS(r.out, fill + "/sadcp.nc: variables u, v: no valid velocity");
}

// Issue 12: "covers 0%" was said for several unrelated causes; the causes
// that are file mistakes are refused on reading (a profile .cnv, pressure
// x1000: tests/test_ctd_cnv.cpp), and a layer the casts do not reach says
// which depths each side spans.
TEST(HostileCli, LayerBeyondTheCastsSaysWhatEachSideSpans) {
  std::ofstream(cruise() + "/deep.yaml") << slurp(cruise() + "/cruise.yaml")
                                         << "virtual_casts: {sadcp_layer_m: [2000, 3000]}\n";
  const CliResult r = cli("run " + cruise() + "/deep.yaml --quiet --out " + cruise() + "/../out_deep");
  EXPECT_EQ(r.rc, 4) << r.out;
  EXPECT_TRUE(std::regex_search(
      r.out, std::regex("skipped station 1 \\(.*sta_001.nc\\): mean cast unusable: LADCP covers "
                        "only 0% of the SADCP layer 2000-3000 m \\(the mean window's shear "
                        "profile spans [0-9]+-[0-9]+ m\\)")))
      << r.out;
}

namespace {
/// Whether text is well-formed UTF-8 (RFC 3629: no overlong forms, no
/// surrogates, nothing above U+10FFFF).
bool validUtf8(const std::string& text) {
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const auto* end = p + text.size();
  while (p < end) {
    const unsigned c = *p++;
    int more = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
    if (more < 0 || end - p < more) return false;
    unsigned cp = more == 0 ? c : more == 1 ? (c & 0x1f) : more == 2 ? (c & 0x0f) : (c & 0x07);
    for (int k = 0; k < more; ++k) {
      if ((*p >> 6) != 2) return false;
      cp = cp << 6 | (*p++ & 0x3f);
    }
    const unsigned least[] = {0, 0x80, 0x800, 0x10000};
    if (cp < least[more] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return false;
  }
  return true;
}

// A pattern over a range with gaps: 247 of 250 stations skipped.  The
// console lists the first 20 and the report the first 200, each saying how
// many more there are and where every one is (stations.csv has all 250).
TEST(HostileCli, ManySkippedStationsAreCountedNotListedEach) {
  const std::string sim =
      simulatedRaw("many", 3, 3, "{forward: [3000, 3000], starboard: [0, 0]}");
  const std::string dir = sim + "/..";
  std::string text = slurp(dir + "/sim/cruise.yaml");
  for (std::size_t at; (at = text.find("stations: [1, 3]")) != std::string::npos;)
    text.replace(at, 16, "stations: [1, 250]");
  std::ofstream(dir + "/sim/many.yaml") << text;
  const CliResult r = cli("run " + dir + "/sim/many.yaml --quiet --out " + dir + "/out");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_HAS(r.out, "250 stations, 247 skipped");
  EXPECT_HAS(r.out, "skipped station 23 (");  // the 20th skipped
  EXPECT_EQ(r.out.find("skipped station 24 ("), std::string::npos) << r.out;
  EXPECT_HAS(r.out, "... and 227 more skipped stations (247 in all, each in stations.csv");
  const std::string html = slurp(dir + "/out/report.html");
  EXPECT_HAS(html, "The first 200 of 247 skipped stations are listed here");
  EXPECT_NE(html.find("<tr><td>203</td><td class=t>"), std::string::npos);  // the 200th
  EXPECT_EQ(html.find("<tr><td>204</td><td class=t>"), std::string::npos);
  const std::string csv = slurp(dir + "/out/stations.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 251);  // header and every station
}

/// Column `name` of a stations.csv by the cast start (column time).
std::map<std::string, double> byCastTime(const std::string& csv_path, const std::string& name) {
  std::istringstream in(slurp(csv_path));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  for (std::stringstream h(line); std::getline(h, line, ',');) head.push_back(line);
  const auto col = [&](const std::string& c) {
    return static_cast<std::size_t>(std::find(head.begin(), head.end(), c) - head.begin());
  };
  std::map<std::string, double> out;
  for (std::string row; std::getline(in, row);) {
    std::vector<std::string> f;
    for (std::stringstream r(row); std::getline(r, line, ',');) f.push_back(line);
    if (f.size() > col(name) && !f[col(name)].empty()) out[f[col("time")]] = std::stod(f[col(name)]);
  }
  return out;
}

// A PD0 file that ends on the way up (the recorder's memory full, a
// battery), mid-ensemble: the station is fitted on its down cast, and the
// run says which virtual casts it lost and why, not "skipped".
TEST(HostileCli, ACastCutShortOnTheWayUpIsFittedOnItsDownCast) {
  const std::string sim =
      simulatedRaw("cutup", 4, 7, "{forward: [3000, 3000], starboard: [-2000, -2000]}");
  const std::string pd0 = sim + "/raw/STA_002_01m.000";
  const std::string bytes = slurp(pd0);
  std::ofstream(pd0, std::ios::binary) << bytes.substr(0, bytes.size() * 6 / 10 + 37);
  const CliResult r = cli("run " + sim + "/cruise.yaml --quiet --out " + sim + "/../out");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_HAS(r.out, "4 stations, 0 skipped");
  EXPECT_HAS(r.out, "1 truncated_ensemble");
  EXPECT_HAS(r.out, "1 unusable_window");
  const std::string csv = slurp(sim + "/../out/stations.csv");
  EXPECT_HAS(csv, "STA_002_01m.000: ensemble #");
  EXPECT_TRUE(std::regex_search(
      csv, std::regex("up virtual cast unusable: LADCP covers only [0-9]+% of the SADCP layer "
                      "30-300 m [^|]*; mean virtual cast unusable: [^|]*; fitted on the down "
                      "cast only")))
      << csv;
  const auto joint = byCastTime(sim + "/../out/stations.csv", "joint_a_deg");
  EXPECT_EQ(joint.size(), 4u);
  for (const auto& [t, a] : joint) EXPECT_TRUE(std::isfinite(a)) << t;
}

// Station numbers that do not follow the casts (station 2's files are the
// fifth cast's and the other way round, as when a station is repeated
// later): the walks chain the stations by cast time, so every cast gets
// the same fit as with the numbers in order, and a warning says so.
TEST(HostileCli, StationsNumberedOutOfTimeOrderAreFittedInTimeOrder) {
  const std::string dir =
      simulatedRaw("order", 6, 5, "{forward: [2000, 6000], starboard: [1000, -3000]}") + "/..";
  CliResult r = cli("run " + dir + "/sim/cruise.yaml --quiet --out " + dir + "/in_order");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_EQ(r.out.find("cast before a lower-numbered one"), std::string::npos) << r.out;
  for (const std::string ext : {"_01m.000", "_time.cnv"}) {
    const std::string a = dir + "/sim/raw/STA_002" + ext, b = dir + "/sim/raw/STA_005" + ext;
    ASSERT_EQ(std::rename(a.c_str(), (a + ".x").c_str()), 0);
    ASSERT_EQ(std::rename(b.c_str(), a.c_str()), 0);
    ASSERT_EQ(std::rename((a + ".x").c_str(), b.c_str()), 0);
  }
  std::string text = slurp(dir + "/sim/cruise.yaml");
  text.erase(text.find("  truth: truth.csv\n"), 18);  // its station numbers are the old ones
  std::ofstream(dir + "/sim/swapped.yaml") << text;
  r = cli("run " + dir + "/sim/swapped.yaml --quiet --out " + dir + "/swapped");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_HAS(r.out, "warning: 3 station(s) cast before a lower-numbered one (first: station 3 at ");
  EXPECT_HAS(r.out, "after station 2 at ");
  for (const char* column : {"joint_a_deg", "joint_b_deg", "grid_a_deg", "best_a_deg", "best_sa_deg"}) {
    const auto before = byCastTime(dir + "/in_order/stations.csv", column);
    const auto after = byCastTime(dir + "/swapped/stations.csv", column);
    ASSERT_EQ(before.size(), 6u) << column;
    ASSERT_EQ(after.size(), 6u) << column;
    for (const auto& kv : before)
      EXPECT_NEAR(after.at(kv.first), kv.second, 1e-6 * (1 + std::fabs(kv.second)))
          << column << " of the cast at " << kv.first;
  }
}

/// Run a simulated raw cruise whose files were changed, as sim/NAME.yaml
/// without its truth (whose station numbers are the old ones), into
/// sim/../out.
CliResult runChangedRaw(const std::string& sim, const std::string& name) {
  std::string text = slurp(sim + "/cruise.yaml");
  text.erase(text.find("  truth: truth.csv\n"), 18);
  std::ofstream(sim + "/" + name + ".yaml") << text;
  return cli("run " + sim + "/" + name + ".yaml --quiet --out " + sim + "/../out");
}

// One cast given twice (station 2's files copied over station 4's): both
// are fitted, so that cast weighs twice; the run says so.
TEST(HostileCli, TheSameCastUnderTwoNumbersIsSaid) {
  const std::string sim =
      simulatedRaw("twice", 5, 6, "{forward: [3000, 3000], starboard: [0, 0]}");
  for (const std::string ext : {"_01m.000", "_time.cnv"})
    std::filesystem::copy_file(sim + "/raw/STA_002" + ext, sim + "/raw/STA_004" + ext,
                               std::filesystem::copy_options::overwrite_existing);
  const CliResult r = runChangedRaw(sim, "twice");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_HAS(r.out, "warning: 1 pair(s) of stations whose casts start at the same second "
                    "(first: stations 2 and 4 at 2001-05-01T");
  EXPECT_HAS(slurp(sim + "/../out/summary.json"), "the same cast given twice?");
}

// Station 4 made of the second half of station 2's ensembles (with its
// CTD): the two casts overlap in time from station 4's start to their
// common end, so that stretch weighs twice; the run names the pair.  The
// clean cruise says nothing of overlaps.  Before, both were fitted silently
// (only casts starting at the same second were said).
TEST(HostileCli, CastsOverlappingInTimeAreSaid) {
  const std::string sim =
      simulatedRaw("overlap", 5, 6, "{forward: [3000, 3000], starboard: [0, 0]}");
  const CliResult clean = cli("run " + sim + "/cruise.yaml --quiet --out " + sim + "/../clean");
  ASSERT_EQ(clean.rc, 0) << clean.out;
  EXPECT_EQ(clean.out.find("overlap in time"), std::string::npos) << clean.out;
  const compasscal::Pd0File f = compasscal::readPd0File(sim + "/raw/STA_002_01m.000");
  ASSERT_GT(f.ensembles.size(), 100u);
  const std::size_t from = f.ensembles[f.ensembles.size() / 2].byte_offset;
  const std::string bytes = slurp(sim + "/raw/STA_002_01m.000");
  std::ofstream(sim + "/raw/STA_004_01m.000", std::ios::binary) << bytes.substr(from);
  std::filesystem::copy_file(sim + "/raw/STA_002_time.cnv", sim + "/raw/STA_004_time.cnv",
                             std::filesystem::copy_options::overwrite_existing);
  const CliResult r = runChangedRaw(sim, "overlap");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_HAS(r.out, "warning: 1 pair(s) of stations whose casts overlap in time: 2 and 4 (2001-05-01T");
  EXPECT_EQ(r.out.find("same second"), std::string::npos) << r.out;
  EXPECT_HAS(slurp(sim + "/../out/summary.json"), "the shared time weighing twice");
}

}  // namespace

// Issue 12: a binary file copied raw bytes into summary.json (invalid
// UTF-8).  A station file with a non-UTF-8 name and binary content: the run
// goes on without it and summary.json stays valid UTF-8.
TEST(HostileCli, BinaryBytesKeepSummaryJsonValidUtf8) {
  EXPECT_TRUE(validUtf8("plain \xc3\xa9 \xe2\x82\xac \xf0\x9f\x8c\x8a"));
  EXPECT_FALSE(validUtf8("sta_\xff\xfe"));
  EXPECT_FALSE(validUtf8("\xc0\xaf"));  // overlong '/'
  const std::string dir = compasscal_test::tempFolder("hcli_utf8");
  ASSERT_EQ(std::system(("cp -r " + cruise() + "/. " + dir).c_str()), 0);
  std::ofstream(dir + "/ladcp/sta_\xff\xfe.nc", std::ios::binary) << "\x7f" "ELF\xff\xfe\x80 binary";
  const CliResult r = cli("run " + dir + "/cruise.yaml --quiet --out " + dir + "/out");
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_HAS(r.out, "not a netCDF file");
  const std::string js = slurp(dir + "/out/summary.json");
  EXPECT_HAS(js, "not a netCDF file");
  EXPECT_TRUE(validUtf8(js)) << js;
}

// Issue 12: an SADCP that does not overlap the casts said "no navigation
// at the cast start".
TEST(HostileCli, SadcpOfAnotherTimeIsNamedAsSuch) {
  static const std::string other = simulated("b", "2003-07-01T00:00:00Z");
  const std::string cfg = cruise() + "/othersadcp.yaml";
  std::string text = slurp(cruise() + "/cruise.yaml");
  text.replace(text.find("file: sadcp.nc"), 14, "file: " + other + "/sadcp.nc");
  std::ofstream(cfg) << text;
  const CliResult r = cli("run " + cfg + " --quiet --out " + cruise() + "/../out_other");
  EXPECT_EQ(r.rc, 4) << r.out;
  EXPECT_HAS(r.out, "outside the navigation of " + other + "/sadcp.nc");
  EXPECT_HAS(r.out, "the files do not overlap in time");
}

// Issue 12: --truth from another cruise invented a truth row.
TEST(HostileCli, TruthOfAnotherCruiseIsRefused) {
  static const std::string other = simulated("c", "2002-02-01T00:00:00Z");
  const CliResult r = cli("run " + cruise() + "/cruise.yaml --quiet --truth " + other +
                          "/truth.csv --out " + cruise() + "/../out_truth");
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_HAS(r.out, other + "/truth.csv: station 1 starts at 2002-02-01");
  EXPECT_HAS(r.out, "a truth table of another cruise?");
}

// The hand-written man page documents every subcommand and option the
// program has.
TEST(HostileCli, ManPageCoversEveryOption) {
  const std::string man = slurp(compasscal_test::sourceDir() + "/docs/compasscal.1");
  ASSERT_FALSE(man.empty());
  for (const char* sub : {"", "run", "simulate", "pd0", "report", "apply"}) {
    const CliResult r = cli(std::string(sub) + " --help");
    ASSERT_EQ(r.rc, 0) << sub;
    std::smatch m;
    std::string rest = r.out;
    while (std::regex_search(rest, m, std::regex("--([a-z]+)"))) {
      EXPECT_HAS(man, "\\-\\-" + m[1].str());
      rest = m.suffix();
    }
    if (*sub) {
      EXPECT_HAS(man, std::string(".B ") + sub);
    }
  }
  for (const char* code : {".B 0", ".B 1", ".B 2", ".B 3", ".B 4"}) EXPECT_HAS(man, code);
}

// Issue 12: --out set to the input folder made a second run read its own
// corrected.nc as a station.
TEST(HostileCli, OutputFolderHoldingTheInputsIsRefused) {
  const std::string cfg = cruise() + "/allnc.yaml";
  std::string text = slurp(cruise() + "/cruise.yaml");
  text.replace(text.find("ladcp/sta_*.nc"), 14, "ladcp/*.nc");
  std::ofstream(cfg) << text;
  const CliResult r = cli("run " + cfg + " --quiet --out " + cruise() + "/ladcp");
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_HAS(r.out, "output folder " + cruise() + "/ladcp holds the run's input " + cruise() +
                        "/ladcp/sta_001.nc");
  EXPECT_FALSE(std::ifstream(cruise() + "/ladcp/corrected.nc").good());
}

// Issue 12: cruise: "../../../x" without output.folder wrote outside the
// output tree.
TEST(HostileCli, CruiseNameCannotLeaveTheOutputTree) {
  const std::string cfg = cruise() + "/escape.yaml";
  std::string text = slurp(cruise() + "/cruise.yaml");
  text.replace(text.find("cruise: \"a\""), 11, "cruise: \"../../../x\"");
  text.replace(text.find("output: {folder: out}"), 21, "");
  std::ofstream(cfg) << text;
  const CliResult r = cli("run " + cfg + " --quiet");
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_HAS(r.out, "key 'cruise': '../../../x' is used as a folder name");
}

// Issue 12: a failed rerun into an existing folder left a mix of new and old
// outputs.  Now the set is replaced whole, or not at all; a user's own file
// beside the outputs survives.
TEST(HostileCli, FailedRerunLeavesTheOldOutputsIntact) {
  const std::string out = cruise() + "/../out_set";
  ASSERT_EQ(cli("run " + cruise() + "/cruise.yaml --quiet --out " + out).rc, 0);
  std::ofstream(out + "/notes.txt") << "mine";
  const std::string stations = slurp(out + "/stations.csv");
  const std::string summary = slurp(out + "/summary.json");
  // a rerun that fails while working: the SADCP file is now corrupt
  const std::string dir = compasscal_test::tempFolder("hcli_rerun");
  std::ofstream(dir + "/sadcp.nc") << "not netCDF";
  std::string text = slurp(cruise() + "/cruise.yaml");
  text.replace(text.find("file: sadcp.nc"), 14, "file: " + dir + "/sadcp.nc");
  text.replace(text.find("ladcp/sta_*.nc"), 14, cruise() + "/ladcp/sta_*.nc");
  text.replace(text.find("truth: truth.csv"), 16, "truth: " + cruise() + "/truth.csv");
  std::ofstream(dir + "/cruise.yaml") << text;
  const CliResult r = cli("run " + dir + "/cruise.yaml --quiet --out " + out);
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_EQ(slurp(out + "/stations.csv"), stations);
  EXPECT_EQ(slurp(out + "/summary.json"), summary);
  EXPECT_EQ(slurp(out + "/notes.txt"), "mine");
  // a successful rerun replaces the set and keeps the user's file
  ASSERT_EQ(cli("run " + cruise() + "/cruise.yaml --quiet --out " + out).rc, 0);
  EXPECT_EQ(slurp(out + "/notes.txt"), "mine");
  EXPECT_EQ(std::system(("ls -d " + out + ".partial-* " + out + ".old-* >/dev/null 2>&1").c_str()) == 0,
            false);
}

// `apply --model` with a name that is no model: refused before anything is
// read, naming every model it accepts.
// `apply` without --model gives each station its segment's recommended
// model; its first line named only one (the first segment's) as if it were
// the cruise's (until 2026-12-25).  Now it counts the files of each model,
// which the per-file lines confirm.
TEST(HostileCli, ApplyNamesEachModelItApplies) {
  const std::string sim =
      simulatedRaw("apply_models", 8, 7, "{forward: [3000, 3000], starboard: [-2000, -2000]}");
  // two segments: six stations (a heading-dependent model) and two (the
  // constant: too few for any other)
  std::string text = slurp(sim + "/cruise.yaml");
  const std::string one = "- {name: \"A\", stations: [1, 8]}";
  ASSERT_NE(text.find(one), std::string::npos) << text;
  text.replace(text.find(one), one.size(),
               "- {name: \"A\", stations: [1, 6]}\n  - {name: \"B\", stations: [7, 8]}");
  std::ofstream(sim + "/two.yaml") << text;
  const CliResult run = cli("run " + sim + "/two.yaml --quiet --out " + sim + "/../out");
  ASSERT_EQ(run.rc, 0) << run.out;
  const CliResult r = cli("apply " + sim + "/two.yaml --from " + sim + "/../out --out " + sim +
                          "/../applied");
  ASSERT_EQ(r.rc, 0) << r.out;
  std::map<std::string, int> per_file;
  const std::regex line(" -> [^ ]+ \\(([a-z_]+)\\): [0-9]+ of [0-9]+ ensembles");
  for (std::sregex_iterator it(r.out.begin(), r.out.end(), line), end; it != end; ++it)
    ++per_file[(*it)[1]];
  ASSERT_FALSE(per_file.empty()) << r.out;
  int total = 0;
  for (const auto& [model, n] : per_file) {
    total += n;
    EXPECT_TRUE(std::regex_search(r.out, std::regex("[(,] " + std::string("?") + model + " " +
                                                    std::to_string(n) + "( files?)?[,)]")))
        << model << " " << n << "\n"
        << r.out;
  }
  EXPECT_EQ(total, 8);
  EXPECT_GE(per_file.size(), 2u) << r.out;
  EXPECT_EQ(per_file["constant"], 2) << r.out;
  EXPECT_HAS(r.out, "applied the run's recommended model per segment (");
  EXPECT_HAS(r.out, ") to 8 PD0 files:");
}

TEST(HostileCli, ApplyUnknownModelIsRefusedNamingTheValidOnes) {
  const CliResult r = cli("apply " + cruise() + "/cruise.yaml --from " + cruise() +
                          "/out --out " + cruise() + "/../applied --model hardiron");
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_HAS(r.out, "unknown --model 'hardiron'");
  for (const char* m : {"recommended", "heading_independent", "heading_dependent_grid",
                        "heading_dependent_joint", "hard_iron", "constant", "deviation_card",
                        "five_term"})
    EXPECT_HAS(r.out, m);
  EXPECT_FALSE(std::ifstream(cruise() + "/../applied/cruise.yaml").good());
}

// A file-size limit (as a full disk) reached while the netCDF outputs are
// written: an error naming the file and exit code 1, never a crash.  Before,
// netCDF-C++ closed a file in its destructor, printed the failed close's
// "NetCDF: HDF error / file: ncFile.cpp" and left HDF5 holding the file,
// which crashed the process at exit (SIGSEGV): corrected.nc at 40-60 kB
// here, stations.nc at 100-140 kB once the report wrote it first.
TEST(HostileCli, AFullDiskAtTheNetcdfOutputsIsAnErrorNotACrash) {
  const std::string dir = compasscal_test::tempFolder("hcli_fsize");
  compasscal_test::writeSmallSimulatedConfig(dir + "/c.yaml", "fsize", 1);
  for (int kb : {40, 60, 100, 140, 200}) {
    const std::string out = dir + "/out" + std::to_string(kb), log = out + ".log";
    const std::string cmd = "sh -c \"trap '' XFSZ; ulimit -f " + std::to_string(kb) + "; " +
                            COMPASSCAL_BINARY + " run " + dir + "/c.yaml --out " + out +
                            " --quiet\" >" + log + " 2>&1";
    const int status = std::system(cmd.c_str());
    const std::string text = slurp(log);
    ASSERT_TRUE(WIFEXITED(status)) << kb << " kB: " << text;
    EXPECT_EQ(WEXITSTATUS(status), 1) << kb << " kB: " << text;  // 139 when it crashed
    EXPECT_EQ(text.find("ncFile.cpp"), std::string::npos) << kb << " kB: " << text;
    EXPECT_TRUE(std::regex_search(text, std::regex("compasscal: error: " + out +
                                                   "[^ ]*: (write failed|the figure was not "
                                                   "written whole)")))
        << kb << " kB: " << text;
  }
}

// --jobs -1 printed a 300-digit upper bound: the range is 0 to 1024.
TEST(HostileCli, JobsOutOfRangeGivesTheRange) {
  for (const char* v : {"-1", "1025"}) {
    const CliResult r = cli(std::string("run nothing.yaml --jobs ") + v);
    EXPECT_EQ(r.rc, 2) << r.out;
    EXPECT_NE(r.out.find(std::string("--jobs: Value ") + v + " not in range 0 to 1024"),
              std::string::npos) << r.out;
    EXPECT_LT(r.out.size(), 200u) << r.out;
  }
}

// A re-run into the same folder writes every output anew: headings.csv was
// not among the run's outputs (kOutputNames) and the first run's was kept
// as if it were the user's file, under the new stations.csv.
TEST(HostileCli, ARerunReplacesTheHeadingHistogram) {
  using namespace compasscal;
  const std::string a = simulatedRaw("rerun_a", 3, 5, "{forward: [2000, 2000], starboard: [0, 0]}");
  const std::string b = simulatedRaw("rerun_b", 5, 6, "{forward: [2000, 2000], starboard: [0, 0]}");
  const std::string out = a + "/../rerun_out";
  ASSERT_EQ(cli("run " + a + "/cruise.yaml --quiet --out " + out).rc, 0);
  ASSERT_EQ(cli("run " + b + "/cruise.yaml --quiet --out " + out).rc, 0);
  const CsvTable h = readCsvTable(out + "/headings.csv");
  std::set<double> stations;
  for (std::size_t i = 0; i < h.rows.size(); ++i) stations.insert(h.number(i, "station"));
  EXPECT_EQ(stations.size(), 5u);
  EXPECT_EQ(readCsvTable(out + "/stations.csv").rows.size(), 5u);
}

// Two runs into one --out at once left a mix of both cruises' files.  A
// folder locked by a run (here, this test holding the lock) refuses a
// second run, a batch, an apply and a report into it at once, exit 2, naming the
// folder, nothing written; the lock file lies beside the folder (a lock
// inside went away with the folder for the moment of the swap, 2026-12-25),
// a run's lock holds through its folder's swap, and a lock makes no folder.
TEST(HostileCli, ARunIntoALockedFolderIsRefusedAtOnce) {
  using namespace compasscal;
  const std::string raw = simulatedRaw("locked", 3, 5, "{forward: [2000, 2000], starboard: [0, 0]}");
  const std::string out = raw + "/../out", cfg = raw + "/cruise.yaml";
  {
    const FolderLock held(out);
    for (const std::string& args :
         {"run " + cfg + " --quiet --out " + out, "run " + cfg + " " + cfg + " --quiet --out " + out,
          "apply " + cfg + " --from " + raw + " --out " + out, "report " + out}) {
      const CliResult r = cli(args);
      EXPECT_EQ(r.rc, 2) << args << "\n" << r.out;
      EXPECT_HAS(r.out, out + ": another compasscal run is writing into this folder");
    }
    EXPECT_FALSE(std::filesystem::exists(out));  // nothing written
    EXPECT_TRUE(std::filesystem::exists(raw + "/../.out.compasscal.lock"));
    EXPECT_EQ(std::filesystem::path(folderLockPath(out + "/")).filename(), ".out.compasscal.lock");
  }
  ASSERT_EQ(cli("run " + cfg + " --quiet --out " + out).rc, 0);
  // the lock file of the swapped-in folder is the one a run holds throughout
  CruiseConfig c = readCruiseConfig(cfg);
  const FolderLock mine(out);
  writeRunOutputs(runCruise(c, RunOptions{}), out);
  EXPECT_THROW(FolderLock again(out), FolderBusyError);
  // a lock makes no folder
  const std::string fresh = out + "_fresh";
  { const FolderLock l(fresh); }
  EXPECT_FALSE(std::filesystem::exists(fresh));
}
