#!/usr/bin/env bash
# Runs a command against real SocketCAN vcan interfaces (vcan0, vcan1).
#
#   tests/vcan/run.sh [--allow-skip] -- COMMAND [ARGS...]
#
# Natively when this kernel can create vcan interfaces (a real Linux host with the vcan module, as root);
# otherwise inside a Debian kernel booted under QEMU software emulation (TCG): a busybox initramfs loads the
# CAN and 9p modules, creates vcan0 and vcan1, mounts this host's root read-only over 9p, and runs COMMAND
# chrooted into it, so the guest runs the host's own build and can-utils. COMMAND's exit status is returned.
#
# VCAN_HOST_UDP="HOSTPORT,BRIDGEPORT" (tests/vcan/suite.sh sets it): a UDP peer (navd's cannelloni transport)
# listens on the host's 127.0.0.1:HOSTPORT and expects a bridge at 127.0.0.1:BRIDGEPORT. The command gets
# VCAN_CANNELLONI="bridge bind,bridge peer": natively both on loopback; in the guest, QEMU user networking
# reaches the host at 10.0.2.2 and forwards the host's 127.0.0.1:BRIDGEPORT to the guest's BRIDGEPORT.
#
# --systemd: always in the QEMU guest (never natively: the command may install packages), and the guest
# boots the host's systemd as PID 1 on a writable overlay of the host root (a tmpfs over the read-only 9p
# mount, discarded at power-off), with vcan0 and vcan1 made before; COMMAND runs as root in the booted
# system as the oneshot unit vcan-run.service (systemd --unit=vcan-run.service: sysinit and basic target
# first, no getty, no multi-user), so it can `dpkg -i` and `systemctl start` units (tests/vcan/unit.sh).
#
# When neither is possible the script says why, loudly, and exits 3 - or 0 with --allow-skip.
# Needs (Debian): qemu-system-x86 linux-image-amd64 busybox-static can-utils cpio, and systemd for --systemd
# (.ci/run installs them).
set -euo pipefail

allow_skip=0
systemd=0
while [ $# -gt 0 ]; do
  case "$1" in
    --allow-skip) allow_skip=1; shift ;;
    --systemd) systemd=1; shift ;;
    --) shift; break ;;
    *) break ;;
  esac
done
[ $# -gt 0 ] || { echo "usage: $0 [--allow-skip] [--systemd] -- COMMAND [ARGS...]" >&2; exit 2; }

skip() {
  echo "######## VCAN SUITE DID NOT RUN: $* ########" >&2
  if [ "$allow_skip" = 1 ]; then exit 0; fi
  exit 3
}

timeout_s=${VCAN_TIMEOUT_S:-900}
workdir=$(mktemp -d /tmp/vcan-run.XXXXXX)
trap 'rm -rf "$workdir"' EXIT

# --- native: the host kernel has vcan -------------------------------------------------------------
if [ "$systemd" = 0 ] && ip link add dev vcanprobe0 type vcan 2>/dev/null; then
  ip link del dev vcanprobe0
  echo "== vcan: native on $(uname -r)"
  for i in vcan0 vcan1; do
    ip link show "$i" >/dev/null 2>&1 || ip link add dev "$i" type vcan
    ip link set "$i" up
  done
  export VCAN_KERNEL="native $(uname -r)"
  if [ -n "${VCAN_HOST_UDP:-}" ]; then
    export VCAN_CANNELLONI="127.0.0.1:${VCAN_HOST_UDP#*,},127.0.0.1:${VCAN_HOST_UDP%,*}"
  fi
  exec "$@"
fi

# --- emulated: Debian kernel under QEMU TCG --------------------------------------------------------
command -v qemu-system-x86_64 >/dev/null || skip "no native vcan and qemu-system-x86_64 is not installed (apt-get install qemu-system-x86)"
kernel=$(ls -1 /boot/vmlinuz-* 2>/dev/null | sort -V | tail -n 1 || true)
[ -n "$kernel" ] || skip "no native vcan and no Debian kernel in /boot (apt-get install linux-image-amd64)"
kver=${kernel#/boot/vmlinuz-}
moddir=/lib/modules/$kver/kernel
[ -d "$moddir" ] || skip "kernel $kver has no modules in $moddir"
busybox=$(command -v busybox || true)
[ -n "$busybox" ] && file "$busybox" 2>/dev/null | grep -q -i "static" || busybox=/bin/busybox
[ -x "$busybox" ] || skip "busybox-static is not installed"
command -v cpio >/dev/null || skip "cpio is not installed"
[ "$systemd" = 0 ] || [ -x /lib/systemd/systemd ] || skip "--systemd: this host has no /lib/systemd/systemd to boot (apt-get install systemd)"

# Module load order that works (dependencies first).
mods="virtio/virtio_ring virtio/virtio virtio/virtio_pci_modern_dev virtio/virtio_pci_legacy_dev virtio/virtio_pci
      failover net_failover virtio_net netfs fscache 9p/9pnet 9p/9pnet_virtio 9p can can-raw can-dev vcan"
# --systemd: the writable root is an overlay; systemd mounts its automount points with autofs4.
[ "$systemd" = 0 ] || mods="$mods overlay autofs4"
root=$workdir/initramfs
mkdir -p "$root"/{bin,mods,proc,sys,dev,host,tmp}
cp "$busybox" "$root/bin/busybox"
for m in $mods; do
  base=${m##*/}
  f=$(find "$moddir" \( -name "$base.ko" -o -name "$base.ko.xz" -o -name "$base.ko.zst" \) | head -n 1 || true)
  if [ -z "$f" ]; then
    # Some are built into the kernel: fine, skip them.
    continue
  fi
  case "$f" in
    *.xz) xz -dc "$f" > "$root/mods/$base.ko" ;;
    *.zst) zstd -qdc "$f" > "$root/mods/$base.ko" ;;
    *) cp "$f" "$root/mods/$base.ko" ;;
  esac
  echo "$base" >> "$root/mods/order"
