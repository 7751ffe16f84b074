#!/usr/bin/env bash
# Resource figures for docs/deployment.md: stripped binary sizes (x86_64, aarch64), peak RSS of `navd replay`
# natively and under qemu-aarch64-static, and guest instructions per second of driving at 100 Hz IMU:
# x86_64 counted by valgrind --tool=callgrind, aarch64 by qemu's own log (-d in_asm,exec,nochain, summed by
# packaging/qemu-insn-count.awk, since Debian's qemu ships no TCG plugins such as libinsn.so).
# Per second of driving = (replay of the 10 s embedded demo - replay of an empty log) / 10 s, so start-up and
# DBC parsing are not counted. Needs release builds of both (see docs/deployment.md):
#   cargo build --release -p navd -p dbc-cli && cargo build --release -p navd -p dbc-cli --target aarch64-unknown-linux-gnu
# Needs: valgrind, qemu-user-static, binutils, gcc-aarch64-linux-gnu (for aarch64-linux-gnu-strip), GNU time (/usr/bin/time).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
tdir="${CARGO_TARGET_DIR:-$root/target}"
X="$tdir/release"; A="$tdir/aarch64-unknown-linux-gnu/release"
q=(qemu-aarch64-static -L /usr/aarch64-linux-gnu)
w="$(mktemp -d)"; trap 'rm -rf "$w"' EXIT
: > "$w/empty.log"
demo_s=10   # the embedded demo drive: 10.0 s, IMU at 100 Hz (navd replay prints "10.0 s of log", imu 1000 samples)

echo "## binary size (stripped, bytes)"
echo "| binary | x86_64 | aarch64 |"; echo "|---|---|---|"
for b in navd dbc; do
  cp "$X/$b" "$w/$b.x"; strip --strip-all "$w/$b.x"
  cp "$A/$b" "$w/$b.a"; aarch64-linux-gnu-strip --strip-all "$w/$b.a"
  echo "| $b | $(stat -c %s "$w/$b.x") | $(stat -c %s "$w/$b.a") |"
done

rss() { /usr/bin/time -f %M "$@" 2>&1 >/dev/null | tail -1; }
echo; echo "## peak RSS of navd replay (embedded demo), KiB"
echo "| run | peak RSS |"; echo "|---|---|"
echo "| x86_64 native | $(rss "$X/navd" replay) |"
echo "| aarch64 under qemu-aarch64-static (includes qemu itself) | $(rss "${q[@]}" "$A/navd" replay) |"
echo "| qemu-aarch64-static baseline: navd --version | $(rss "${q[@]}" "$A/navd" --version) |"

cg() { valgrind --tool=callgrind --callgrind-out-file="$w/cg.out" "$@" 2>&1 >/dev/null | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'; }
qi() { "${q[@]}" -d in_asm,exec,nochain "$@" 2>&1 >/dev/null | awk -f "$here/qemu-insn-count.awk"; }
x_full=$(cg "$X/navd" replay); x_empty=$(cg "$X/navd" replay --drive "$w/empty.log")
a_full=$(qi "$A/navd" replay); a_empty=$(qi "$A/navd" replay --drive "$w/empty.log")
x_ps=$(( (x_full - x_empty) / demo_s )); a_ps=$(( (a_full - a_empty) / demo_s ))
echo; echo "## instructions, navd replay (embedded demo, default estimator fusion-ekf, IMU 100 Hz)"
echo "| | x86_64 (callgrind) | aarch64 (qemu -d exec) | aarch64 / x86_64 |"; echo "|---|---|---|---|"
echo "| demo replay, total | $x_full | $a_full | $(awk "BEGIN{printf \"%.3f\", $a_full/$x_full}") |"
echo "| empty log (start-up, DBC parse) | $x_empty | $a_empty | $(awk "BEGIN{printf \"%.3f\", $a_empty/$x_empty}") |"
echo "| per second of driving | $x_ps | $a_ps | $(awk "BEGIN{printf \"%.3f\", $a_ps/$x_ps}") |"
