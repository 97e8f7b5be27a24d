# The real cast: R/V F.G. Walton Smith cruise WS1501, station FS04 (Florida
# Straits, 2015-01-13 06:07-06:43 UTC): dual-head RDI Workhorse 300 kHz PD0 in
# beam coordinates, Sea-Bird SBE 9 CTD time series, CODAS shipboard ADCP
# (OS75, MATLAB file).  Files from ../shared/data/ladcp (see its PROVENANCE.md).
#   build/compasscal run configs/ws1501.yaml
cruise: WS1501
inputs:
  ladcp:
    format: pd0
    head: both              # shear from both heads, each with its own compass model (up_compass: own, the default)
    stations:
      - station: 4
        down: ../../shared/data/ladcp/WS1501_004_01m.000
        up: ../../shared/data/ladcp/WS1501_004_01s.000
        ctd: ../../shared/data/ladcp/WS1501_time_004.cnv
  ctd: {lag_s: auto, max_lag_s: 60, time_reference: auto}
  sadcp: {format: codas_mat, file: ../../shared/data/ladcp/WS1501_codas3_sadcp.mat, year: 2015}
  navigation: sadcp
magnetic: {model: igrf13, model_path: ../../shared/data/magnetic}
virtual_casts:
  down_minutes: 10
  up_minutes: 10          # a 36-minute cast: shorter windows than the paper's 20
reduction:
  depth_cell_m: 8
  reference_bins: [2, 6]
model:
  joint: {q_deg: 3, zero_prior_deg: 90}
output:
  folder: ../out/ws1501
