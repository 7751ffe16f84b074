#!/usr/bin/env bash
# Builds the plant FMU, validates and simulates it with FMPy, and regenerates the FMPy reference CSV.
set -euo pipefail
cd "$(dirname "$0")/../../.."
out=${1:-/tmp/navecu-fmu}
cargo run -q -p fmi-plant --bin build-fmu -- --out "$out"
fmpy validate "$out/navecu_plant.fmu"
fmpy simulate "$out/navecu_plant.fmu" --output-file "$out/plant_fmpy_sim.csv" --output-interval 0.01 > /dev/null
echo "fmpy simulate: $(wc -l < "$out/plant_fmpy_sim.csv") lines in $out/plant_fmpy_sim.csv"
python3 cosim/fmi/scripts/make_plant_reference.py "$out/navecu_plant.fmu"
