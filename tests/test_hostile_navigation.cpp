// Navigation no ship has (hunt 2): fixes at 0 N 0 E, NaN or fill values,
// out of range, one time at two positions, a glitch implying a speed no
// ship makes are left out of every navigation source and said; a CTD
// header position far from the navigation's is said; a station without
// SADCP says whether the SADCP missed it in time or in distance, and a run
// whose SADCP no station uses says so (docs/design.md §13).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <utility>
#include <string>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/app/raw_station.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/app/station_warnings.h"
#include "compasscal/core/conventions.h"
#include "compasscal/core/geodesy.h"
#include "compasscal/core/navigation.h"
#include "compasscal/core/sadcp_profiles.h"
#include "compasscal/simulate/simulator.h"
#include "fixtures.h"

using namespace compasscal;

namespace {

#define EXPECT_HAS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

/// A ship steaming north at 300 m a minute (5 m/s): fix k at t0 + 60 k.
constexpr double kT0 = 1421129274.0;  // 2015-01-13T06:07:54Z
double trackLat(int k) { return 30.0 + k * 300.0 / 111000.0; }

Navigation steamingTrack(int n) {
  Navigation nav;
  nav.source = "track.csv";
  for (int k = 0; k < n; ++k)
    nav.fixes.push_back({kT0 + 60.0 * k, trackLat(k), -40.0, static_cast<std::size_t>(k)});
  return nav;
}

/// The GPS CSV of a navigation, with `edit` applied to each fix first.
std::string writeGps(const std::string& path, const Navigation& nav,
                     const std::function<void(NavFix*)>& edit = nullptr) {
  std::ofstream gps(path);
  gps << "time,lat,lon\n";
  gps.precision(12);
  for (NavFix f : nav.fixes) {
    if (edit) edit(&f);
    gps << f.time << ',' << f.lat << ',' << f.lon << '\n';
  }
  return path;
}

/// A small simulated cruise in our netCDF layout, navigation from a GPS
/// file written from the simulated ship's (edited).
struct SmallCruise {
  Scenario scenario;
  SimulatedCruise sim;
  std::string dir;
};
SmallCruise smallCruise(const std::string& tag, int stations, unsigned seed) {
  SmallCruise c{compasscal_test::smallScenario(stations, 3000, -2000, seed), {}, ""};
  c.sim = simulateCruise(c.scenario);
  c.dir = compasscal_test::tempFolder(tag);
  return c;
}
CruiseConfig withGps(const std::string& dir, const std::string& gps) {
  CruiseConfig c = readCruiseConfig(dir + "/cruise.yaml");
  compasscal_test::withoutModelChoice(&c);
  c.navigation = NavigationSource::kCsv;
  c.navigation_file = gps;
  return c;
}
CruiseResult runQuiet(const CruiseConfig& c) {
  RunOptions opt;
  opt.profiles = false;
  return runCruise(c, opt);
}
std::string runWarnings(const CruiseResult& R) {
  std::string all;
  for (const std::string& w : R.warnings) all += w + "\n";
  return all;
}

}  // namespace

// Each kind of bad fix, built into a track at a known place: the screen
// leaves out exactly those, counts them by reason and names the first; the
// track between them interpolates as the undamaged one.
TEST(NavigationScreen, LeavesOutWhatNoShipHasAndSaysWhy) {
  Navigation nav = steamingTrack(200);
  nav.row_name = "line";
  nav.fixes[10].lat = nav.fixes[10].lon = 0.0;      // what Seasave writes without GPS
  nav.fixes[20].lat = NAN;                          // no position
  nav.fixes[30].lat = 95.0;                         // not a latitude
  nav.fixes[50].lat += 1.0;                         // one glitched fix: 1852 m/s
  nav.fixes[60].lon = nav.fixes[61].lon = -41.0;    // two glitched fixes, 85 km off
  NavFix twin = nav.fixes[70];
  twin.lat += 0.05;                                 // one time, 5.6 km apart
  nav.fixes.push_back(twin);
  screenNavigation(&nav);
  const NavScreen& s = nav.screened;
  EXPECT_EQ(s.total, 201u);
  EXPECT_EQ(s.zero, 1);
  EXPECT_EQ(s.missing, 1);
  EXPECT_EQ(s.out_of_range, 1);
  EXPECT_EQ(s.too_fast, 3);
  EXPECT_EQ(s.duplicate_time, 2);  // which of the two is right is unknown: both out
  ASSERT_EQ(nav.fixes.size(), 201u - 8u);
  for (const NavFix& f : nav.fixes) {
    const int k = static_cast<int>(f.row);
    EXPECT_TRUE(k != 10 && k != 20 && k != 30 && k != 50 && k != 60 && k != 61 && k != 70) << k;
    EXPECT_DOUBLE_EQ(f.lat, trackLat(k));
    EXPECT_DOUBLE_EQ(f.lon, -40.0);
  }
  double lat, lon;
  ASSERT_TRUE(nav.positionAt(kT0 + 60.0 * 50, 900, &lat, &lon));  // across the glitch
  EXPECT_NEAR(lat, trackLat(50), 1e-9);
  EXPECT_NEAR(lon, -40.0, 1e-12);
  const std::string text = navigationScreenText(nav);
  EXPECT_HAS(text, "track.csv: 8 of 201 navigation fixes left out (1 without a position, 1 at 0 N "
                   "0 E, 1 out of range, 2 of a duplicate time at another position, 3 implying a "
                   "ship speed above 10 m/s; first: " + isoTime(kT0 + 600) +
                   " (line 10: lat 0, lon 0) at exactly 0 N 0 E");
  EXPECT_EQ(warningKind(text), "navigation_fixes_left_out");
}

