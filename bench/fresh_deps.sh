#!/usr/bin/env bash
# What a newcomer's first `make map` spends in apt and npm on a fresh Debian 12: a minimal
# bookworm root (mmdebstrap --variant=apt, from deb.debian.org), then `tools/install-deps.sh SET`
# inside it (chroot), timed. Prints the wall time, the packages installed and the bytes
# downloaded. Needs root, mmdebstrap and the network; leaves ROOT behind for inspection.
#   bench/fresh_deps.sh ROOT [SET]      SET: map (default) or all
set -euo pipefail
root=$1 set_name=${2:-map}
src="$(cd "$(dirname "$0")/.." && pwd)"
command -v mmdebstrap >/dev/null || { echo "fresh_deps: needs mmdebstrap (apt-get install mmdebstrap)" >&2; exit 1; }
rm -rf "$root"
echo "fresh_deps: load before: $(cut -d' ' -f1-3 /proc/loadavg)"
mmdebstrap --variant=apt --include=ca-certificates bookworm "$root" http://deb.debian.org/debian \
  >"$root.mmdebstrap.log" 2>&1
mkdir -p "$root/strata/tools" "$root/strata/viewer" "$root/strata/tests/bag"
cp "$src/tools/install-deps.sh" "$root/strata/tools/"
cp "$src/viewer/package.json" "$src/viewer/package-lock.json" "$root/strata/viewer/"
cp "$src/tests/bag/package.json" "$src/tests/bag/package-lock.json" "$root/strata/tests/bag/"
cp /etc/resolv.conf "$root/etc/resolv.conf"
# The host's trusted certificates, for npm behind a proxy that signs with its own CA.
cp /etc/ssl/certs/ca-certificates.crt "$root/strata/host-ca.crt"
mount -t proc proc "$root/proc"
trap 'umount "$root/proc" 2>/dev/null || true' EXIT
before=$(chroot "$root" dpkg-query -W -f='${Package}\n' | wc -l)
start=$(date +%s.%N)
status=0
chroot "$root" env NODE_EXTRA_CA_CERTS=/strata/host-ca.crt /strata/tools/install-deps.sh "$set_name" \
  >"$root.install.log" 2>&1 || status=$?
end=$(date +%s.%N)
[ "$status" -eq 0 ] || echo "fresh_deps: install-deps.sh failed ($status): $root.install.log"
node=$(ls "$root/var/cache/apt/archives" | grep -cE '^(node-|nodejs_|npm_|libnode|libjs-)' || true)
after=$(chroot "$root" dpkg-query -W -f='${Package}\n' | wc -l)
bytes=$(du -sb "$root/var/cache/apt/archives" | cut -f1)
printf 'fresh_deps: set %s: %.0f s wall, %d packages installed (%d of them node.js), %.0f MB of .deb\n' \
  "$set_name" "$(echo "$end - $start" | bc)" $((after - before)) "$node" "$(echo "$bytes / 1000000" | bc)"
echo "fresh_deps: load after: $(cut -d' ' -f1-3 /proc/loadavg)"
