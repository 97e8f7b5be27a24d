#include "compasscal/app/simulation_files.h"

#include <cstdio>
#include <filesystem>

#include "compasscal/io/atomic_file.h"
#include "compasscal/io/codas_netcdf.h"
#include "compasscal/io/ladcp_netcdf.h"

namespace compasscal {

void writeSimulatedCruiseYaml(const Scenario& s, const std::string& folder,
                              const std::string& ladcp_inputs) {
  AtomicTextFile f(folder + "/cruise.yaml");
  auto& o = f.out();
  o << "# Cruise config written by `compasscal simulate` for scenario '" << s.name << "'\n"
    << "# (seed " << s.seed << "). Run it with: compasscal run " << folder << "/cruise.yaml\n"
    << "cruise: " << s.name << "\n"
    << "inputs:\n"
    << ladcp_inputs
    << "  sadcp: {format: codas_netcdf, file: sadcp.nc}\n"
    << "  navigation: sadcp\n"
    << "  truth: truth.csv\n";
  if (s.fixed_H_nT > 0) {
    o << "magnetic: {declination_deg: " << s.fixed_declination_deg << "}\n";
  } else {
    std::string path = s.magnetic_path;
    if (!path.empty()) path = std::filesystem::absolute(path).lexically_normal().string();
    o << "magnetic: {model: " << s.magnetic_model;
    if (!path.empty()) o << ", model_path: \"" << path << "\"";
    o << "}\n";
  }
  o << "segments:\n";
  int first = 1;
  for (const auto& c : s.compasses) {
    o << "  - {name: \"" << c.name << "\", stations: [" << first << ", "
      << first + c.stations - 1 << "]}\n";
    first += c.stations;
  }
  o << "output: {folder: out}\n";
  f.commit();
}

void writeSimulatedCruise(const SimulatedCruise& cruise, const Scenario& s,
                          const std::string& folder) {
  makeFolders(folder + "/ladcp");
  for (const auto& st : cruise.stations) {
    char name[64];
    std::snprintf(name, sizeof name, "/ladcp/sta_%03d.nc", st.number);
    writeLadcpNetcdf({st.number, st.cast}, folder + name);
  }
  writeCodasNetcdf(cruise.sadcp, cruise.name, folder + "/sadcp.nc");
  writeTruthCsv(cruise.truth, folder + "/truth.csv");
  writeSimulatedCruiseYaml(s, folder,
                           "  ladcp: {format: netcdf, files: \"ladcp/sta_*.nc\"}\n");
}

}  // namespace compasscal
