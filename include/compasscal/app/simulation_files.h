// compasscal: write a simulated cruise as the files a real cruise would have.
#pragma once

#include <string>
#include <vector>

#include "compasscal/core/enum_names.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/simulate/scenario.h"
#include "compasscal/simulate/simulator.h"

namespace compasscal {

/// Write into folder (created): ladcp/sta_NNN.nc (our LADCP layout),
/// sadcp.nc (CODAS short form, positions as navigation), truth.csv, and
/// cruise.yaml, a ready config for `compasscal run` pointing at them.
/// Every file goes through a temporary name and a rename.
void writeSimulatedCruise(const SimulatedCruise& cruise, const Scenario& scenario,
                          const std::string& folder);

/// cruise.yaml for a simulated cruise in folder: ladcp_inputs is the YAML of
/// inputs.ladcp (and inputs.ctd), two-space indented; the rest (SADCP,
/// navigation, truth, magnetic field, segments, output) follows the scenario.
void writeSimulatedCruiseYaml(const Scenario& scenario, const std::string& folder,
                              const std::string& ladcp_inputs);

/// The raw-file route: write into folder (created) what the instruments of a
/// real dual-head LADCP cruise leave behind, per station NNN (3 digits):
/// raw/STA_NNN_01m.000 (down head, RDI PD0, beam coordinates),
/// raw/STA_NNN_01s.000 (up head, when simulated), raw/STA_NNN_time.cnv
/// (Sea-Bird 1 Hz CTD time series of the package depth, its clock =
/// LADCP clock + scenario.ctd_clock_offset_s), plus sadcp.nc (CODAS short
/// form), truth.csv and raw/README.txt listing the files and conventions.
/// coordinates: the PD0 files' coordinate system (beam, or earth as an
/// instrument set to EX11100 records them).
/// No cruise.yaml (the raw-input config keys are defined elsewhere).  Every
/// file goes through a temporary name and a rename.  Throws
/// std::runtime_error on I/O failure, std::invalid_argument when a cast
/// cannot be encoded (see encodePd0).
void writeSimulatedCruiseRaw(const SimulatedCruise& cruise, const Scenario& scenario,
                             const std::string& folder,
                             Pd0Coordinates coordinates = Pd0Coordinates::Beam);

/// The files a simulated cruise is written as (CLI `simulate --format`):
/// "netcdf" our LADCP layout with cruise.yaml (writeSimulatedCruise), "pd0"
/// the raw PD0 + CNV files (writeSimulatedCruiseRaw).
enum class SimulationFormat { kNetcdf, kPd0 };
const std::vector<EnumName<SimulationFormat>>& enumNames(SimulationFormat);

/// The coordinates of simulated PD0 files (CLI `simulate --coordinates`):
/// "beam", or "earth" as an instrument set to EX11100 records them.
enum class SimulatedPd0Frame { kBeam, kEarth };
const std::vector<EnumName<SimulatedPd0Frame>>& enumNames(SimulatedPd0Frame);

/// How a simulated cruise is written.
struct SimulationOutput {
  SimulationFormat format = SimulationFormat::kNetcdf;
  SimulatedPd0Frame frame = SimulatedPd0Frame::kBeam;  ///< pd0 only

  /// Are the values of the enums known? false, with the reason in *error
  /// (may be null), if not.
  bool IsValid(std::string* error) const;
};

/// Write the cruise in the chosen format into folder (created); throws
/// std::invalid_argument for invalid settings, and as the writers do.
void writeSimulation(const SimulatedCruise& cruise, const Scenario& scenario,
                     const std::string& folder, const SimulationOutput& output);

}  // namespace compasscal
