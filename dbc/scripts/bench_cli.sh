#!/usr/bin/env bash
# End to end: CPU time (user + sys, GNU time) of `dbc decode` against `cantools decode --no-strict` (cantools
# 45.1) on the RAV4 log of ../shared concatenated ten times (1,354,680 lines), both written to /dev/null,
# start-up and DBC loading included. Each run times the two commands back to back, so a ratio compares
# programs under the same machine load; the median of the runs' ratios is the figure in dbc/README.md.
# A second baseline is `cantools decode --single-line --no-decode-choices`, whose output is closest to ours.
#
# Usage: dbc/scripts/bench_cli.sh [SHARED_DIR] [RUNS]     (default ../shared beside the checkout, 3 runs)
# Needs: cargo build --release -p dbc-cli (or DBC_BIN=path), python3 with cantools 45.1, /usr/bin/time.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
shared="${1:-$root/../shared}"
runs="${2:-3}"
bin="${DBC_BIN:-${CARGO_TARGET_DIR:-$root/target}/release/dbc}"
if [ ! -d "$shared" ]; then
  echo "SKIPPED: bench_cli.sh: $shared not found, nothing measured" >&2
  exit 0
fi
[ -x "$bin" ] || { echo "no dbc binary at $bin: cargo build --release -p dbc-cli" >&2; exit 1; }
[ -x /usr/bin/time ] || { echo "needs GNU time at /usr/bin/time (apt-get install time)" >&2; exit 1; }
dbc_file="$shared/dbc/opendbc/toyota_2017.dbc"
one="$shared/drives/comma2k19-rav4-seg40/vehicle_can.log"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
log="$tmp/rav4x10.log"
for _ in 1 2 3 4 5 6 7 8 9 10; do cat "$one"; done > "$log"
echo "log: $(wc -l < "$log") lines ($(stat -c %s "$log") bytes), DBC $dbc_file, binary $bin"

# cpu CMD... < input: prints user+sys seconds of CMD (its own stdout to /dev/null, its stderr dropped).
cpu() { /usr/bin/time -f "TIME %U %S" -o "$tmp/time" "$@" >/dev/null 2>/dev/null; awk '/^TIME/ {printf "%.2f", $2 + $3}' "$tmp/time"; }

ratios=(); ratios_sl=()
for r in $(seq "$runs"); do
  ours="$(cpu "$bin" decode --dbc "$dbc_file" "$log")"
  theirs="$(cpu python3 -m cantools decode --no-strict "$dbc_file" < "$log")"
  theirs_sl="$(cpu python3 -m cantools decode --no-strict --single-line --no-decode-choices "$dbc_file" < "$log")"
  ratio="$(awk -v a="$theirs" -v b="$ours" 'BEGIN {printf "%.0f", a / b}')"
  ratio_sl="$(awk -v a="$theirs_sl" -v b="$ours" 'BEGIN {printf "%.0f", a / b}')"
  ratios+=("$ratio"); ratios_sl+=("$ratio_sl")
  echo "run $r: dbc decode $ours s, cantools decode --no-strict $theirs s (${ratio}x), --single-line --no-decode-choices $theirs_sl s (${ratio_sl}x)"
done
median() { printf '%s\n' "$@" | sort -n | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}'; }
echo "RATIO (median of $runs runs, CPU user+sys): cantools decode --no-strict / dbc decode = $(median "${ratios[@]}")x;" \
  "cantools decode --no-strict --single-line --no-decode-choices / dbc decode = $(median "${ratios_sl[@]}")x"
