#!/usr/bin/env bash
# SocketCAN without capabilities: proves on the running kernel that an unprivileged process (uid 65534, no
# supplementary groups, every capability set empty - effective, permitted, inheritable, ambient, bounding -
# and no_new_privs, made with util-linux `setpriv`) can open a CAN_RAW socket, bind it to vcan0, send and
# receive, and that navd itself runs that way on vcan0 -> vcan1. This is why navd.service grants no
# capability (packaging/navd.service, docs/deployment.md).
#
#   tests/vcan/unprivileged.sh NAVD_BINARY
#
# Run as root where vcan0 and vcan1 are up: tests/vcan/suite.sh runs it through tests/vcan/run.sh (natively
# or in the QEMU guest). Checks, each printed as ok/FAIL:
#  1. the dropped process really has no capability (/proc/self/status) and the control: it is refused a raw
#     IP socket (socket(AF_INET, SOCK_RAW) needs CAP_NET_RAW), which root in the same place gets;
#  2. CAN_RAW through Python's socket module: socket, bind to vcan0, send on one socket, receive on another;
#  3. CAN_RAW through can-utils: unprivileged cansend -> unprivileged candump;
#  4. navd run, unprivileged, with the demo inputs played into vcan0 by an unprivileged canplayer: navd's
#     own process has no capability, it decodes every demo frame and its output frames reach vcan1.
set -euo pipefail
navd=$(realpath "${1:?usage: $0 NAVD_BINARY}")
cd "$(dirname "$0")/../.."
[ "$(id -u)" = 0 ] || { echo "unprivileged.sh: run as root (it drops to uid 65534 itself)" >&2; exit 2; }
uid=65534
drop=(setpriv --reuid=$uid --regid=$uid --clear-groups --inh-caps=-all --ambient-caps=-all --bounding-set=-all --no-new-privs --)
w=$(mktemp -d /tmp/vcan-unpriv.XXXXXX)
chmod 0777 "$w"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$w"; }
trap cleanup EXIT
fails=0; passes=0
ok() { passes=$((passes + 1)); echo "ok    $*"; }
fail() { fails=$((fails + 1)); echo "FAIL  $*"; }
caps_zero() { # caps_zero STATUS_FILE: every Cap* line is zero and Uid is 65534
  grep -q "^Uid:[[:space:]]*$uid[[:space:]]" "$1" \
    && [ "$(grep -c '^Cap\(Inh\|Prm\|Eff\|Bnd\|Amb\):[[:space:]]*0000000000000000$' "$1")" = 5 ] \
    && grep -q '^NoNewPrivs:[[:space:]]*1$' "$1"
}
echo "== unprivileged SocketCAN on kernel $(uname -r) ($(uname -m))"

# 1. No capability, and the control that shows it matters.
"${drop[@]}" cat /proc/self/status > "$w/self.status"
if caps_zero "$w/self.status"; then ok "setpriv process: uid $uid, CapInh/Prm/Eff/Bnd/Amb all 0, NoNewPrivs 1"
else fail "setpriv process still has privileges:"; grep -E '^(Uid|Cap|NoNewPrivs)' "$w/self.status"; fi
raw_ip='import socket
try:
    socket.socket(socket.AF_INET, socket.SOCK_RAW, socket.IPPROTO_ICMP).close(); print("allowed")
except PermissionError as e:
    print("refused", e.errno)'
root_raw=$(python3 -c "$raw_ip"); user_raw=$("${drop[@]}" python3 -c "$raw_ip")
if [ "$root_raw" = allowed ] && [ "$user_raw" = "refused 1" ]; then
  ok "control: raw IP socket allowed to root, refused (EPERM) to the unprivileged process"
else fail "control: raw IP socket: root $root_raw, unprivileged $user_raw"; fi

# 2. CAN_RAW socket, bind, send, receive (Python's socket module, AF_CAN).
can_py='import socket, struct, sys
rx = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW); rx.bind(("vcan0",)); rx.settimeout(5.0)
tx = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW); tx.bind(("vcan0",))
frame = struct.pack("=IB3x8s", 0x123, 4, bytes([0xde, 0xad, 0xbe, 0xef]))
tx.send(frame)
got = rx.recv(16)
can_id, dlc, data = struct.unpack("=IB3x8s", got)
print("id=%03x dlc=%d data=%s" % (can_id, dlc, data[:dlc].hex()))'
py_out=$("${drop[@]}" python3 -c "$can_py" 2>&1) || true
if [ "$py_out" = "id=123 dlc=4 data=deadbeef" ]; then ok "CAN_RAW (Python): socket, bind vcan0, send and receive 123#DEADBEEF unprivileged"
else fail "CAN_RAW (Python) unprivileged: $py_out"; fi

