#!/usr/bin/env bash
# FMPy checks of every FMU the project builds (CI can run this; needs `pip install fmpy==0.3.32`):
# builds navecu_plant / navecu_filter as FMI 2.0 and FMI 3.0 FMUs, runs `fmpy validate` on all four,
# simulates the plant through both FMI versions with FMPy and requires identical results, and regenerates
# every FMPy golden file (plant, filter) into a temp dir and fails if one differs from the committed one.
# Usage: fmpy_check.sh [BUILD_DIR] [--update]   (--update rewrites the committed golden files instead)
set -euo pipefail
cd "$(dirname "$0")/../../.."
out=${1:-$(mktemp -d)}
update=0
[ "${2:-}" = "--update" ] && update=1
golden=cosim/fmi/import/tests/golden
mkdir -p "$out"
cargo run -q -p fmi-plant --bin build-fmu -- --out "$out" >/dev/null
cargo run -q -p fmi-filter --bin build-filter-fmu -- --out "$out" >/dev/null
for f in navecu_plant navecu_plant_fmi3 navecu_filter navecu_filter_fmi3; do
  v=$(fmpy validate "$out/$f.fmu" 2>&1) || true
  echo "== fmpy validate $f.fmu: $v"
  case "$v" in *"No problems found"*) ;; *) echo "FAIL: fmpy validate $f.fmu" >&2; exit 1 ;; esac
done
fmpy simulate "$out/navecu_plant.fmu" --output-file "$out/plant_fmpy_sim.csv" --output-interval 0.01 > /dev/null
fmpy simulate "$out/navecu_plant_fmi3.fmu" --output-file "$out/plant3_fmpy_sim.csv" --output-interval 0.01 > /dev/null
echo "fmpy simulate: $(wc -l < "$out/plant_fmpy_sim.csv") lines (FMI 2.0), $(wc -l < "$out/plant3_fmpy_sim.csv") (FMI 3.0)"
if ! cmp -s "$out/plant_fmpy_sim.csv" "$out/plant3_fmpy_sim.csv"; then
  echo "FAIL: FMPy gives different plant outputs through FMI 2.0 and FMI 3.0" >&2
  exit 1
fi
echo "== plant: FMI 2.0 and FMI 3.0 results identical"
if [ "$update" = 1 ]; then
  python3 cosim/fmi/scripts/make_plant_reference.py "$out/navecu_plant.fmu"
  cosim/fmi/scripts/make_filter_goldens.sh "$golden" "$out"
  exit 0
fi
fail=0
mkdir -p "$out/golden"
python3 cosim/fmi/scripts/make_plant_reference.py "$out/navecu_plant.fmu" "$out/golden/plant_fmpy.csv"
cosim/fmi/scripts/make_filter_goldens.sh "$out/golden" "$out"
for g in "$out"/golden/*.csv; do
  if ! cmp -s "$g" "$golden/$(basename "$g")"; then
    echo "FAIL: $golden/$(basename "$g") differs from what FMPy produces now" >&2
    fail=1
  else
    echo "== golden $(basename "$g") up to date"
  fi
done
exit $fail
