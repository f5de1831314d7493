#!/usr/bin/env bash
# Installs the Debian 12 packages Strata needs, only those missing, as root or through sudo.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config git
  libpcl-dev libopencv-dev libceres-dev liboctomap-dev libeigen3-dev libtinygltf-dev
  libopenexr-dev nlohmann-json3-dev libcli11-dev libssl-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  pcl-tools octomap-tools clang-14 libclang-rt-14-dev clang-format
  # voice destinations (strata-route) and the spoken test commands
  libpocketsphinx-dev libsphinxbase-dev pocketsphinx pocketsphinx-en-us espeak-ng sox
  # checking exports with the tools their users use
  python3-open3d nodejs npm chromium
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "deps: installing ${missing[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq "${missing[@]}"
