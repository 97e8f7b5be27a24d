#!/bin/bash
# The down and up casts' barotropic reference (virtual_casts.barotropic):
# window against cast on simulated kn9710 cruises whose package trails the
# ship by package_lag_m (benchmarks/RESULTS.md, "The down and up casts'
# barotropic reference").  Each cruise is simulated once (netCDF layout) and
# run twice; the run's "RMS error of (a, b) against the truth" table, its
# coverage lines and its noise scale are summarised by
# benchmarks/barotropic_summary.py.
#   benchmarks/barotropic_study.sh BUILD OUT "18 40" "20 150" "$(seq 97201 97210)"
set -euo pipefail
build=$(realpath "$1"); out=$2; sizes=$3; lags=$4; seeds=$5
src=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"; cd "$out"
for n in $sizes; do for lag in $lags; do for seed in $seeds; do
  d=l${lag}_s${seed}_n$n
  sed -e "s/^seed: .*/seed: $seed/" -e "s/package_lag_m: 20/package_lag_m: $lag/" \
      -e "s|path: ../../shared|path: $src/../shared|" "$src/configs/sim_kn9710_$n.yaml" > "$d.yaml"
  nice "$build/compasscal" simulate "$d.yaml" --out "$d" > /dev/null
  for b in window cast; do
    python3 - "$d/cruise.yaml" "$b" <<'PY'
import sys, yaml
path, ref = sys.argv[1], sys.argv[2]
c = yaml.safe_load(open(path))
c.setdefault('virtual_casts', {})['barotropic'] = ref
yaml.safe_dump(c, open(path[:-5] + '_' + ref + '.yaml', 'w'))
PY
    nice "$build/compasscal" run "$d/cruise_$b.yaml" --out "$d/out_$b" --quiet > "$d/run_$b.txt" 2>&1
  done
done; done; done
python3 "$src/benchmarks/barotropic_summary.py" "$out"
