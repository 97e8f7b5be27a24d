// compasscal: the raw-file route of `compasscal simulate --format pd0`
// (see writeSimulatedCruiseRaw in simulation_files.h).
#include <cmath>
#include <cstdio>
#include <string>

#include "compasscal/io/atomic_file.h"
#include "compasscal/io/cnv_writer.h"
#include "compasscal/io/codas_netcdf.h"
#include "compasscal/core/conventions.h"
#include "compasscal/io/pd0_writer.h"
#include "compasscal/app/simulation_files.h"

namespace compasscal {

namespace {
std::string stationFile(int number, const char* suffix) {
  char name[64];
  std::snprintf(name, sizeof name, "/raw/STA_%03d%s", number, suffix);
  return name;
}
}  // namespace

void writeSimulatedCruiseRaw(const SimulatedCruise& cruise, const Scenario& s,
                             const std::string& folder, Pd0Coordinates coordinates) {
  makeFolders(folder + "/raw");
  bool any_up = false;
  for (std::size_t i = 0; i < cruise.stations.size(); ++i) {
    const SimulatedStation& st = cruise.stations[i];
    const double lat = i < cruise.truth.size() ? cruise.truth[i].lat : 0.0;
    const double lon = i < cruise.truth.size() ? cruise.truth[i].lon : 0.0;
    Pd0WriteOptions opt;
    opt.latitude_deg = lat;
    opt.serial_number = 10000;
    opt.coordinates = coordinates;
    writePd0File(st.cast, folder + stationFile(st.number, "_01m.000"), opt);
    if (st.has_up) {
      any_up = true;
      opt.serial_number = 10001;
      writePd0File(st.up, folder + stationFile(st.number, "_01s.000"), opt);
    }
    CtdTimeSeries ctd = ctdSeriesFromCast(st.cast, lat, lon, 1.0, s.ctd_clock_offset_s);
    ctd.ship = "simulated (" + s.name + ")";
    ctd.station = std::to_string(st.number);
    writeCtdCnv(ctd, folder + stationFile(st.number, "_time.cnv"));
  }
  writeCodasNetcdf(cruise.sadcp, cruise.name, folder + "/sadcp.nc");
  writeTruthCsv(cruise.truth, folder + "/truth.csv");
  {
    char ladcp[512];
    std::snprintf(ladcp, sizeof ladcp,
                  "  ladcp:\n"
                  "    format: pd0\n"
                  "    head: %s\n"
                  "    pattern: {down: \"raw/STA_{station:03d}_01m.000\",%s ctd: \"raw/STA_{station:03d}_time.cnv\", stations: [1, %d]}\n"
                  "  ctd: {lag_s: auto, max_lag_s: 60}\n",
                  any_up ? "both" : "down",
                  any_up ? " up: \"raw/STA_{station:03d}_01s.000\"," : "",
                  static_cast<int>(cruise.stations.size()));
    writeSimulatedCruiseYaml(s, folder, ladcp);
  }

  AtomicTextFile f(folder + "/raw/README.txt");
  auto& o = f.out();
  o << "Raw instrument files simulated by `compasscal simulate --format pd0`\n"
    << "scenario '" << s.name << "' (seed " << s.seed << "), " << cruise.stations.size()
    << " stations.  Simulated data, not a real instrument record.\n\n"
    << "Per station NNN:\n"
    << "  raw/STA_NNN_01m.000   down-looking LADCP head, RDI PD0 (Workhorse 300 kHz,\n"
    << "                        convex 20 deg, 4 beams, "
    << (coordinates == Pd0Coordinates::Earth ? "EARTH" : "BEAM")
    << " coordinates, EB = 0: headings\n"
    << "                        refer to magnetic north), one ensemble every "
    << s.ensemble_s << " s,\n"
    << "                        " << s.bins << " cells of " << s.bin_m << " m, first at "
    << s.first_bin_m << " m; no pressure sensor.\n";
  if (any_up)
    o << "  raw/STA_NNN_01s.000   up-looking head, same set-up (system configuration up bit);\n"
      << "                        its compass is mounted " << s.up_heading_offset_deg
      << " deg from the down head's (up minus down heading).\n";
  o << "  raw/STA_NNN_time.cnv  Sea-Bird CTD 1 Hz time series: timeS (s from '# start_time'),\n"
    << "                        prDM (dbar, inverse UNESCO 1983 of the package depth at the\n"
    << "                        station latitude), depSM (m), t090C, sal00 (standard profile),\n"
    << "                        from " << kCtdMarginS << " s before the first LADCP ensemble to "
    << kCtdMarginS << " s after the last.\n"
    << "                        CTD clock = LADCP clock " << (s.ctd_clock_offset_s < 0 ? "- " : "+ ")
    << std::fabs(s.ctd_clock_offset_s) << " s (scenario cast.ctd_clock_offset_s).\n"
    << "Cruise:\n"
    << "  sadcp.nc              shipboard ADCP, CODAS short-form netCDF (positions = navigation)\n"
    << "  truth.csv             the simulator's truth per station (compass fields, first\n"
    << "                        harmonics, declination"
    << (any_up ? "; up_* columns: the up head's compass" : "") << ")\n\n"
    << "Stations:\n";
  for (std::size_t i = 0; i < cruise.stations.size(); ++i) {
    const SimulatedStation& st = cruise.stations[i];
    char line[200];
    std::snprintf(line, sizeof line, "  %03d  %s  %s  %zu ensembles%s\n", st.number,
                  st.segment.c_str(),
                  st.cast.time.empty() ? "-" : isoTime(st.cast.time.front()).c_str(),
                  st.cast.ensembles(), st.has_up ? ", up head" : "");
    o << line;
  }
  f.commit();
}

}  // namespace compasscal
