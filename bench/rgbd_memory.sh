#!/usr/bin/env bash
# Peak memory of the RGB-D stages against the number of keyframes (issue 5: extract and cloudfuse
# stream, so their peak must not grow with the frames beyond the size of the output map).
# Simulated ward logs of SECONDS each (default 20 40 80) -> strata-extract -> strata-cloudfuse on
# the true base trajectory; peak RSS from /usr/bin/time -v. Prints one row per log.
# Usage: bench/rgbd_memory.sh BIN [SECONDS...]
set -euo pipefail
bin="$(cd "${1:?usage: rgbd_memory.sh BIN [SECONDS...]}" && pwd)"
shift
durations=("${@:-20 40 80}")
read -r -a durations <<< "${durations[*]}"
here="$(cd "$(dirname "$0")/.." && pwd)"
scratch="$(mktemp -d /tmp/strata-rgbd-memory.XXXXXX)"
trap 'rm -rf "$scratch"' EXIT

# Runs a command under /usr/bin/time -v; prints "peak_MiB cpu_s".
measure() {
  /usr/bin/time -v -o "$scratch/time" "$@" > "$scratch/out" 2>&1 || { cat "$scratch/out" >&2; exit 1; }
  awk -F': ' '/Maximum resident set size/ {kb=$2} /User time/ {u=$2} /System time/ {s=$2}
              END {printf "%.0f %.2f\n", kb / 1024, u + s}' "$scratch/time"
}

printf '%-8s %-10s %-12s %-14s %-12s %-16s %-12s\n' seconds keyframes extract_MiB extract_cpu_s \
  cloud_points cloudfuse_MiB cloudfuse_cpu_s
for s in "${durations[@]}"; do
  log="$scratch/log-$s"
  "$bin/strata-sim" "$here/examples/ward.json" --max-duration "$s" --out "$log" > /dev/null 2>&1
  read -r e_mib e_cpu < <(measure "$bin/strata-extract" "$log" --out "$scratch/extract-$s")
  read -r c_mib c_cpu < <(measure "$bin/strata-cloudfuse" "$log/truth/trajectory.tum" \
    "$scratch/extract-$s" --out "$scratch/cloudfuse-$s")
  keyframes=$(python3 -c "import json,sys; m=json.load(open(sys.argv[1])); print(m.get('keyframes', m.get('report', {}).get('keyframes', '?')))" "$scratch/extract-$s/manifest.json")
  points=$(python3 -c "import json,sys; m=json.load(open(sys.argv[1])); print(m.get('points', m.get('report', {}).get('points', '?')))" "$scratch/cloudfuse-$s/manifest.json")
  printf '%-8s %-10s %-12s %-14s %-12s %-16s %-12s\n' "$s" "$keyframes" "$e_mib" "$e_cpu" "$points" \
    "$c_mib" "$c_cpu"
done
