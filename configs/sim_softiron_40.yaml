# The sim_softiron cruise shrunk to 40 stations (18 + 12 + 10, the same compasses
# with hard iron, soft iron and mounting offsets, the same track and station
# interval): a small soft-iron cruise of the coverage study
# (benchmarks/RESULTS.md, "Soft iron and the oscillation evidence").
#   build/coverage_study configs sim_softiron_40
scenario: sim_softiron_40
seed: 5150
start_time: 1997-10-20T00:00:00Z
station_interval_h: 3.0
# WHOI - Azores - north towards Greenland - back west (lat, lon)
track: [[38.5, -28.6], [47.0, -24.0], [56.0, -28.0], [59.5, -38.0], [56.0, -47.0], [48.0, -50.0]]
magnetic: {model: igrf13, path: ../../shared/data/magnetic}
compasses:
  - name: TCM2-orig
    stations: 18
    spurious_field_nT: {forward: [6000, 6000], starboard: [-3500, -3500]}
    soft_iron: {start: [0.06, 0.03, -0.01, -0.05]}   # [S_ff, S_fs, S_sf, S_ss]
    mounting_deg: 3.0
  - name: TCM2-repl
    stations: 12
    spurious_field_nT: {forward: [9000, 9000], starboard: [5000, 5000]}
    soft_iron: {start: [-0.03, 0.06, 0.04, 0.05]}
    mounting_deg: -2.0
  - name: KVH-second
    stations: 10
    spurious_field_nT: {forward: [800, 800], starboard: [-600, -600]}
    soft_iron: {start: [0.08, -0.02, -0.03, 0.00]}
    mounting_deg: 4.0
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
  fresh_wire_stations: 9   # new CTD wires: many rotating casts early on (35 of 160 in sim_softiron)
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
