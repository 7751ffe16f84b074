#!/bin/sh
# The long soak of navd's service (#14; the test is ecu/navd/tests/soak.rs, `soak_long`, ignored by default).
#
#   ecu/navd/scripts/soak.sh [HOURS [SEED]]
#
# HOURS of driving time (default 24) go through navd's in-process service loop as fast as the machine goes,
# with SEED (default 14) drawing the faults, saves and restarts. The drive is the simulator's: `cosim record
# --drive $NAVD_SOAK_DRIVE` (default sim:thesis, the thesis profile, 198 s, looped) into a temporary folder,
# with a navd configuration made from config/demo.toml and the drive's IMU mounting (drive.toml's
# [imu].to_vehicle). NAVD_SOAK_LOG=file.log (candump -L) and NAVD_SOAK_CONFIG=navd.toml use a drive and
# configuration of your own instead. Release build; the figures (hours soaked, faults survived, counters,
# epoch gaps, RSS slope) are printed at the end. Exit status: the test's (0 when every invariant held).
set -eu
root=$(cd "$(dirname "$0")/../../.." && pwd)
hours=${1:-24}
seed=${2:-14}
cd "$root"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if [ -z "${NAVD_SOAK_LOG:-}" ]; then
    drive=${NAVD_SOAK_DRIVE:-sim:thesis}
    cargo run -q -p cosim -- record --drive "$drive" --out "$tmp/drive"
    NAVD_SOAK_LOG="$tmp/drive/sensors.log"
    if [ -z "${NAVD_SOAK_CONFIG:-}" ]; then
        # demo.toml with the drive's IMU mounting and an absolute DBC path.
        python3 - "$root" "$tmp/drive/drive.toml" "$tmp/navd.toml" <<'PY'
import sys, tomllib, re
root, drive, out = sys.argv[1:4]
m = tomllib.load(open(drive, "rb"))["imu"]["to_vehicle"]
text = open(f"{root}/ecu/navd/config/demo.toml").read()
text = text.replace('"../../../dbc/data/navecu_sensors.dbc"', repr(f"{root}/dbc/data/navecu_sensors.dbc").replace("'", '"'))
rows = ", ".join("[" + ", ".join(repr(float(x)) for x in r) + "]" for r in m)
text, n = re.subn(r"^to_vehicle = .*$", f"to_vehicle = [{rows}]", text, count=1, flags=re.M)
assert n == 1, "no to_vehicle line in demo.toml"
open(out, "w").write(text)
PY
        NAVD_SOAK_CONFIG="$tmp/navd.toml"
    fi
fi
echo "soak: $hours h of driving time, seed $seed, drive $NAVD_SOAK_LOG, config ${NAVD_SOAK_CONFIG:-ecu/navd/config/demo.toml}"
NAVD_SOAK_HOURS=$hours NAVD_SOAK_SEED=$seed NAVD_SOAK_LOG=$NAVD_SOAK_LOG NAVD_SOAK_CONFIG=${NAVD_SOAK_CONFIG:-} \
    cargo test --release -p navd --test soak -- --ignored --nocapture --test-threads 1 soak_long