done

# User networking with one forwarded UDP port when a host-side UDP peer is configured.
nic=(-nic none)
guest_udp=""
if [ -n "${VCAN_HOST_UDP:-}" ]; then
  bport=${VCAN_HOST_UDP#*,}
  nic=(-nic "user,model=virtio-net-pci,hostfwd=udp:127.0.0.1:$bport-:$bport")
  guest_udp="VCAN_CANNELLONI=0.0.0.0:$bport,10.0.2.2:${VCAN_HOST_UDP%,*}"
fi

# --systemd: an init that boots the host's systemd on an overlay of the host root, COMMAND as a unit.
systemd_init() { # systemd_init INIT_PATH
  cat > "$1" <<INIT
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/bin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev
for m in \$(cat /mods/order); do insmod /mods/\$m.ko 2>/dev/null || echo "insmod \$m failed"; done
mkdir -p /lower /upper /newroot
mount -t 9p -o trans=virtio,version=9p2000.L,ro host /lower || echo "9p mount failed"
mount -t tmpfs -o mode=0755 upper /upper && mkdir -p /upper/u /upper/w
mount -t overlay overlay -o lowerdir=/lower,upperdir=/upper/u,workdir=/upper/w /newroot || echo "overlay mount failed"
mount -t tmpfs -o mode=1777 tmp /newroot/tmp
mkdir -p /newroot/tmp/out
mount -t 9p -o trans=virtio,version=9p2000.L out /newroot/tmp/out || echo "out mount failed"
echo "# tests/vcan/run.sh --systemd: nothing to mount" > /newroot/etc/fstab
# This is a VM, not the container the host root may have been built for: without /.dockerenv systemd does
# not take itself for a container (which would make it ignore the kernel command line).
rm -f /newroot/.dockerenv /newroot/run/.containerenv
ip link set lo up
mount --move /dev /newroot/dev; mount --move /proc /newroot/proc; mount --move /sys /newroot/sys
for i in vcan0 vcan1; do chroot /newroot ip link add dev \$i type vcan; chroot /newroot ip link set \$i up; done
cat > /newroot/vcan-run.sh <<'CMD'
#!/bin/sh
cd '$PWD' && /usr/bin/env -i PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin HOME=/root \
  VCAN_KERNEL="qemu-tcg systemd \$(uname -r)" VCAN_OUT=/tmp/out RUST_BACKTRACE=1 /bin/sh -c "$cmd"
echo "VCAN-EXIT-STATUS \$?" > /dev/console
sync
CMD
chmod 0755 /newroot/vcan-run.sh
cat > /newroot/etc/systemd/system/vcan-run.service <<'UNIT'
[Unit]
Description=tests/vcan/run.sh --systemd: the command under test
AllowIsolate=yes
[Service]
Type=oneshot
StandardOutput=journal+console
StandardError=journal+console
ExecStart=/vcan-run.sh
ExecStopPost=/bin/systemctl poweroff --force --force
UNIT
echo "== vcan guest: kernel \$(uname -r), \$(chroot /newroot ip -o link show | grep -c vcan) vcan interfaces, booting \$(chroot /newroot /lib/systemd/systemd --version | head -1)"
exec switch_root /newroot /lib/systemd/systemd --unit=vcan-run.service --show-status=false
INIT
}

# The command, quoted for the guest's shell, and the environment it needs.
cmd=""
for a in "$@"; do cmd="$cmd '${a//\'/\'\\\'\'}'"; done
cat > "$root/init" <<INIT
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/bin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev
for m in \$(cat /mods/order); do insmod /mods/\$m.ko 2>/dev/null || echo "insmod \$m failed"; done
ip link set lo up
mount -t 9p -o trans=virtio,version=9p2000.L,ro host /host || echo "9p mount failed"
mount --bind /proc /host/proc; mount --bind /sys /host/sys; mount --bind /dev /host/dev
mount -t tmpfs tmp /host/tmp
mkdir -p /host/tmp/out
mount -t 9p -o trans=virtio,version=9p2000.L out /host/tmp/out || echo "out mount failed"
if [ -n "$guest_udp" ]; then
  ip link set eth0 up && ip addr add 10.0.2.15/24 dev eth0 && ip route add default via 10.0.2.2 || echo "guest network failed"
fi
# busybox's ip cannot create vcan links: use the host's iproute2 through the chroot.
for i in vcan0 vcan1; do chroot /host ip link add dev \$i type vcan; chroot /host ip link set \$i up; done
echo "== vcan guest: kernel \$(uname -r), \$(chroot /host ip -o link show | grep -c vcan) vcan interfaces"
chroot /host /usr/bin/env -i PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin HOME=/tmp \
  VCAN_KERNEL="qemu-tcg \$(uname -r)" VCAN_OUT=/tmp/out RUST_BACKTRACE=1 $guest_udp \
  /bin/sh -c "cd '$PWD' && $cmd"
echo "VCAN-EXIT-STATUS \$?"
sync
poweroff -f
INIT
[ "$systemd" = 0 ] || systemd_init "$root/init"
chmod +x "$root/init"
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1 > "$workdir/initrd.gz")

