#!/bin/sh
# Regenerates docs/report/ (benchmark.md, benchmark.json, plots) in one command:
#   cosim/scripts/make_report.sh
# Imports both real drives from ../shared/drives into a temporary folder (nothing from ../shared is
# committed), simulates the thesis profile in memory, and runs the outage benchmark of every estimator.
set -eu
cd "$(dirname "$0")/../.."
SHARED=../shared/drives
if [ ! -d "$SHARED" ]; then echo "SKIPPED: $SHARED not found (../shared not found)" >&2; exit 1; fi
TARGET=${CARGO_TARGET_DIR:-target}
TMP=${TMPDIR:-/tmp}/cosim-report-$$
OUT=docs/report
# the dev profile is optimised (Cargo.toml: opt-level 1, dependencies 3); Rust does not change
# floating-point results with the optimisation level, so the figures are those of a release build
cargo build -p cosim
B=$TARGET/debug/cosim
mkdir -p "$TMP" "$OUT"
$B import --from comma2k19 --src $SHARED/comma2k19-rav4-seg40 --out "$TMP/comma2k19-rav4-seg40"
$B import --from rtklibexplorer --src $SHARED/rtklibexplorer-drive0708 --out "$TMP/rtklibexplorer-drive0708"
$B eval --drive "$TMP/comma2k19-rav4-seg40" --drive "$TMP/rtklibexplorer-drive0708" --drive sim:thesis:1 \
  --estimator all --json "$OUT/benchmark.json" --md "$OUT/benchmark.md" \
  --plots "$OUT" --plot-estimator fusion-ekf/vehicle,aekf,odo-gyro-dr
rm -f "$OUT"/*.svg  # the SVGs are regenerated on demand; only the PNGs are committed
rm -rf "$TMP"
echo "wrote $OUT"