# 3. can-utils, both ends unprivileged.
# candump may take a while to open its socket in an emulated guest: send the first frame until it shows
# (at most 20 s), then the second once.
"${drop[@]}" candump -L vcan0 > "$w/dump.log" 2> "$w/dump.err" &
pids+=($!); dump=$!
for _ in $(seq 100); do
  "${drop[@]}" cansend vcan0 123#DEADBEEF || break
  sleep 0.2; grep -q ' vcan0 123#DEADBEEF$' "$w/dump.log" && break
done
"${drop[@]}" cansend vcan0 1ABCDEF0#0102030405060708 || true
for _ in $(seq 50); do grep -q ' vcan0 1ABCDEF0#' "$w/dump.log" && break; sleep 0.1; done
kill "$dump" 2>/dev/null || true
if grep -q ' vcan0 123#DEADBEEF$' "$w/dump.log" && grep -q ' vcan0 1ABCDEF0#0102030405060708$' "$w/dump.log"; then
  ok "CAN_RAW (can-utils): unprivileged cansend -> unprivileged candump, standard and extended id"
else fail "can-utils unprivileged: candump got '$(cat "$w/dump.log")' $(cat "$w/dump.err")"; fi

# 4. navd, unprivileged, vcan0 -> vcan1.
body=$(sed -n '/^\[inputs.imu\]/,$p' ecu/navd/config/demo.toml)
cat > "$w/navd.toml" <<EOF
[[bus]]
name = "sensor"
dbc = ["$PWD/dbc/data/navecu_sensors.dbc"]
transport = { kind = "socketcan", iface = "vcan0" }

[[bus]]
name = "out"
dbc = ["$PWD/dbc/data/navecu_output.dbc"]
transport = { kind = "socketcan", iface = "vcan1" }

[output]
bus = "out"
rate_hz = 10.0

$body
EOF
"${drop[@]}" candump -L vcan1 > "$w/out.log" 2>&1 &
pids+=($!)
"${drop[@]}" "$navd" run --config "$w/navd.toml" 2> "$w/navd.stderr" &
navd_pid=$!; pids+=($navd_pid)
for _ in $(seq 600); do grep -q "navd running" "$w/navd.stderr" 2>/dev/null && break; sleep 0.1; done
if ! grep -q "navd running" "$w/navd.stderr"; then
  fail "unprivileged navd did not start:"; sed 's/^/      /' "$w/navd.stderr"
else
  cp "/proc/$navd_pid/status" "$w/navd.status"
  if caps_zero "$w/navd.status"; then ok "navd running as uid $uid with no capability (its /proc/PID/status)"
  else fail "navd process privileges:"; grep -E '^(Uid|Cap|NoNewPrivs)' "$w/navd.status"; fi
  "${drop[@]}" canplayer -I dbc/data/demo_drive.log vcan0=can1 || fail "unprivileged canplayer failed"
  sleep 1
  kill -TERM "$navd_pid"; navd_rc=0; wait "$navd_pid" || navd_rc=$?
  sleep 0.3
  demo_frames=$(grep -c '^(' dbc/data/demo_drive.log)
  out_frames=$(grep -c ' vcan1 40[0-8]#' "$w/out.log" || true)
  stop=$(grep 'navd stopped' "$w/navd.stderr" || true)
  field() { sed -n "s/.* $1=\([0-9]*\) .*/\1/p" <<< "$stop"; }
  # navd also reads its output bus, where vcan loops the frames it sends back to its receiving socket: it
  # counts the demo drive plus its own output, less the looped frames still unread at shutdown.
  received=$(field frames); sent=$(field frames_sent)
  if [ "$navd_rc" = 0 ] && [ "$received" -ge "$demo_frames" ] && [ "$received" -le $((demo_frames + sent)) ] \
     && [ "$(field unknown_id)" = 0 ] && [ "$(field decode_errors)" = 0 ] && [ "$(field send_errors)" = 0 ] \
     && [ "$out_frames" = "$sent" ] && [ "$out_frames" -ge 500 ]; then
    ok "unprivileged navd: received $received frames (the $demo_frames of the demo drive on vcan0 + its own output looped back on vcan1), sent $out_frames NAV_* frames (0x400-0x408) that candump saw on vcan1, no unknown id, decode or send error, exit 0"
  else
    fail "unprivileged navd: exit $navd_rc, $out_frames NAV_* frames on vcan1 (want >= 500), log:"
    tail -3 "$w/navd.stderr" | sed 's/^/      /'
  fi
fi
echo "== unprivileged SocketCAN on $(uname -r): $passes passed, $fails failed"
[ "$fails" = 0 ]