mkdir -p "$workdir/out"
echo "== vcan: no vcan on this kernel ($(uname -r)); booting $kver under qemu TCG (${timeout_s}s limit)"
set +e
timeout "$timeout_s" qemu-system-x86_64 -accel tcg -m 2048 -smp 2 -nographic -no-reboot "${nic[@]}" \
  -kernel "$kernel" -initrd "$workdir/initrd.gz" \
  -virtfs local,path=/,mount_tag=host,security_model=none,readonly=on,multidevs=remap \
  -virtfs local,path="$workdir/out",mount_tag=out,security_model=none \
  -append "console=ttyS0 quiet panic=-1" </dev/null | tee "$workdir/console.log"
qrc=${PIPESTATUS[0]}
set -e
if [ -n "${VCAN_OUT_DIR:-}" ]; then mkdir -p "$VCAN_OUT_DIR" && cp -r "$workdir/out/." "$VCAN_OUT_DIR/"; fi
status=$(grep -a -o 'VCAN-EXIT-STATUS [0-9]*' "$workdir/console.log" | tail -n 1 | awk '{print $2}')
if [ -z "$status" ]; then
  echo "######## VCAN SUITE FAILED: the guest did not report an exit status (qemu rc $qrc) ########" >&2
  exit 4
fi
exit "$status"
