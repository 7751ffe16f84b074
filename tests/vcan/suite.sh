#!/usr/bin/env bash
# Builds the vcan test suite on this host and runs it against real vcan interfaces (natively, or in a QEMU
# guest through tests/vcan/run.sh). Extra arguments go to run.sh (e.g. --allow-skip).
#   tests/vcan/suite.sh [--allow-skip]
set -euo pipefail
cd "$(dirname "$0")/../.."
target=${CARGO_TARGET_DIR:-target}
echo "== vcan suite: building test binaries"
bins=$(cargo test -p navd --test vcan --no-run --message-format=json 2>/dev/null \
  | python3 -c 'import json,sys
for l in sys.stdin:
    try: m=json.loads(l)
    except Exception: continue
    if m.get("reason")=="compiler-artifact" and m.get("executable") and m["target"]["kind"]==["test"]: print(m["executable"])')
[ -n "$bins" ] || { echo "vcan suite: no test binary was built" >&2; exit 1; }
status=0
for b in $bins; do
  echo "== vcan suite: $b"
  tests/vcan/run.sh "$@" -- "$b" --ignored --test-threads=1 || status=$?
done
if [ "$status" = 0 ]; then echo "== vcan suite: passed"; else echo "######## VCAN SUITE FAILED (status $status) ########"; fi
exit "$status"
