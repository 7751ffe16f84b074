#!/usr/bin/env bash
# The packaged systemd unit starts navd on (v)CAN: packages the debug build of navd and hil as the Debian
# package (packaging/build-deb.sh, NAVD_DEB_PROFILE=debug), boots the QEMU guest with systemd as PID 1
# (tests/vcan/run.sh --systemd) and runs tests/vcan/unit-guest.sh there: dpkg -i, navd.service started
# by the postinst on vcan "can0" with the packaged configuration, its sandbox checked on the running
# process, the demo drive played in, the output frames and the journal checked.
#   tests/vcan/unit.sh [--allow-skip]        (tests/vcan/suite.sh runs it; about 4 min under TCG)
# Needs target/debug/navd and hil (suite.sh builds them: cargo build -p navd, and hil's vcan test build
# makes hil) and what run.sh needs.
set -euo pipefail
cd "$(dirname "$0")/../.."
target=${CARGO_TARGET_DIR:-$PWD/target}
case "$target" in /*) ;; *) target="$PWD/$target" ;; esac
out="$target/vcan-unit"
rm -rf "$out"; mkdir -p "$out"
deb=$(CARGO_TARGET_DIR="$target" NAVD_DEB_PROFILE=debug packaging/build-deb.sh amd64 "$out")
echo "== vcan unit: $(basename "$deb") from the debug build ($(stat -c %s "$deb") bytes)"
rc=0
tests/vcan/run.sh --systemd "$@" -- tests/vcan/unit-guest.sh "$deb" || rc=$?
rm -rf "$out"
exit "$rc"