// A clean track is untouched, and so is a jump across a gap the
// navigation does not bridge (no profiles in transit), or one between two
// tracks longer than a glitch (the simulator's ship jumps from station to
// station); a jump to 5 fixes (4 min) and back is a glitch, left out.  The
// simulated cruise's own navigation keeps every fix.
TEST(NavigationScreen, CleanTracksAndUnbridgedGapsAreKept) {
  Navigation nav = steamingTrack(100);
  screenNavigation(&nav);
  EXPECT_EQ(nav.screened.dropped(), 0);
  EXPECT_EQ(navigationScreenText(nav), "");
  Navigation gap = steamingTrack(100);
  for (std::size_t k = 60; k < gap.fixes.size(); ++k) {
    gap.fixes[k].time += 3600;   // an hour without fixes,
    gap.fixes[k].lat += 0.5;     // 55 km on: 15 m/s
  }
  Navigation bridged = gap;
  screenNavigation(&gap, 900);
  EXPECT_EQ(gap.screened.dropped(), 0);
  screenNavigation(&bridged, 7200);  // 40 min after the jump: a track, not a glitch
  EXPECT_EQ(bridged.screened.dropped(), 0);
  Navigation glitch = steamingTrack(100);
  for (std::size_t k = 40; k < 45; ++k) glitch.fixes[k].lat += 0.5;
  screenNavigation(&glitch);
  EXPECT_EQ(glitch.screened.too_fast, 5);
  EXPECT_EQ(glitch.fixes.size(), 95u);
  EXPECT_HAS(navigationScreenText(glitch),
             "first: " + isoTime(kT0 + 60 * 40) + " (row 40: lat " + numberText(trackLat(40) + 0.5) +
                 ", lon -40) implying ");
  EXPECT_HAS(navigationScreenText(glitch), " m/s to the fix at " + isoTime(kT0 + 60 * 39));
  const SimulatedCruise sim = simulateCruise(compasscal_test::smallScenario(6, 3000, -2000, 5));
  EXPECT_EQ(sim.navigation.screened.dropped(), 0);
  EXPECT_EQ(sim.navigation.fixes.size(), sim.sadcp.profiles());
}

// A CTD whose GPS is acquired after 120 scans: those read 0 N 0 E (the
// case cnv_latlon_zero put the station at 0 N 0 E).
TEST(NavigationScreen, CtdScansBeforeTheGpsAreLeftOut) {
  CtdCast ctd;
  ctd.source = "cast.cnv";
  for (int i = 0; i < 600; ++i) {
    ctd.time.push_back(kT0 + i);
    ctd.scan_lat.push_back(i < 120 ? 0.0 : 26.99);
    ctd.scan_lon.push_back(i < 120 ? 0.0 : -79.61);
  }
  ctd.pressure_dbar.assign(600, 10.0);
  const Navigation nav = navigationFromCtd(ctd);
  ASSERT_EQ(nav.fixes.size(), 480u);
  EXPECT_EQ(nav.screened.zero, 120);
  double lat, lon;
  ASSERT_TRUE(nav.positionAt(kT0, 900, &lat, &lon));
  EXPECT_DOUBLE_EQ(lat, 26.99);
  EXPECT_DOUBLE_EQ(lon, -79.61);
  EXPECT_HAS(navigationScreenText(nav), "cast.cnv: 120 of 600 navigation fixes left out (120 at 0 N "
                                        "0 E; first: " + isoTime(kT0) + " (scan 0: lat 0, lon 0)");
}

