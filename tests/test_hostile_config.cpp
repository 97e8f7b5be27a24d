// Hostile and mistaken configs (issue 12): bounds on lengths, counts and
// steps, duplicates, contradictions, patterns that cannot name a station's
// files — each refused with the file and the key named.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <system_error>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/raw_station.h"
#include "compasscal/core/printable_text.h"
#include "compasscal/io/yaml_fields.h"
#include "compasscal/simulate/scenario.h"
#include "fixtures.h"

using namespace compasscal;

namespace {

std::string folder() {
  static std::string d = [] {
    std::string f = compasscal_test::tempFolder("hcfg");
    for (const char* name : {"sadcp.nc", "sta_001.nc", "a.000", "b.000", "c.cnv"})
      std::ofstream(f + "/" + name) << "x";
    return f;
  }();
  return d;
}
const std::string kInputs = "inputs: {ladcp: {files: \"sta_*.nc\"}, sadcp: {file: sadcp.nc}}\n";

std::string errorOf(const std::string& text) {
  try {
    cruiseConfigFromText(text, "test.yaml", folder());
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

#define EXPECT_HAS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

std::string rawInputs(const std::string& ladcp) {
  return "inputs: {ladcp: {format: pd0, " + ladcp + "}, sadcp: {file: sadcp.nc}}\n";
}

}  // namespace

// Issue 12: depth_cell_m 1e-6 ran until killed (5 GB); 1e6 and 1e300 gave
// misfits of 3271 and 3e62 cm/s with exit 0.
TEST(HostileConfig, DepthCellOutsideHalfAMetreToHundredMetres) {
  for (const char* v : {"1e-6", "0.4", "100.5", "1e6", "1e300"})
    EXPECT_HAS(errorOf(kInputs + "reduction: {depth_cell_m: " + v + "}\n"),
               "test.yaml: key 'reduction.depth_cell_m': must be in [0.5, 100] m");
  EXPECT_EQ(errorOf(kInputs + "reduction: {depth_cell_m: 0.5}\n"), "(accepted)");
}

// Issue 12: stations: [4, 2000000000] ran until killed (2.9 GB).
TEST(HostileConfig, PatternOfMoreThanAHundredThousandStations) {
  const std::string pattern = "pattern: {down: \"raw/{station:03d}.000\", ctd: \"ctd/{station:03d}.cnv\", ";
  EXPECT_HAS(errorOf(rawInputs(pattern + "stations: [4, 2000000000]}")),
             "key 'inputs.ladcp.pattern.stations': station numbers are whole numbers from 0 to "
             "999999999, got 2000000000");
  EXPECT_HAS(errorOf(rawInputs(pattern + "stations: [4, 100004]}")),
             "key 'inputs.ladcp.pattern.stations': more than 100000 stations in one pattern");
  EXPECT_HAS(errorOf(rawInputs(pattern + "stations: [1, 1e12]}")), "got 1e+12");
  EXPECT_HAS(errorOf(rawInputs(pattern + "stations: [1, 2.5]}")), "got 2.5");
}

// Issue 12: a segment [1, 2^31 + 5] printed a negative number.
TEST(HostileConfig, SegmentNumbersBeyondInt) {
  const std::string e = errorOf(kInputs + "segments:\n  - {name: a, stations: [1, 2147483653]}\n");
  EXPECT_HAS(e, "key 'segments[0].stations': station numbers are whole numbers from 0 to 999999999, got 2147483653");
  EXPECT_EQ(e.find('-'), std::string::npos) << e;
}

// Issue 12: scan_step_deg 1e-7 overflowed an int and skipped the scan.
TEST(HostileConfig, ScanStepBelowAHundredthOfADegree) {
  EXPECT_HAS(errorOf(kInputs + "model: {constant: {scan_step_deg: 1e-7}}\n"),
             "key 'model.constant.scan_step_deg': must be in [0.01, 45] deg");
}

TEST(HostileConfig, ReferenceBinsBeyondAnyAdcp) {
  EXPECT_HAS(errorOf(kInputs + "reduction: {reference_bins: [2, 100000]}\n"),
             "key 'reduction.reference_bins': expected [first, last] 1-based bins, whole numbers "
             "with 1 <= first <= last <= 255");
  EXPECT_HAS(errorOf(kInputs + "reduction: {reference_bins: [1.5, 3]}\n"), "whole numbers");
}

TEST(HostileConfig, SadcpLayerDeeperThanTheOcean) {
  EXPECT_HAS(errorOf(kInputs + "virtual_casts: {sadcp_layer_m: [0, 1e300]}\n"),
             "key 'virtual_casts.sadcp_layer_m': expected [top, bottom] with 0 <= top < bottom <= 12000 m");
}

TEST(HostileConfig, FitListingACastTwice) {
  EXPECT_HAS(errorOf(kInputs + "virtual_casts: {fit: [mean, mean, mean]}\n"),
             "key 'virtual_casts.fit': 'mean' is listed twice");
}

// Issue 12: duplicate keys were accepted, the first one winning.
TEST(HostileConfig, DuplicateKeysAnywhere) {
  EXPECT_HAS(errorOf(kInputs + "cruise: a\ncruise: b\n"),
             "test.yaml: line 3: key 'cruise' is given twice (first at line 2)");
  EXPECT_HAS(errorOf(kInputs + "reduction:\n  depth_cell_m: 5\n  depth_cell_m: 8\n"),
             "test.yaml: line 4: key 'reduction.depth_cell_m' is given twice (first at line 3)");
}

// Issue 12: with both, the declination silently won.
TEST(HostileConfig, MagneticModelTogetherWithDeclination) {
  EXPECT_HAS(errorOf(kInputs + "magnetic: {model: igrf13, declination_deg: -12}\n"),
             "key 'magnetic.declination_deg': give either magnetic.model (and model_path) or "
             "magnetic.declination_deg, not both");
  EXPECT_EQ(errorOf(kInputs + "magnetic: {declination_deg: -12}\n"), "(accepted)");
}

// Issue 12: a pattern without a placeholder, or one resolving to the same
// file for every station, was accepted.
TEST(HostileConfig, PatternThatNamesTheSameFileForEveryStation) {
  EXPECT_HAS(errorOf(rawInputs("pattern: {down: a.000, ctd: \"{station}.cnv\", stations: [1, 3]}")),
             "key 'inputs.ladcp.pattern.down': 'a.000' has no {station}, {station:02d} or "
             "{station:03d}: every station would read the same file");
  EXPECT_HAS(errorOf(rawInputs("pattern: {down: \"{station}m.000\", ctd: c.cnv, stations: [1, 3]}")),
             "key 'inputs.ladcp.pattern.ctd': 'c.cnv' has no {station}");
  // one station: a fixed name is what it is
  EXPECT_EQ(errorOf(rawInputs("pattern: {down: a.000, ctd: c.cnv, stations: [4, 4]}")), "(accepted)");
}

// Issue 12: the same file for both heads was not noticed.
TEST(HostileConfig, SameFileForBothHeads) {
  EXPECT_HAS(errorOf(rawInputs("head: both, stations: [{station: 4, down: a.000, up: a.000, ctd: c.cnv}]")),
             "key 'inputs.ladcp.stations[0].up': the same file as down");
  EXPECT_HAS(errorOf(rawInputs("head: both, pattern: {down: \"{station}.000\", up: \"{station}.000\", "
                               "ctd: \"{station}.cnv\", stations: [1, 3]}")),
             "key 'inputs.ladcp.pattern.up': the same file pattern as down");
  EXPECT_HAS(errorOf(rawInputs("stations: [{station: 4, down: a.000, ctd: c.cnv}, "
                               "{station: 4, down: b.000, ctd: c.cnv}]")),
             "key 'inputs.ladcp.stations[1].station': station 4 is listed twice");
}

// Issue 12: a LADCP glob matching the SADCP file crashed the run.
TEST(HostileConfig, LadcpGlobMatchingTheSadcpFile) {
  EXPECT_HAS(errorOf("inputs: {ladcp: {files: \"*.nc\"}, sadcp: {file: sadcp.nc}}\n"),
             "key 'inputs.ladcp.files': '*.nc' matches the SADCP file " + folder() +
                 "/sadcp.nc: narrow the pattern to the LADCP casts");
}

TEST(HostileConfig, LagSearchAndIterationsBounded) {
  EXPECT_HAS(errorOf(rawInputs("stations: [{station: 4, down: a.000, ctd: c.cnv}]}, ctd: {max_lag_s: 1e9")),
             "key 'inputs.ctd.max_lag_s': must be in (0, 3600] s");
  // a given lag of 1e308 s skipped every station as "the CTD record does
  // not overlap the LADCP cast" (until 2026-12-25)
  EXPECT_HAS(errorOf(rawInputs("stations: [{station: 4, down: a.000, ctd: c.cnv}]}, ctd: {lag_s: 1e308")),
             "key 'inputs.ctd.lag_s': must be auto or within +-86400 s");
  EXPECT_HAS(errorOf(kInputs + "model: {joint: {max_iterations: 1000000000}}\n"),
             "key 'model.joint.max_iterations': must be in 1..100000");
}

// Issue 12: heads swapped (the up-looker's file given as down) went
// unnoticed although the PD0 header says which way each head looks.
TEST(HostileRawStation, HeadsSwappedAreRefusedFromThePd0Header) {
  REQUIRE_SHARED();
  const std::string d = compasscal_test::sharedData() + "/ladcp/";
  RawStationSpec spec;
  spec.station = 4;
  spec.down = d + "WS1501_004_01s.000";  // the up-looker
  spec.up = d + "WS1501_004_01m.000";
  spec.ctd = d + "WS1501_time_004.cnv";
  RawStationOptions opt;
  opt.head = LadcpHead::kBoth;
  try {
    loadRawStation(spec, opt);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_HAS(e.what(), "station 4: " + spec.down +
                             " is given as the down head but its PD0 header says it looks up");
    EXPECT_HAS(e.what(), "heads swapped?");
  }
  spec.down = spec.up;  // one file for both heads, by another path
  spec.up = d + "../ladcp/WS1501_004_01m.000";
  try {
    loadRawStation(spec, opt);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_HAS(e.what(), "is given as the up head but its PD0 header says it looks down");
  }
}

// An ensemble set aside as shallower than min_package_depth_m was counted
// again as "outside the CTD record" (the simulated raw kn9710: one on 2 of
// its 18 stations).  Each ensemble is now said in one warning: the real
// WS1501 cast with the shallow limit at 100 m, against the depths the CTD
// gives with no limit.
TEST(HostileRawStation, ShallowEnsemblesAreNotCountedOutsideTheCtdRecord) {
  REQUIRE_SHARED();
  const std::string d = compasscal_test::sharedData() + "/ladcp/";
  const RawStationSpec spec{4, d + "WS1501_004_01m.000", "", d + "WS1501_time_004.cnv"};
  RawStationOptions opt;
  opt.min_package_depth_m = 0;
  const RawStation all = loadRawStation(spec, opt);
  std::size_t with_depth = 0, shallow = 0;
  for (double z : all.cast.depth) {
    with_depth += std::isfinite(z);
    shallow += std::isfinite(z) && z < 100;
  }
  ASSERT_GT(shallow, 0u);
  opt.min_package_depth_m = 100;
  const RawStation cut = loadRawStation(spec, opt);
  auto count = [&](const std::string& what) {
    for (const std::string& w : cut.warnings) {
      const std::size_t at = w.find(what);
      if (at == std::string::npos) continue;
      const std::size_t colon = w.rfind(": ", at);
      return std::stoul(w.substr(colon + 2));
    }
    return 0ul;
  };
  EXPECT_EQ(count(" ensembles shallower than 100 m excluded"), shallow);
  EXPECT_EQ(count(" ensembles outside the CTD record"), all.cast.ensembles() - with_depth);
}

// A station whose PD0 and CNV are both missing names both (it named only
// the CNV, read first), and a present file is not listed.
TEST(HostileRawStation, EveryMissingFileIsNamed) {
  REQUIRE_SHARED();
  const std::string dir = compasscal_test::tempFolder("missing_files");
  RawStationSpec spec{7, dir + "/007_dn.000",
                      compasscal_test::sharedData() + "/ladcp/WS1501_004_01s.000", dir + "/007.cnv"};
  RawStationOptions opt;
  opt.head = LadcpHead::kBoth;
  std::string error;
  try {
    loadRawStation(spec, opt);
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  EXPECT_HAS(error, "station 7: missing file(s): " + spec.down + ", " + spec.ctd);
  EXPECT_EQ(error.find("WS1501"), std::string::npos) << error;
}

// A PD0 path that is a symbolic link loop is said as a path that cannot be
// resolved, with the system's reason, not as a missing file (as it was); a
// link to nothing is said as missing, as such.
TEST(HostileRawStation, SymlinkLoopIsNotCalledMissing) {
  REQUIRE_SHARED();
  const std::string dir = compasscal_test::tempFolder("symlink_loop");
  const std::string loop = dir + "/007_dn.000", dangling = dir + "/007.cnv";
  ASSERT_EQ(::symlink(loop.c_str(), loop.c_str()), 0);
  ASSERT_EQ(::symlink((dir + "/nothing").c_str(), dangling.c_str()), 0);
  RawStationSpec spec{7, loop, "", dangling};
  std::string error;
  try {
    loadRawStation(spec, RawStationOptions());
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  EXPECT_HAS(error, "station 7: cannot resolve the path of " + loop + " (" +
                        std::make_error_code(std::errc::too_many_symbolic_link_levels).message() +
                        "); missing file(s): " + dangling + " (a symbolic link to nothing)");
}

// A config's paths and keys are the user's text, any bytes: the message
// keeps valid UTF-8 (a path "Fahrt_\u00fc" as it is) and shows an invalid
// byte as U+FFFD and a control character (a terminal escape) as \xNN.
// Before, the fuzzer's path of 0xff bytes reached the message raw.
TEST(HostileConfig, MessagesAreValidUtf8WithoutControlCharacters) {
  const std::string e = errorOf(std::string("inputs: {ladcp: {files: \"Fahrt_\xc3\xbc_\xff\x1b[31m/*.nc\"}, "
                                            "sadcp: {file: sadcp.nc}}\n"));
  EXPECT_HAS(e, "Fahrt_\xc3\xbc_\xef\xbf\xbd\\x1b[31m");
  for (unsigned char c : e) EXPECT_TRUE(c >= 0x20 && c != 0x7f) << e;
  EXPECT_EQ(validUtf8(e), e);
}

// A simulated cruise's scenario is config too: every length, count and
// step that sizes the simulator's arrays or loops is bounded, each refused
// naming its key. Before, 10^8 stations and 100000 bins ran until killed
// (1.9 GB after 20 s), a 3e9 m cast ended in "std::bad_alloc", and 1e-9 m
// bins were simulated.
TEST(HostileScenario, LengthsCountsAndStepsAreBounded) {
  auto scenarioError = [](const std::string& compass, const std::string& cast,
                          const std::string& more = "") {
    const std::string text =
        "scenario: hostile\nstart_time: 2001-05-01T00:00:00Z\n"
        "magnetic: {horizontal_field_nT: 18000, declination_deg: -12.5}\n"
        "compasses:\n  - {name: C1, stations: " + compass +
        ", spurious_field_nT: {forward: [1000, 1000], starboard: [0, 0]}}\n"
        "cast: {" + cast + "}\n" + more;
    try {
      scenarioFromYaml(YAML::Load(text), "s.yaml", ".");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(scenarioError("4", "depth_m: [600, 1200]"), "(accepted)");
  EXPECT_HAS(scenarioError("100000000", "depth_m: [600, 1200]"),
             "key 'compasses[0].stations': must be a whole number from 1 to 10000");
  EXPECT_HAS(scenarioError("4", "depth_m: [500, 3e9]"), "key 'cast.depth_m': expected [min, max] with 50 <= min <= max <= 11000 m");
  EXPECT_HAS(scenarioError("4", "depth_m: [600, 1200], bins: 100000"), "key 'cast.bins': must be from 4 to 255");
  EXPECT_HAS(scenarioError("4", "depth_m: [600, 1200], bin_m: 1e-9"), "key 'cast.bin_m': must lie within [0.1, 64] m");
  EXPECT_HAS(scenarioError("4", "depth_m: [600, 1200], ensemble_s: 1e-9"), "key 'cast.ensemble_s': must lie within [0.1, 60] s");
  EXPECT_HAS(scenarioError("4", "depth_m: [6000, 11000], winch_rate_m_s: 0.05, ensemble_s: 0.5"),
             "key 'cast.depth_m': the deepest cast, down and up at winch_rate_m_s with one ensemble "
             "every ensemble_s, has 880000 ensembles; at most 200000");
  EXPECT_HAS(scenarioError("4", "depth_m: [600, 1200]", "station_interval_h: 1e-9\n"),
             "key 'station_interval_h': must lie within [0.01, 1000] h");
  EXPECT_HAS(scenarioError("4", "depth_m: [600, 1200]", "sadcp: {cell_m: 1e-6}\n"),
             "key 'sadcp.cell_m': must lie within [0.5, 100] m");
  // beyond int's range: refused before it is cast (UBSan's float-cast
  // overflow, found by fuzz_config on 2026-12-24)
  EXPECT_HAS(scenarioError("4", "depth_m: [600, 1200]",
                           "drift: {group_stations: [4, 104444444444444444444444444]}\n"),
             "key 'drift.group_stations': expected [min, max] with 1 <= min <= max <= 10000");
}


// virtual_casts.correlation: a name of the enum, or refused with the choices;
// a value set in code outside the enum is refused by the library itself.
TEST(HostileConfig, CastCorrelationIsEstimateOrNone) {
  EXPECT_HAS(errorOf(kInputs + "virtual_casts: {correlation: whiten}\n"),
             "key 'virtual_casts.correlation': expected estimate or none, got 'whiten'");
  const CruiseConfig c =
      cruiseConfigFromText(kInputs + "virtual_casts: {correlation: estimate}\n", "test.yaml", folder());
  EXPECT_EQ(c.cast_correlation, CastCorrelationMode::kEstimate);
  CruiseConfig d = c;
  d.cast_correlation = static_cast<CastCorrelationMode>(7);
  std::string why;
  EXPECT_FALSE(d.IsValid(&why));
  EXPECT_HAS(why, "cast_correlation must be estimate or none");
}

/// A reduction option of enum type E under `section.key`: a name it lacks
/// is refused by the parser with the choices, the default holds without
/// the key, a name given is taken, and a value outside E is refused by
/// ReductionSettings::IsValid ("<key> must be <choices>").
template <typename E>
void expectReductionEnumOption(const std::string& section, const std::string& key,
                               E ReductionSettings::*field, E fallback, const std::string& name,
                               E value) {
  EXPECT_HAS(errorOf(kInputs + section + ": {" + key + ": bogus}\n"),
             "key '" + section + "." + key + "': expected " + enumChoices<E>() + ", got 'bogus'");
  const CruiseConfig d = cruiseConfigFromText(kInputs, "test.yaml", folder());
  EXPECT_EQ(d.reduction.*field, fallback);
  const CruiseConfig c = cruiseConfigFromText(kInputs + section + ": {" + key + ": " + name + "}\n",
                                              "test.yaml", folder());
  EXPECT_EQ(c.reduction.*field, value);
  ReductionSettings s = c.reduction;
  s.*field = static_cast<E>(9);
  std::string why;
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_HAS(why, key + " must be " + enumChoices<E>());
}

// virtual_casts.barotropic: window (the default) or cast.
TEST(HostileConfig, BarotropicReferenceIsWindowOrCast) {
  EXPECT_EQ(enumChoices<BarotropicReference>(), "window or cast");
  expectReductionEnumOption("virtual_casts", "barotropic", &ReductionSettings::barotropic,
                            BarotropicReference::kWindow, "cast", BarotropicReference::kCast);
}

// reduction.oscillation_harmonics: first, second or auto (the default).
TEST(HostileConfig, OscillationHarmonicsIsFirstSecondOrAuto) {
  EXPECT_EQ(enumChoices<OscillationHarmonics>(), "first, second or auto");
  expectReductionEnumOption("reduction", "oscillation_harmonics",
                            &ReductionSettings::oscillation_harmonics, OscillationHarmonics::kAuto,
                            "second", OscillationHarmonics::kSecond);
}

// head: both without up files was caught per station only (every station
// skipped, exit 4): a config error naming the pattern or the station
// entries.  head: down with up files is a cruise note (they give the
// compass comparison only); head: both with both files says nothing.
TEST(HostileConfig, HeadBothWithoutUpFilesNamesTheEntries) {
  EXPECT_HAS(errorOf(rawInputs("head: both, pattern: {down: \"{station}m.000\", "
                               "ctd: \"{station}.cnv\", stations: [1, 3]}")),
             "key 'inputs.ladcp.pattern.up': inputs.ladcp.head is both: give the up-looking "
             "head's file pattern");
  EXPECT_HAS(errorOf(rawInputs("head: both, stations: [{station: 4, down: a.000, ctd: c.cnv}, "
                               "{station: 5, down: a.000, up: b.000, ctd: c.cnv}, "
                               "{station: 6, down: b.000, ctd: c.cnv}]")),
             "key 'inputs.ladcp.stations': inputs.ladcp.head is both but these entries lack a "
             "file for it: stations[0] (station 4: no up), stations[2] (station 6: no up)");
  const CruiseConfig down = cruiseConfigFromText(
      rawInputs("head: down, stations: [{station: 4, down: a.000, up: b.000, ctd: c.cnv}]"),
      "test.yaml", folder());
  ASSERT_EQ(down.notes.size(), 1u);
  EXPECT_HAS(down.notes[0], "inputs.ladcp.head is down: the up files given (1 stations) serve the "
                            "compass comparison and the heads' statistics only, not the shear");
  const CruiseConfig both = cruiseConfigFromText(
      rawInputs("head: both, stations: [{station: 4, down: a.000, up: b.000, ctd: c.cnv}]"),
      "test.yaml", folder());
  EXPECT_TRUE(both.notes.empty());
}

// down_minutes: ~ took the default silently: a key given a YAML null is
// refused, naming it, whatever its type; an empty section stays allowed.
TEST(HostileConfig, KeyWithANullValueIsRefusedNamingIt) {
  for (const char* v : {"~", "null", ""})
    EXPECT_HAS(errorOf(kInputs + "virtual_casts: {down_minutes: " + v + "}\n"),
               "test.yaml: key 'virtual_casts.down_minutes': has no value (a YAML null");
  EXPECT_HAS(errorOf(kInputs + "model: {joint: {enabled: ~}}\n"), "key 'model.joint.enabled': has no value");
  EXPECT_HAS(errorOf(rawInputs("head: ~, stations: [{station: 4, down: a.000, ctd: c.cnv}]")),
             "key 'inputs.ladcp.head': has no value");
  EXPECT_EQ(errorOf(kInputs + "virtual_casts:\nreduction: {}\n"), "(accepted)");
}
