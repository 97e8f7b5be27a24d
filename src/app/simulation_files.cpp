#include "compasscal/app/simulation_files.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "compasscal/io/atomic_file.h"
#include "compasscal/io/codas_netcdf.h"
#include "compasscal/io/ladcp_netcdf.h"

namespace compasscal {

namespace {

/// A text as a YAML double-quoted scalar (its quotes, backslashes and
/// control characters escaped by yaml-cpp's emitter).
std::string yamlQuoted(const std::string& text) {
  YAML::Emitter e;
  e << YAML::DoubleQuoted << text;
  return e.c_str();
}

}  // namespace

void writeSimulatedCruiseYaml(const Scenario& s, const std::string& folder,
                              const std::string& ladcp_inputs) {
  AtomicTextFile f(folder + "/cruise.yaml");
  auto& o = f.out();
  o << "# Cruise config written by `compasscal simulate` for scenario '" << s.name << "'\n"
    << "# (seed " << s.seed << "). Run it with: compasscal run " << folder << "/cruise.yaml\n"
    << "cruise: " << yamlQuoted(s.name) << "\n"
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
    if (!path.empty()) o << ", model_path: " << yamlQuoted(path);
    o << "}\n";
  }
  o << "segments:\n";
  int first = 1;
  for (const auto& c : s.compasses) {
    o << "  - {name: " << yamlQuoted(c.name) << ", stations: [" << first << ", "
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

const std::vector<EnumName<SimulationFormat>>& enumNames(SimulationFormat) {
  static const std::vector<EnumName<SimulationFormat>> t = {{SimulationFormat::kNetcdf, "netcdf"},
                                                            {SimulationFormat::kPd0, "pd0"}};
  return t;
}

const std::vector<EnumName<SimulatedPd0Frame>>& enumNames(SimulatedPd0Frame) {
  static const std::vector<EnumName<SimulatedPd0Frame>> t = {{SimulatedPd0Frame::kBeam, "beam"},
                                                             {SimulatedPd0Frame::kEarth, "earth"}};
  return t;
}

bool SimulationOutput::IsValid(std::string* error) const {
  return enumValid(format, "format", error) && enumValid(frame, "coordinates", error);
}

void writeSimulation(const SimulatedCruise& cruise, const Scenario& scenario,
                     const std::string& folder, const SimulationOutput& output) {
  std::string invalid;
  if (!output.IsValid(&invalid)) throw std::invalid_argument("SimulationOutput: " + invalid);
  if (output.format == SimulationFormat::kNetcdf) {
    writeSimulatedCruise(cruise, scenario, folder);
    return;
  }
  writeSimulatedCruiseRaw(cruise, scenario, folder,
                          output.frame == SimulatedPd0Frame::kEarth ? Pd0Coordinates::Earth
                                                                    : Pd0Coordinates::Beam);
}

}  // namespace compasscal
