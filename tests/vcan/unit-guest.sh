#!/usr/bin/env bash
# The guest side of tests/vcan/unit.sh: runs as root in the QEMU guest booted by `tests/vcan/run.sh
# --systemd` (systemd as PID 1, a throwaway overlay root). Installs the navd package, lets its postinst
# start navd.service - the packaged unit, unchanged - on a vcan interface named can0 (what the packaged
# /etc/navd/navd.toml reads and writes), plays the demo drive into can0 and checks what the unit did.
#   tests/vcan/unit-guest.sh NAVD_DEB
set -euo pipefail
deb=$(realpath "${1:?usage: $0 NAVD_DEB}")
cd "$(dirname "$0")/../.."
[ "$(cat /proc/1/comm)" = systemd ] || { echo "unit-guest.sh: PID 1 is $(cat /proc/1/comm), not systemd: run it through tests/vcan/run.sh --systemd" >&2; exit 2; }
w=$(mktemp -d /tmp/vcan-unit.XXXXXX)
fails=0; passes=0
check() { # check DESCRIPTION COMMAND...
  local what="$1"; shift
  if "$@" > "$w/check.log" 2>&1; then passes=$((passes + 1)); echo "ok    $what"
  else fails=$((fails + 1)); echo "FAIL  $what"; sed 's/^/      /' "$w/check.log"; fi
}
echo "== navd.service under $(systemctl --version | head -1) on kernel $(uname -r)"
ip link add dev can0 type vcan && ip link set can0 up
candump -L can0 > "$w/can0.log" 2>&1 &
dump=$!

# dpkg -i: postinst creates user navd, enables the unit and (systemd running) restarts it; the start job of
# a Type=notify unit completes only when navd sends READY=1, after its buses are open.
check "dpkg -i $(basename "$deb") starts navd.service (postinst)" dpkg -i "$deb"
show() { systemctl show navd.service -p "$1" --value; }
check "navd.service is active (running), READY=1 received, no restart" \
  sh -c "[ '$(show ActiveState)/$(show SubState)' = active/running ] && [ '$(show NRestarts)' = 0 ] && [ '$(show Type)' = notify ]"
pid=$(show MainPID)
cp "/proc/$pid/status" "$w/navd.status" 2>/dev/null || true
navd_uid=$(id -u navd); dialout_gid=$(getent group dialout | cut -d: -f3)
caps() { # the navd process: user navd, no capability in any set, no_new_privs, seccomp filter, dialout
  grep -q "^Uid:[[:space:]]*$navd_uid[[:space:]]" "$w/navd.status" \
    && [ "$(grep -c '^Cap\(Inh\|Prm\|Eff\|Bnd\|Amb\):[[:space:]]*0000000000000000$' "$w/navd.status")" = 5 ] \
    && grep -q '^NoNewPrivs:[[:space:]]*1$' "$w/navd.status" && grep -q '^Seccomp:[[:space:]]*2$' "$w/navd.status" \
    && grep -q "^Groups:.*\b$dialout_gid\b" "$w/navd.status" || { grep -E '^(Uid|Groups|Cap|NoNewPrivs|Seccomp)' "$w/navd.status"; false; }
}
check "navd (pid $pid) runs as user navd + dialout, all capability sets empty, NoNewPrivs, seccomp" caps

# IPAddressDeny=any + IPAddressAllow=localhost act on the unit's cgroup: a probe moved into it may reach
# 127.0.0.1 but not 192.0.2.1, an address of this guest's loopback device that root outside reaches.
ip addr add 192.0.2.1/32 dev lo
udp='import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
try:
    s.sendto(b"x", (sys.argv[1], 9)); print("sent")
except OSError as e:
    print("refused", e.errno)'
cg="/sys/fs/cgroup$(cut -d: -f3 "/proc/$pid/cgroup")"
outside=$(python3 -c "$udp" 192.0.2.1)
inside_lo=$(sh -c 'echo $$ > "$1/cgroup.procs" && exec python3 -c "$2" 127.0.0.1' sh "$cg" "$udp")
inside=$(sh -c 'echo $$ > "$1/cgroup.procs" && exec python3 -c "$2" 192.0.2.1' sh "$cg" "$udp")
check "IPAddressDeny: in navd's cgroup UDP to 127.0.0.1 $inside_lo, to 192.0.2.1 $inside (outside: $outside)" \
  sh -c "[ '$inside_lo' = sent ] && [ '$inside' = 'refused 1' ] && [ '$outside' = sent ]"

canplayer -I dbc/data/demo_drive.log can0=can1
sleep 1
check "systemctl stop navd" systemctl stop navd.service
sleep 0.3; kill -INT "$dump" 2>/dev/null || true; wait "$dump" 2>/dev/null || true
journalctl -u navd.service -o cat --no-pager > "$w/journal.txt" 2>&1 || true
demo_frames=$(grep -c '^(' dbc/data/demo_drive.log)
out_frames=$(grep -c ' can0 40[0-8]#' "$w/can0.log" || true)
stopped() { # the JSON journal line of `navd stopped`: every demo frame received, the output frames sent
  python3 - "$w/journal.txt" "$demo_frames" "$out_frames" <<'PY'
import json, sys
path, demo, seen = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
lines = [json.loads(l) for l in open(path) if l.startswith("{")]
running = [l for l in lines if l.get("fields", {}).get("message") == "navd running"]
stop = [l["fields"] for l in lines if l.get("fields", {}).get("message") == "navd stopped"]
assert running, "no 'navd running' line in the journal"
assert stop, "no 'navd stopped' line in the journal"
f = stop[-1]
print("navd stopped:", {k: f.get(k) for k in ("frames", "decode_errors", "frames_sent", "send_errors", "input_errors")})
assert f["frames"] >= demo, f"received {f['frames']} frames < {demo} of the demo drive"
assert f["send_errors"] == 0 and f["frames_sent"] >= 500, f
assert f["frames_sent"] == seen, f"candump saw {seen} NAV_* frames, navd sent {f['frames_sent']}"
PY
}
# SystemCallErrorNumber=EPERM: a system call the filter denies would fail with EPERM instead of killing
# navd; nothing navd logged may say so.
check "journal: no 'Operation not permitted' (os error 1) from navd" sh -c "! grep -i -e 'operation not permitted' -e 'os error 1)' '$w/journal.txt'"
check "journal (JSON): navd running, then stopped having received the $demo_frames demo frames and sent the $out_frames NAV_* frames candump saw on can0" stopped
state() { [ "$(stat -c '%U %a' /var/lib/navd/state.json)" = "navd 600" ] && grep -q total_distance_m /var/lib/navd/state.json; }
check "state written: /var/lib/navd/state.json, owner navd, mode 600 (UMask=0077)" state
if [ "$fails" != 0 ]; then echo "---- journal of navd.service"; tail -20 "$w/journal.txt"; fi
echo "== navd.service in the guest: $passes passed, $fails failed"
[ "$fails" = 0 ]
