# A real dual-head cast without a shipboard ADCP: cruise AB1502 station 053
# (R/V Angari, 2015-02-26, 26°02.9'N 79°14.0'W, to about 317 dbar): RDI
# Workhorse 150 kHz down-looker and 300 kHz up-looker, PD0 in beam
# coordinates, Sea-Bird CTD time series.  Files from ../shared/data/ladcp
# (see its PROVENANCE.md).  No SADCP: the calibration rests on each head's
# heading-oscillation evidence, the compass comparison of the two heads
# and the random-walk prior (README, "Dual-head LADCPs").
#   build/compasscal run configs/ab1502.yaml
cruise: AB1502
inputs:
  ladcp:
    format: pd0
    head: both              # shear from both heads, each head its own compass model
    up_compass: own
    stations:
      - station: 53
        down: ../../shared/data/ladcp/AB1502_053_01m.000
        up: ../../shared/data/ladcp/AB1502_053_01s.000
        ctd: ../../shared/data/ladcp/AB1502_time_053.cnv
  ctd: {lag_s: auto, max_lag_s: 60, time_reference: auto}
  navigation: ctd_header    # the CTD header's NMEA position (no GPS record with the cast)
magnetic: {model: igrf13, model_path: ../../shared/data/magnetic}
virtual_casts:
  down_minutes: 10
  up_minutes: 10
reduction:
  depth_cell_m: 8
  reference_bins: [2, 6]
model:
  joint: {q_deg: 3, zero_prior_deg: 90}
output:
  folder: ../out/ab1502