// SADCP positions at CODAS's fill, NaN, or 0 N 0 E are no navigation:
// left out and counted (the case nav_fill skipped its station as "non-finite
// misfit or sigma", nav_zero gave a misfit of thousands of cm/s).
TEST(NavigationScreen, SadcpPositionsWithoutAFixAreCounted) {
  SadcpProfiles p;
  p.source = "adcp.mat";
  for (int k = 0; k < 10; ++k) {
    p.time.push_back(kT0 + 300.0 * k);
    p.lat.push_back(trackLat(5 * k));
    p.lon.push_back(-40.0);
  }
  p.lat[3] = p.lon[3] = NAN;  // the .mat reader's fill (tested in SadcpMat)
  p.lat[8] = p.lon[8] = 0.0;
  const Navigation nav = navigationFromSadcp(p);
  EXPECT_EQ(nav.fixes.size(), 8u);
  EXPECT_EQ(nav.screened.missing, 1);
  EXPECT_EQ(nav.screened.zero, 1);
  EXPECT_HAS(navigationScreenText(nav),
             "adcp.mat: 2 of 10 navigation fixes left out (1 without a position, 1 at 0 N 0 E; "
             "first: " + isoTime(kT0 + 900) + " (profile 3: lat nan, lon nan) without a position");
}

// The GPS CSV of a simulated cruise with a fix 1 deg off next to each cast
// start and a 0 N 0 E row: the stations are placed as with the clean file
// (the simulated ship's position, independent of the screen), and the run
// says what it left out.  A file all of whose fixes are duplicates at other
// positions leaves every station without a position, the reason naming
// the screen.
TEST(HostileNavigation, GpsGlitchesAreLeftOutAndTheRunSaysSo) {
  SmallCruise c = smallCruise("nav_glitch", 4, 17);
  writeSimulatedCruise(c.sim, c.scenario, c.dir);
  const Navigation& truth = c.sim.navigation;
  std::vector<double> starts;
  for (const TruthRow& t : c.sim.truth) starts.push_back(t.time);
  int glitched = 0;
  const std::string gps = writeGps(c.dir + "/gps.csv", truth, [&](NavFix* f) {
    for (double t0 : starts)
      if (std::fabs(f->time - t0) < 150) {  // the fix nearest the cast start (every 300 s)
        f->lat += 1.0;
        ++glitched;
      }
    if (f->row == 1) f->lat = f->lon = 0.0;
  });
  ASSERT_EQ(glitched, 4);
  const CruiseResult R = runQuiet(withGps(c.dir, gps));
  ASSERT_EQ(R.stations.size(), 4u);
  for (const StationResult& st : R.stations) {
    ASSERT_FALSE(st.skipped) << st.number << ": " << st.skip_reason;
    double lat, lon;
    ASSERT_TRUE(truth.positionAt(st.reduction.t_start, 900, &lat, &lon));
    // 0.5-1 deg off without the screen; with it, the fixes either side of
    // the one left out bridge it (the ship moves a few m there)
    EXPECT_NEAR(st.reduction.lat, lat, 2e-4) << st.number;
    EXPECT_NEAR(st.reduction.lon, lon, 2e-4) << st.number;
  }
  EXPECT_HAS(runWarnings(R), "gps.csv: 5 of " + std::to_string(truth.fixes.size()) +
                                 " navigation fixes left out (1 at 0 N 0 E, 4 implying a ship "
                                 "speed above 10 m/s; first: " + isoTime(truth.fixes[1].time) +
                                 " (line 3: lat 0, lon 0)");
  // every time twice, at positions 5.6 km apart
  Navigation doubled = truth;
  for (NavFix f : truth.fixes) {
    f.lat += 0.05;
    doubled.fixes.push_back(f);
  }
  const CruiseResult D = runQuiet(withGps(c.dir, writeGps(c.dir + "/dup.csv", doubled)));
  for (const StationResult& st : D.stations) {
    ASSERT_TRUE(st.skipped) << st.number;
    EXPECT_HAS(st.skip_reason, "no navigation fixes in " + c.dir + "/dup.csv");
    EXPECT_HAS(st.skip_reason, std::to_string(doubled.fixes.size()) + " of " +
                                   std::to_string(doubled.fixes.size()) +
                                   " navigation fixes left out (" +
                                   std::to_string(doubled.fixes.size()) +
                                   " of a duplicate time at another position");
  }
}

