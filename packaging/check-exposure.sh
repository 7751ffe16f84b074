#!/usr/bin/env bash
# Fails when navd.service's sandbox gets weaker: `systemd-analyze security --offline=true` scores the unit
# file (no running systemd needed) from 0.0 (every restriction it knows is set) to 10.0 (none), and this
# script fails when the overall exposure rises above MAX_EXPOSURE, or when one of the restrictions the
# unit must keep (no capability at all, IP only to loopback, the kernel log and /proc hidden, no SUID/SGID
# files) shows as not set. Lower the figure here when the unit gets stricter (docs/deployment.md).
#   packaging/check-exposure.sh [UNIT_FILE]     (default packaging/navd.service; .ci/deb runs it)
# Needs systemd-analyze (Debian package systemd; measured with systemd 252).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
unit="${1:-$here/navd.service}"
# Exposure x 10, as systemd-analyze's --threshold takes it: 15 = 1.5 (it was 2.6 before issue #14).
MAX_EXPOSURE=15
command -v systemd-analyze >/dev/null || { echo "check-exposure: systemd-analyze not found (apt-get install systemd)" >&2; exit 2; }
out="$(mktemp)"; trap 'rm -f "$out"' EXIT
rc=0
systemd-analyze security --offline=true --threshold="$MAX_EXPOSURE" --no-pager "$unit" > "$out" 2>&1 || rc=$?
overall="$(grep -o 'Overall exposure level for [^:]*: [0-9.]*' "$out" | awk '{print $NF}' || true)"
[ -n "$overall" ] || { cat "$out"; echo "check-exposure: no overall exposure in systemd-analyze's output" >&2; exit 1; }
echo "systemd-analyze security --offline=true $(basename "$unit"): overall exposure $overall (limit $((MAX_EXPOSURE / 10)).$((MAX_EXPOSURE % 10)), $(systemd-analyze --version | head -1))"
fails=0
if [ "$rc" != 0 ]; then
  echo "FAIL  exposure $overall is above $((MAX_EXPOSURE / 10)).$((MAX_EXPOSURE % 10)) (systemd-analyze exit $rc); what is not set:"
  grep '✗' "$out" | sed 's/^/      /'
  fails=1
fi
# Each must show as set (a ✓ line): the restrictions this unit exists to keep.
for want in 'SystemCallFilter=~@privileged' 'SystemCallFilter=~@resources' 'AmbientCapabilities=' 'CapabilityBoundingSet=~CAP_NET_(BIND_SERVICE|BROADCAST|RAW)' 'CapabilityBoundingSet=~CAP_NET_ADMIN' \
            'ProtectKernelLogs=' 'RestrictSUIDSGID=' 'ProtectProc=' 'RemoveIPC=' 'NoNewPrivileges=' 'User=/DynamicUser=' \
            'RestrictAddressFamilies=~AF_PACKET' 'RestrictAddressFamilies=~AF_NETLINK'; do
  if ! grep -F "✓ $want " "$out" >/dev/null; then
    echo "FAIL  $want is not set: $(grep -F "$want " "$out" | sed 's/  */ /g')"
    fails=1
  fi
done
# IP: only loopback may be allowed.
grep -F 'IPAddressDeny=' "$out" | grep -q 'only localhost entries' \
  || { echo "FAIL  IPAddressDeny=: $(grep -F 'IPAddressDeny=' "$out" | sed 's/  */ /g')"; fails=1; }
[ "$fails" = 0 ] || exit 1
echo "ok: no capability, IP to loopback only, kernel logs, other processes and SUID/SGID restricted"
