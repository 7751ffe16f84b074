#!/usr/bin/env bash
# FMPy checks of every FMU the project builds (CI can run this; needs `pip install fmpy==0.3.32`):
# builds navecu_plant / navecu_filter as FMI 2.0 and FMI 3.0 FMUs, runs `fmpy validate` on all four,
# simulates the plant through both FMI versions with FMPy and requires identical results in the columns
# both versions have, and regenerates
# every FMPy golden file (plant, filter) into a temp dir and fails if one differs from the committed one
# beyond a tolerance (.ci/golden_compare.py: numbers within rel 1e-9, text exactly). The FMUs package the
# newest lib<crate>.so cargo has built (fmi-export's `sibling_cdylib`).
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
# the FMI 3.0 plant has more outputs (Float32, Int8..UInt64): the columns both have must be identical text
if ! python3 - "$out/plant_fmpy_sim.csv" "$out/plant3_fmpy_sim.csv" <<'PY'
import csv, sys
a, b = (list(csv.DictReader(open(f))) for f in sys.argv[1:3])
shared = [k for k in a[0] if k in b[0]]
if len(a) != len(b) or len(shared) != len(a[0]) or any(ra[k] != rb[k] for ra, rb in zip(a, b) for k in shared):
    sys.exit("differ")
print(f"== plant: the {len(shared)} columns of the FMI 2.0 result identical in the FMI 3.0 one ({len(b[0])} columns)")
PY
then
  echo "FAIL: FMPy gives different plant outputs through FMI 2.0 and FMI 3.0" >&2
  exit 1
fi
if [ "$update" = 1 ]; then
  python3 cosim/fmi/scripts/make_plant_reference.py "$out/navecu_plant.fmu"
  cosim/fmi/scripts/make_filter_goldens.sh "$golden" "$out"
  exit 0
fi
fail=0
mkdir -p "$out/golden"
python3 cosim/fmi/scripts/make_plant_reference.py "$out/navecu_plant.fmu" "$out/golden/plant_fmpy.csv"
cosim/fmi/scripts/make_filter_goldens.sh "$out/golden" "$out"
# numbers within a tolerance, never bytes (another CPU's libm moves the last digits): .ci/golden_compare.py
for g in "$out"/golden/*.csv; do
  if ! report=$(python3 .ci/golden_compare.py "$golden/$(basename "$g")" "$g" --rel "${GOLDEN_REL:-1e-9}" --floor "${GOLDEN_FLOOR:-1e-12}" 2>&1); then
    echo "$report" >&2
    echo "FAIL: $golden/$(basename "$g") differs from what FMPy produces now" >&2
    fail=1
  else
    echo "== golden $(basename "$g") up to date (numbers within rel ${GOLDEN_REL:-1e-9})"
  fi
done
exit $fail