// An SADCP a year after the casts (another cruise, a wrong year): each
// station's reason says time, naming the nearest profile, not distance,
// and the run says the files do not overlap.  The same SADCP in time but
// 1 deg of latitude north (111 km at 50 N): the reason says distance,
// naming it, and the run that no profile lay near a cast.
TEST(HostileNavigation, SadcpMissingInTimeIsToldFromSadcpFarAway) {
  SmallCruise c = smallCruise("nav_sadcp_time", 3, 23);
  const std::string gps = writeGps(c.dir + "/gps.csv", c.sim.navigation);
  SimulatedCruise later = c.sim;
  for (double& t : later.sadcp.time) t += 365 * 86400.0;
  writeSimulatedCruise(later, c.scenario, c.dir);
  const CruiseResult R = runQuiet(withGps(c.dir, gps));
  const int mean = static_cast<int>(CastWindow::kMean);
  for (const StationResult& st : R.stations) {
    ASSERT_FALSE(st.skipped) << st.number << ": " << st.skip_reason;
    const std::string& why = st.reduction.cast_reason[mean];
    EXPECT_HAS(why, "or within 300 s of it (virtual_casts.sadcp_time_slack_s + 300 s): the "
                    "nearest is at " + isoTime(later.sadcp.time.front()));
    EXPECT_HAS(why, "days away (the SADCP covers " + isoTime(later.sadcp.time.front()) + " to " +
                        isoTime(later.sadcp.time.back()) + ")");
    EXPECT_EQ(why.find("km of the station"), std::string::npos) << why;
  }
  EXPECT_HAS(runWarnings(R), "covers " + isoTime(later.sadcp.time.front()) + " to " +
                                 isoTime(later.sadcp.time.back()) + ", the casts ");
  EXPECT_HAS(runWarnings(R), "they do not overlap in time (another cruise, year or clock?)");

  SimulatedCruise north = c.sim;
  for (double& lat : north.sadcp.lat) lat += 1.0;
  writeSimulatedCruise(north, c.scenario, c.dir);
  const CruiseResult F = runQuiet(withGps(c.dir, gps));
  for (const StationResult& st : F.stations) {
    ASSERT_FALSE(st.skipped) << st.number << ": " << st.skip_reason;
    const std::string& why = st.reduction.cast_reason[mean];
    EXPECT_HAS(why, "within 20 km of the station: ");
    const std::size_t at = why.find(" in time, the nearest ");
    ASSERT_NE(at, std::string::npos) << why;
    double km = NAN;
    ASSERT_EQ(std::sscanf(why.c_str() + at + 22, "%lf km away", &km), 1) << why;
    EXPECT_NEAR(km, 111.2, 1.5) << why;  // 1 deg of latitude at 50 N, and the ship's drift
  }
  EXPECT_HAS(runWarnings(F), "but no profile lies within a cast's window and "
                             "virtual_casts.sadcp_max_distance_km");
}

// The raw route: each CTD file's header has the station's NMEA position.
// A GPS file with latitude and longitude swapped (the case gps_csv/swapped
// put the stations in the Indian Ocean, declination -24 deg for -13): every
// station says its header position is thousands of km from the
// navigation's, the distance as between the true and the swapped position;
// the clean GPS file says nothing.
TEST(HostileNavigation, CtdHeaderPositionFarFromTheNavigationIsSaid) {
  SmallCruise c = smallCruise("nav_header", 3, 29);
  writeSimulatedCruiseRaw(c.sim, c.scenario, c.dir);
  const std::string clean = writeGps(c.dir + "/gps.csv", c.sim.navigation);
  const std::string swapped = writeGps(c.dir + "/swapped.csv", c.sim.navigation,
                                       [](NavFix* f) { std::swap(f->lat, f->lon); });
  const CruiseResult R = runQuiet(withGps(c.dir, clean));
  for (const StationResult& st : R.stations) {
    ASSERT_FALSE(st.skipped) << st.number << ": " << st.skip_reason;
    for (const std::string& w : st.warnings) EXPECT_NE(warningKind(w), "ctd_position_apart") << w;
  }
  const CruiseResult S = runQuiet(withGps(c.dir, swapped));
  ASSERT_EQ(S.stations.size(), 3u);
  for (std::size_t i = 0; i < S.stations.size(); ++i) {
    const StationResult& st = S.stations[i];
    const TruthRow& t = c.sim.truth[i];
    std::string said;
    for (const std::string& w : st.warnings)
      if (warningKind(w) == "ctd_position_apart") said = w;
    ASSERT_FALSE(said.empty()) << st.number;
    EXPECT_HAS(said, "header position ");
    EXPECT_HAS(said, "from the navigation's");
    EXPECT_HAS(said, "swapped.csv) at the cast start");
    EXPECT_HAS(said, "lat/lon swapped");
    double km = NAN;
    ASSERT_EQ(std::sscanf(said.substr(said.find(" is ", said.find("header position")) + 4).c_str(), "%lf km", &km), 1) << said;
    const double expected = std::abs(geodesicDisplacement(t.lat, t.lon, t.lon, t.lat)) / 1000;
    EXPECT_NEAR(km, expected, 5.0) << said;  // the ship's drift and the NMEA rounding
  }
}
