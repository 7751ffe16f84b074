#!/usr/bin/env bash
# Builds the vcan test suites on this host (navd's ecu/navd/tests/vcan.rs and the hil tools'
# hil/tests/vcan.rs) and runs them against real vcan interfaces (natively, or in a QEMU guest through
# tests/vcan/run.sh). Extra arguments go to run.sh (e.g. --allow-skip).
#   tests/vcan/suite.sh [--allow-skip]
# For the cannelloni bridge test a navd with the cannelloni UDP transport runs here on the host
# (127.0.0.1:20000, its peer the bridge at 127.0.0.1:20001, forwarded into the guest); after the run its
# log must show that it received every frame of the demo drive.
# tests/vcan/unprivileged.sh then proves CAN_RAW and navd work with no capability at all (uid 65534, every
# capability set empty), and tests/vcan/unit.sh boots systemd in the guest and starts the packaged
# navd.service on vcan.
# VCAN_OUT_DIR=DIR keeps what the tests write to $VCAN_OUT (the hil latency figure and JSON).
set -euo pipefail
cd "$(dirname "$0")/../.."
target=${CARGO_TARGET_DIR:-target}
echo "== vcan suite: building test binaries"
test_bins() { # test_bins PACKAGE: the vcan test executable of PACKAGE
  cargo test -p "$1" --test vcan --no-run --message-format=json 2>/dev/null \
  | python3 -c 'import json,sys
for l in sys.stdin:
    try: m=json.loads(l)
    except Exception: continue
    if m.get("reason")=="compiler-artifact" and m.get("executable") and m["target"]["kind"]==["test"]: print(m["executable"])'
}
navd_bins=$(test_bins navd)
hil_bins=$(test_bins hil)
cargo build -q -p navd
[ -n "$navd_bins" ] && [ -n "$hil_bins" ] || { echo "vcan suite: a test binary was not built" >&2; exit 1; }
navd="$target/debug/navd"
[ -x "$navd" ] || { echo "vcan suite: $navd not built" >&2; exit 1; }

status=0
for b in $navd_bins; do
  echo "== vcan suite: $b"
  tests/vcan/run.sh "$@" -- "$b" --ignored --test-threads=1 --nocapture || status=$?
done

echo "== vcan suite: tests/vcan/unprivileged.sh (CAN_RAW and navd without capabilities)"
tests/vcan/run.sh "$@" -- tests/vcan/unprivileged.sh "$navd" || status=$?

# The host side of the cannelloni test: navd on UDP with the demo inputs, output back to the bridge.
w=$(mktemp -d /tmp/vcan-suite.XXXXXX)
host_navd=""
cleanup() { [ -n "$host_navd" ] && kill "$host_navd" 2>/dev/null; rm -rf "$w"; }
trap cleanup EXIT
body=$(sed -n '/^\[inputs.imu\]/,$p' ecu/navd/config/demo.toml)
cat > "$w/navd.toml" <<EOF
[[bus]]
name = "sensor"
dbc = ["$PWD/dbc/data/navecu_sensors.dbc", "$PWD/dbc/data/navecu_output.dbc"]
transport = { kind = "cannelloni", bind = "127.0.0.1:20000", peer = "127.0.0.1:20001" }

[output]
bus = "sensor"
rate_hz = 10.0

$body
EOF
"$navd" run --config "$w/navd.toml" 2> "$w/navd.stderr" &
host_navd=$!
for _ in $(seq 100); do grep -q "navd running" "$w/navd.stderr" 2>/dev/null && break; sleep 0.1; done
grep -q "navd running" "$w/navd.stderr" || { cat "$w/navd.stderr"; echo "vcan suite: host navd did not start" >&2; exit 1; }
echo "== vcan suite: host navd (cannelloni on 127.0.0.1:20000) pid $host_navd"

for b in $hil_bins; do
  echo "== vcan suite: $b"
  hs=0
  VCAN_HOST_UDP=20000,20001 tests/vcan/run.sh "$@" -- "$b" --ignored --test-threads=1 --nocapture || hs=$?
  [ "$hs" = 0 ] || status=$hs
done
kill -TERM "$host_navd"; wait "$host_navd" || true; host_navd=""
demo_frames=$(grep -c '^(' dbc/data/demo_drive.log)
if [ "$status" = 0 ]; then
  # The test ran (or the runner skipped it loudly, which --allow-skip accepts).
  if grep -q "frames=$demo_frames " "$w/navd.stderr"; then
    echo "ok    host navd received all $demo_frames demo frames over cannelloni: $(grep 'navd stopped' "$w/navd.stderr" | sed 's/.*navd stopped//')"
  elif grep -q "frames=0 " "$w/navd.stderr" && [[ " $* " == *" --allow-skip "* ]]; then
    echo "note: host navd received nothing (vcan suite skipped)"
  else
    echo "FAIL  host navd did not receive the $demo_frames demo frames:"; tail -3 "$w/navd.stderr"; status=1
  fi
fi
echo "== vcan suite: tests/vcan/unit.sh (the packaged navd.service under systemd in the guest)"
tests/vcan/unit.sh "$@" || status=$?
if [ "$status" = 0 ]; then echo "== vcan suite: passed"; else echo "######## VCAN SUITE FAILED (status $status) ########"; fi
exit "$status"
