// compasscal: a simulation scenario (docs/design.md §5), read from YAML.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace YAML {
class Node;
}

namespace compasscal {

/// One compass of the scenario and the stations it was used for.  The error
/// comes either from a spurious field (physics) or a prescribed (a, b) walk.
struct CompassSpec {
  std::string name;
  int stations = 0;                 ///< consecutive stations, > 0
  bool from_field = true;           ///< spurious field (true) or (a, b) walk
  double bf_start_nT = 0, bf_end_nT = 0;  ///< forward field, linear over segment
  double br_start_nT = 0, br_end_nT = 0;  ///< starboard field
  /// ... plus a random walk (scenario key spurious_field_nT:
  /// walk_nT_per_sqrt_day): between two of the compass's stations each
  /// component steps by N(0, q^2 dt), dt the days between their casts
  /// (the fits' walk in the same units, docs/design.md §4); 0: the ramp
  /// alone.
  double field_walk_nT_per_sqrt_day = 0;
  /// Soft iron S (scenario key soft_iron: {start, end}), row-major
  /// {S_ff, S_fs, S_sf, S_ss} in forward/starboard axes, dimensionless,
  /// linear over the segment: the compass sees M = (I + S) h + b.
  std::array<double, 4> soft_iron_start{{0, 0, 0, 0}}, soft_iron_end{{0, 0, 0, 0}};
  /// The package (ADCP beams) points this far clockwise of the compass's
  /// forward axis, deg (scenario key mounting_deg): a constant correction,
  /// for a compass of either kind (spurious_field_nT or ab_deg).
  double mounting_deg = 0;
  double a_start_deg = 0, a_end_deg = 0;  ///< (a, b) walk: linear trend ...
  double b_start_deg = 0, b_end_deg = 0;
  double walk_sd_deg = 0;           ///< ... plus a random walk, per station
  /// Up-looking head's own compass (scenario key up_spurious_field_nT):
  /// spurious field in the up head's axes, nT, linear over the segment; a
  /// perfect compass when absent.
  bool up_from_field = false;
  double up_bf_start_nT = 0, up_bf_end_nT = 0;
  double up_br_start_nT = 0, up_br_end_nT = 0;
  /// The up head's soft iron (scenario key up_soft_iron: {start, end}, with
  /// up_spurious_field_nT), as soft_iron in the up head's axes.
  std::array<double, 4> up_soft_iron_start{{0, 0, 0, 0}}, up_soft_iron_end{{0, 0, 0, 0}};
};

/// Everything the simulator needs.  Units in the names; YAML keys in
/// configs/sim_*.yaml and the README.
struct Scenario {
  std::string name = "scenario";
  std::string file;                 ///< where it was read from ("" inline)
  std::uint64_t seed = 1;
  double start_time = 0;            ///< UTC s since 1970
  double station_interval_h = 5.0;  ///< mean time between cast starts
  std::vector<std::pair<double, double>> track;  ///< (lat, lon) waypoints, deg
  // magnetic field: model, or a fixed H and declination
  std::string magnetic_model = "igrf13";
  std::string magnetic_path;        ///< folder with NAME.wmm(.cof); "" default
  double fixed_H_nT = 0;            ///< > 0: use this H instead of the model
  double fixed_declination_deg = 0; ///< with fixed_H_nT
  std::vector<CompassSpec> compasses;
  // cast
  double depth_min_m = 1000, depth_max_m = 4000;
  double winch_rate_ms = 1.0;
  double ensemble_s = 2.0;
  int bins = 16;
  double bin_m = 8.0, first_bin_m = 8.0;
  double ping_noise_ms = 0.03;      ///< per ensemble and bin, per component
  double dropout = 0.02;            ///< probability a bin is bad
  double package_lag_m = 20.0;      ///< package offset from the ship mid-cast
  /// The package's swing under the ship: RMS-like amplitude (m) shared by
  /// four components with periods log-uniform in [0.5, 2] x pendulum_period_s
  /// and random directions and phases (broadband, not one sinusoid).
  double pendulum_m = 3.0, pendulum_period_s = 40.0;
  // optional up-looking head (cast.up_looker, cast.up_heading_offset_deg)
  bool up_looker = false;           ///< simulate an up-looking head too
  double up_heading_offset_deg = 0; ///< mounting azimuth: up-head heading minus
                                    ///< down-head heading, deg (-360..360)
  double ctd_clock_offset_s = 0;    ///< CTD clock minus LADCP clock, s (raw files)
  // package rotation
  double spin_probability_slow = 0.8, spin_probability_fast = 0.15;
  double fast_drift_ms = 0.25;      ///< drift above which the package tends to kite
  double turn_period_min_min = 1.0, turn_period_max_min = 3.0;
  double kite_wobble_deg = 15.0;
  int fresh_wire_stations = 0;      ///< first stations spin whatever the drift
  // ship drift on station, in weather groups
  double drift_mean_ms = 0.3, drift_sd_ms = 0.15;
  int group_min = 4, group_max = 12;
  double drift_direction_sd_deg = 20.0;
  double ship_oscillation_ms = 0.03;
  /// sd of the rate at which the ship's drift (the flow past the package)
  /// turns during a cast, deg per hour (drift.turn_deg_per_hour; 0: steady)
  double drift_turn_deg_per_hour = 0;
  // ocean
  double barotropic_sd_ms = 0.05, surface_sd_ms = 0.15, surface_decay_m = 400.0;
  double tide_ms = 0.03;
  // SADCP
  double sadcp_interval_s = 300.0;
  double sadcp_top_m = 20.0, sadcp_bottom_m = 300.0, sadcp_cell_m = 8.0;
  double sadcp_noise_ms = 0.01;
  /// The SADCP's residual transducer misalignment, deg (|x| <= 10): its
  /// velocities relative to the ship come out turned as by a heading error
  /// of this much (applyHeadingError), the ship's own velocity (GPS) exact.
  double sadcp_misalignment_deg = 0;

  int totalStations() const;
};

/// Read a scenario from a YAML file (paths in it are relative to the file).
/// Throws ConfigError naming the file and key.
Scenario readScenario(const std::string& path);
/// Read a scenario from a YAML mapping; file names the source for errors,
/// base_folder resolves relative paths.
Scenario scenarioFromYaml(const YAML::Node& node, const std::string& file,
                          const std::string& base_folder);

}  // namespace compasscal
