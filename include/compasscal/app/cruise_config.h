// compasscal: the one YAML config per cruise (README "Config reference").
#pragma once

#include <string>
#include <vector>

#include "compasscal/reduce/cast_correlation.h"
#include "compasscal/reduce/cast_reduction.h"
#include "compasscal/core/enum_names.h"
#include "compasscal/solvers/grid_search.h"
#include "compasscal/solvers/hard_iron_fit.h"
#include "compasscal/solvers/deviation_card_fit.h"
#include "compasscal/solvers/hard_iron_walk.h"
#include "compasscal/solvers/model_comparison.h"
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

/// The heading-independent constant offset (solvers/constant_offset.h).
struct ConstantSettings {
  double scan_step_deg = 1.0;  ///< cross-check scan step, deg, in [0.01, 45]

  /// Every value in its range: false, with the reason in *error, if not.
  bool IsValid(std::string* error) const;
};

/// LADCP input: our netCDF layout (one file per station) or raw RDI PD0
/// files with a CTD time series per station.  Config inputs.ladcp.format:
/// "netcdf", "pd0".
enum class LadcpFormat { kNetcdf, kPd0 };
const std::vector<EnumName<LadcpFormat>>& enumNames(LadcpFormat);

/// SADCP input: a CODAS netCDF or a CODAS MATLAB file.  Config
/// inputs.sadcp.format: "codas_netcdf", "codas_mat".
enum class SadcpFormat { kCodasNetcdf, kCodasMat };
const std::vector<EnumName<SadcpFormat>>& enumNames(SadcpFormat);

/// Where the ship's positions come from: the SADCP file, each station's CTD
/// file (raw inputs), its CTD file's header position with the ship taken
/// as on station (raw inputs without SADCP or GPS), or a GPS CSV file.
/// Config inputs.navigation: "sadcp", "ctd", "ctd_header", "csv".
enum class NavigationSource { kSadcp, kCtd, kCsv, kCtdHeader };
const std::vector<EnumName<NavigationSource>>& enumNames(NavigationSource);

/// Everything one run needs, validated before any work starts.
struct CruiseConfig {
  std::string file;                 ///< the YAML file ("" for in-memory)
  /// What reading the config noticed that is no error (files of a head
  /// not processed): the run carries them as cruise warnings.
  std::vector<std::string> notes;
  std::string folder;               ///< relative paths are resolved from here
  std::string cruise = "cruise";
  // inputs: files, or a scenario simulated in memory
  bool simulate = false;
  Scenario scenario;
  LadcpFormat ladcp_format = LadcpFormat::kNetcdf;
  std::vector<std::string> ladcp_files;  ///< expanded, sorted
  std::string ladcp_pattern;             ///< as written in the config
  std::vector<RawStationSpec> raw_stations;  ///< format pd0: files per station
  RawStationOptions raw;                     ///< head, CTD lag
  /// Use a shipboard ADCP: false when inputs.sadcp is absent (or `none`,
  /// which also drops a simulated cruise's SADCP); the run then rests on the
  /// LADCP-only evidence (docs/design.md §14).
  bool use_sadcp = true;
  SadcpFormat sadcp_format = SadcpFormat::kCodasNetcdf;
  std::string sadcp_file;
  int sadcp_year = 0;                        ///< codas_mat: year of tday (0: from matdate)
  NavigationSource navigation = NavigationSource::kSadcp;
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
  /// virtual_casts.correlation: the fits see the casts decorrelated by the
  /// correlation estimated at a first joint fit (cast_correlation.h), or as
  /// independent.
  CastCorrelationMode cast_correlation = CastCorrelationMode::kNone;
  std::vector<SegmentSpec> segments;     ///< empty: one segment "all"
  GridSettings grid;
  ConstantSettings constant;
  bool joint_enabled = true;             ///< run the joint fit
  JointFitSettings joint;
  bool hard_iron_enabled = true;         ///< run the physical (hard-iron) fit
  HardIronFitSettings hard_iron;         ///< one field per segment
  /// The field's random walk (run when walk_auto or walk_nT_per_sqrt_day >
  /// 0; its step and solver settings follow model.joint).
  HardIronWalkSettings hard_iron_walk;
  DeviationCardSettings card;            ///< model.card: the deviation cards
  ComparisonSettings compare;            ///< model.compare: the model choice
  std::string output_folder = "out";
  std::string truth_file;                ///< optional truth.csv

  /// Segment index of a station number, -1 if it is in none.
  int segmentOf(int station) const;
  /// Compass segments: those given, or the one implicit segment "all".
  int segmentCount() const;
  /// A segment's name (0 <= index < segmentCount()): "all" for the implicit one.
  const std::string& segmentName(int index) const;
  /// Is the hard-iron walk to be fitted?
  bool hardIronWalkEnabled() const;

  /// The whole config as the library runs it: every option one of its
  /// enum's names (formats, navigation, casts), segments with first <=
  /// last, and every settings struct's IsValid.  False, with the reason
  /// (the settings' name first) in *error, if not.  readCruiseConfig checks
  /// the YAML text; this checks a config made or changed in code.
  bool IsValid(std::string* error) const;
};

/// The same cruise without its shipboard ADCP (docs/design.md §14): SADCP
/// off; navigation from the SADCP becomes the CTD header's position (raw
/// route).  Throws ConfigError when the navigation came from the SADCP and
/// there are no CTD files to take it from.
CruiseConfig withoutSadcp(CruiseConfig config);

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
