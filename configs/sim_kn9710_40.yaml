# The sim_kn9710 cruise shrunk to 40 stations (18 + 13 + 9, same compasses, same
# track and station interval, so the ship covers the track in fewer casts and
# the error changes faster from station to station): a small cruise of the
# coverage study (benchmarks/RESULTS.md).
#   build/coverage_study configs sim_kn9710_40
scenario: sim_kn9710_40
seed: 9710
start_time: 1997-10-20T00:00:00Z
station_interval_h: 3.0
# WHOI - Azores - north towards Greenland - back west (lat, lon)
track: [[38.5, -28.6], [47.0, -24.0], [56.0, -28.0], [59.5, -38.0], [56.0, -47.0], [48.0, -50.0]]
magnetic: {model: igrf13, path: ../../shared/data/magnetic}
compasses:
  - name: TCM2-orig
    stations: 18
    spurious_field_nT: {forward: [5500, 12500], starboard: [-3500, -7500]}
  - name: TCM2-repl
    stations: 13
    spurious_field_nT: {forward: [12500, 8500], starboard: [7000, 4500]}
  - name: KVH-second
    stations: 9
    spurious_field_nT: {forward: [600, 900], starboard: [-700, -400]}
cast:
  depth_m: [500, 3000]
  winch_rate_m_s: 1.0
  ensemble_s: 3.0
  bins: 16
  bin_m: 8
  first_bin_m: 8
  noise_m_s: 0.04
  dropout: 0.03
  package_lag_m: 20
  pendulum_m: 3
package:
  spin_probability_slow: 0.7
  spin_probability_fast: 0.15
  fast_drift_m_s: 0.3
  turn_period_min: [1.2, 3.0]
  kite_wobble_deg: 12
  fresh_wire_stations: 9    # new CTD wires: many rotating casts early on (35 of 160 in sim_kn9710)
drift:
  mean_m_s: 0.40
  sd_m_s: 0.18
  group_stations: [5, 14]
  direction_sd_deg: 20
ocean:
  barotropic_sd_m_s: 0.05
  surface_sd_m_s: 0.15
  surface_decay_m: 400
  tide_m_s: 0.03
sadcp:
  interval_s: 300
  depth_m: [20, 300]
  cell_m: 8
  noise_m_s: 0.01
