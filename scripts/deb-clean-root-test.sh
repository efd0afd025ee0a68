#!/bin/bash
# Installs the .deb (cpack -G DEB in a build folder) into a clean Debian 12 root made by
# debootstrap, and runs `lucent demo` there: the package's dependencies are complete and the
# installed program finds its protocols and stimulus sets from any folder. Needs root and the
# Debian mirror (network); takes some minutes.
#   sudo scripts/deb-clean-root-test.sh build/release/lucent_0.1.0_amd64.deb [ROOT]
set -euo pipefail
deb=$(readlink -f "$1")
root=${2:-$(mktemp -d /tmp/lucent-clean-root.XXXXXX)}
command -v debootstrap >/dev/null || apt-get install -y -q debootstrap >/dev/null
echo "clean root: $root"
if [ ! -x "$root/usr/bin/apt-get" ]; then
  debootstrap --variant=minbase bookworm "$root" http://deb.debian.org/debian >"$root.debootstrap.log" 2>&1 ||
    { tail -20 "$root.debootstrap.log"; exit 1; }
fi
cp "$deb" "$root/tmp/lucent.deb"
mount -t proc proc "$root/proc"
trap 'umount "$root/proc" || true' EXIT
chroot "$root" apt-get update -q >/dev/null
chroot "$root" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q /tmp/lucent.deb >"$root.apt.log" 2>&1 ||
  { tail -20 "$root.apt.log"; exit 1; }
chroot "$root" sh -c 'rm -rf /tmp/w && mkdir -p /tmp/w && cd /tmp/w && lucent --version && lucent demo --out demo' \
  >"$root.demo.log" 2>&1 || { tail -30 "$root.demo.log"; exit 1; }
tail -5 "$root.demo.log"
for f in demo/sessions.db demo/set/manifest.json; do
  [ -e "$root/tmp/w/$f" ] || { echo "missing $f after lucent demo"; exit 1; }
done
echo "the .deb installs in a clean Debian 12 root and lucent demo runs there"
