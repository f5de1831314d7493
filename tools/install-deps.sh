#!/usr/bin/env bash
# Installs the Debian 12 packages Strata needs, only those missing, as root or through sudo.
#   install-deps.sh        everything `make test` needs
#   install-deps.sh map    what building the tools and running `make map` needs (no test tools)
#   install-deps.sh docs   that and Chromium (`make docs` photographs the bundle's viewer)
set -euo pipefail
set_name=${1:-all}
packages=(
  build-essential cmake ninja-build pkg-config git
  libpcl-dev libopencv-dev libceres-dev liboctomap-dev libeigen3-dev libtinygltf-dev
  libopenexr-dev nlohmann-json3-dev libcli11-dev libssl-dev
  # SE-Sync certificate of the pose graph: a sparse symmetric eigensolver (CHOLMOD comes with Ceres)
  libspectra-dev libsuitesparse-dev
  # found by the configure step (the tests and benchmarks are only built by `make test`)
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  # voice destinations (strata-route links PocketSphinx)
  libpocketsphinx-dev libsphinxbase-dev
  # robot recordings (formats/bag): compression, rosbag2's sqlite3 and metadata.yaml
  libbz2-dev liblz4-dev libzstd-dev libsqlite3-dev zlib1g-dev libyaml-cpp-dev
  # the simulator writes its colour frames through libpng, its depth frames through libdeflate
  libpng-dev libdeflate-dev
  # the viewer page compiled into strata-bundle (esbuild, three)
  nodejs npm
)
if [ "$set_name" = docs ]; then
  packages+=(chromium)
elif [ "$set_name" != map ]; then
  packages+=(
    pcl-tools octomap-tools clang-14 libclang-rt-14-dev clang-format
    # the voice model and the spoken test commands
    pocketsphinx pocketsphinx-en-us espeak-ng sox
    # GNU time: the e2e fixtures and the benchmarks record CPU time and peak memory with it
    time
    # the command-line codecs are bag_bench's floor; python3-rosbag is the tests' reference reader
    bzip2 lz4 zstd python3-rosbag python3-sensor-msgs python3-nav-msgs python3-tf2-msgs
    # fleets on Slurm (make fleet ENGINE=slurm; the fleet test starts a one-node cluster of its own)
    slurmctld slurmd slurm-client munge
    # checking exports with the tools their users use
    python3-open3d chromium
    # ROS message tests (formats/rosmsg, tests/bag): genpy's serialiser and PIL for the RGB-D bags
    python3-genpy python3-pil python3-numpy
  )
fi
missing=()
for p in "${packages[@]}"; do
  # A nodejs build that ships its own npm (nodesource's) conflicts with Debian's npm package.
  [ "$p" = npm ] && command -v npm >/dev/null && continue
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#packages[@]} packages present"
else
echo "deps: installing ${missing[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq "${missing[@]}"
fi

# npm packages of the viewer page and of the glTF/viewer tests (three, esbuild, gltf-validator,
# playwright-core; viewer/package-lock.json), and of the bag tests' MCAP/CDR fixture writers
# (@mcap/core, @foxglove/rosmsg2-serialization; tests/bag/package-lock.json): `npm ci` when a
# node_modules is missing or was installed from another lock file. No browser is downloaded
# (Debian's chromium is used). `map` and `docs` need only the viewer's.
npm_folders=(viewer)
[ "$set_name" = all ] && npm_folders+=(tests/bag)
for folder in "${npm_folders[@]}"; do
  dir="$(cd "$(dirname "$0")/../$folder" && pwd)"
  lock_sum="$(sha256sum "$dir/package-lock.json" | cut -d' ' -f1)"
  stamp="$dir/node_modules/.strata-lock.sha256"
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$lock_sum" ]; then
    echo "deps: $folder/node_modules up to date"
  else
    echo "deps: npm ci in $folder/"
    (cd "$dir" && npm ci --no-audit --no-fund)
    echo "$lock_sum" > "$stamp"
  fi
done
