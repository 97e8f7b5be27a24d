// compasscal: the one YAML config per cruise (README "Config reference").
#pragma once

#include <string>
#include <vector>

#include "compasscal/reduce/cast_reduction.h"
#include "compasscal/solvers/hard_iron_fit.h"
#include "compasscal/solvers/joint_fit.h"
#include "compasscal/app/raw_station.h"
#include "compasscal/simulate/scenario.h"
#include "compasscal/reduce/virtual_cast.h"

namespace compasscal {

/// A compass segment: consecutive stations measured with one compass.
struct SegmentSpec {
  std::string name;
  int first_station = 0;  ///< inclusive, station numbers as in the files
  int last_station = 0;   ///< inclusive, >= first_station
};

/// The paper's grid search (solvers/grid_search.h).
struct GridSettings {
  double step_deg = 4.0;    ///< grid step, deg, > 0
  double range_deg = 80.0;  ///< a and b in [-range, range], deg, > 0
  int running_mean = 5;     ///< stations in the running mean (odd >= 1)
};

/// The heading-independent constant offset (solvers/constant_offset.h).
struct ConstantSettings {
  double scan_step_deg = 1.0;  ///< cross-check scan step, deg, > 0
};

/// Everything one run needs, validated before any work starts.
struct CruiseConfig {
  std::string file;                 ///< the YAML file ("" for in-memory)
  std::string folder;               ///< relative paths are resolved from here
  std::string cruise = "cruise";
  // inputs: files, or a scenario simulated in memory
  bool simulate = false;
  Scenario scenario;
  std::string ladcp_format = "netcdf";
  std::vector<std::string> ladcp_files;  ///< expanded, sorted
  std::string ladcp_pattern;             ///< as written in the config
  std::vector<RawStationSpec> raw_stations;  ///< format pd0: files per station
  RawStationOptions raw;                     ///< head, CTD lag
  std::string sadcp_format = "codas_netcdf"; ///< codas_netcdf or codas_mat
  std::string sadcp_file;
  int sadcp_year = 0;                        ///< codas_mat: year of tday (0: from matdate)
  std::string navigation = "sadcp";          ///< sadcp or csv
  std::string navigation_file;               ///< csv: time,lat,lon
  // declination
  bool declination_from_model = true;
  double declination_deg = 0;            ///< when not from the model
  std::string magnetic_model = "igrf13";
  std::string magnetic_path;             ///< "" = GeographicLib default
  // processing
  ReductionSettings reduction;
  std::vector<CastWindow> fit_casts{CastWindow::kDown, CastWindow::kUp,
                                    CastWindow::kMean};
  std::vector<SegmentSpec> segments;     ///< empty: one segment "all"
  GridSettings grid;
  ConstantSettings constant;
  bool joint_enabled = true;             ///< run the joint fit
  JointFitSettings joint;
  bool hard_iron_enabled = true;         ///< run the physical (hard-iron) fit
  HardIronFitSettings hard_iron;
  std::string output_folder = "out";
  std::string truth_file;                ///< optional truth.csv

  /// Segment index of a station number, -1 if it is in none.
  int segmentOf(int station) const;
};

/// Read and validate a cruise config.  Throws ConfigError naming the file
/// and the key (unknown keys, wrong types, impossible values, overlapping or
/// empty segments, missing input files).
/// The magnetic model must load (when the declination comes from it).
CruiseConfig readCruiseConfig(const std::string& path);
/// Throw ConfigError naming the key magnetic.model when the declination is
/// to come from a model that cannot be loaded (not installed, wrong
/// model_path): a config problem, found before any work starts.
void requireMagneticModel(const CruiseConfig& config);
/// The same from YAML text (for tests); file names it in errors.
CruiseConfig cruiseConfigFromText(const std::string& text, const std::string& file,
                                  const std::string& folder);

}  // namespace compasscal
