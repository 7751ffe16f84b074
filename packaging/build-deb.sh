#!/usr/bin/env bash
# Builds the navd Debian package with dpkg-deb (no cargo-deb needed) from an already built release binary.
#   packaging/build-deb.sh amd64|arm64 [OUT_DIR]
# The binary is taken from $CARGO_TARGET_DIR (default: target/) at release/navd (amd64) or
# aarch64-unknown-linux-gnu/release/navd (arm64) - or from debug/ with NAVD_DEB_PROFILE=debug (a quick
# package for tests: tests/vcan/unit.sh; the binaries are stripped either way); build it first:
#   cargo build --release -p navd -p hil                                          # amd64
#   cargo build --release -p navd -p hil --target aarch64-unknown-linux-gnu       # arm64 (see .cargo/config.toml)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
arch="${1:?usage: build-deb.sh amd64|arm64 [OUT_DIR]}"
out="${2:-$root/target-deb}"
tdir="${CARGO_TARGET_DIR:-$root/target}"
profile="${NAVD_DEB_PROFILE:-release}"
case "$profile" in release|debug) ;; *) echo "NAVD_DEB_PROFILE must be release or debug, not $profile" >&2; exit 2 ;; esac
case "$arch" in
  amd64) bin="$tdir/$profile/navd"; strip=strip ;;
  arm64) bin="$tdir/aarch64-unknown-linux-gnu/$profile/navd"; strip=aarch64-linux-gnu-strip ;;
  *) echo "unknown arch $arch" >&2; exit 2 ;;
esac
[ -x "$bin" ] || { echo "no binary at $bin: build it first (see the header of this script)" >&2; exit 1; }
# hil (bench tools: record, replay, latency, busload) ships beside navd: build it with -p hil.
hil_bin="$(dirname "$bin")/hil"
[ -x "$hil_bin" ] || { echo "no hil binary at $hil_bin: build it with cargo build --release -p navd -p hil" >&2; exit 1; }
version="$(sed -n 's/^version = "\(.*\)"/\1/p' "$root/Cargo.toml" | head -1)"
pkg="$(mktemp -d)"; trap 'rm -rf "$pkg"' EXIT; chmod 0755 "$pkg"

install -D -m 0755 "$bin" "$pkg/usr/bin/navd"
"$strip" --strip-all "$pkg/usr/bin/navd"
install -D -m 0755 "$hil_bin" "$pkg/usr/bin/hil"
"$strip" --strip-all "$pkg/usr/bin/hil"
install -D -m 0644 "$here/navd.service" "$pkg/lib/systemd/system/navd.service"
install -D -m 0644 "$here/navd.toml" "$pkg/etc/navd/navd.toml"
install -D -m 0644 "$root/dbc/data/navecu_sensors.dbc" "$pkg/usr/share/navd/dbc/navecu_sensors.dbc"
install -D -m 0644 "$root/dbc/data/navecu_output.dbc" "$pkg/usr/share/navd/dbc/navecu_output.dbc"
install -D -m 0644 "$root/ecu/navd/config/rav4.toml" "$pkg/usr/share/navd/examples/rav4.toml"
for d in field-guide.md deployment.md; do
  [ -f "$root/docs/$d" ] && install -D -m 0644 "$root/docs/$d" "$pkg/usr/share/doc/navd/$d"
done
install -d -m 0755 "$pkg/DEBIAN"
for s in postinst prerm postrm; do install -m 0755 "$here/debian/$s" "$pkg/DEBIAN/$s"; done
install -m 0644 "$here/debian/conffiles" "$pkg/DEBIAN/conffiles"
size_kb="$(du -sk --exclude=DEBIAN "$pkg" | cut -f1)"
cat > "$pkg/DEBIAN/control" <<CTRL
Package: navd
Version: $version
Architecture: $arch
Maintainer: navecu developers <navecu@localhost>
Depends: libc6 (>= 2.35), passwd | adduser
Section: misc
Priority: optional
Installed-Size: $size_kb
Homepage: file:///usr/share/doc/navd/field-guide.md
Description: navigation ECU service: IMU + wheels + GNSS + magnetometer fused from CAN
 navd reads the vehicle's CAN buses (SocketCAN or cannelloni), runs a navigation filter
 and sends position, velocity, heading, distance and status frames (navecu_output.dbc).
 hil, the bench tools (record, replay, latency, bus load), is included.
CTRL
mkdir -p "$out"
deb="$out/navd_${version}_${arch}.deb"
dpkg-deb --root-owner-group -Zxz --build "$pkg" "$deb" >/dev/null
echo "$deb"
