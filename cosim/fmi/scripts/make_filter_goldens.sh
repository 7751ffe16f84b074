#!/usr/bin/env bash
# Regenerates the filter FMU's FMPy references into DIR (default: the committed golden folder
# cosim/fmi/import/tests/golden): for the simulator's default drive (sim:default:1) and, when ../shared
# is there, the comma2k19 drive; for the fusion EKF (estimator 8) and the thesis EKF (estimator 3).
# Needs fmpy. Usage: make_filter_goldens.sh [DIR] [FMU_BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/../../.."
dir=${1:-cosim/fmi/import/tests/golden}
build=${2:-$(mktemp -d)}
mkdir -p "$dir" "$build"
cargo run -q -p fmi-filter --bin build-filter-fmu -- --out "$build" >/dev/null
cargo build -q -p fmi-import --bin filter-inputs
bin=${CARGO_TARGET_DIR:-target}/debug/filter-inputs
drives=("sim sim:default:1 2.0")
comma=../shared/drives/comma2k19-rav4-seg40
if [ -d "$comma" ]; then
  drives+=("comma comma:$comma 0.5")
else
  echo "SKIPPED: $comma not found: the comma2k19 filter references are NOT regenerated" >&2
fi
for d in "${drives[@]}"; do
  read -r name spec every <<<"$d"
  "$bin" --drive "$spec" --out "$build/${name}_inputs.csv"
  for est in "8 fusion-ekf" "3 ekf"; do
    read -r idx ename <<<"$est"
    python3 cosim/fmi/scripts/make_filter_reference.py "$build/navecu_filter.fmu" "$build/${name}_inputs.csv" \
      "$dir/filter_${name}_${ename}.csv" --estimator "$idx" --every-s "$every"
  done
done
