#!/usr/bin/env bash
# Peak memory of the RGB-D stages against the number of keyframes (issue 5: extract, match and
# cloudfuse stream, so their peak must not grow with the frames beyond the size of the output map).
#
# Two series of simulated ward logs (examples/ward.json), each log -> strata-extract ->
# strata-match --sensor visual -> strata-cloudfuse on the true base trajectory; peak RSS and CPU
# seconds (user + system) of each tool from /usr/bin/time -v, and the output map's point count.
#  - route: logs of SECONDS each (default 20 40 80, 5 Hz camera, keyframes by odometry motion):
#    more keyframes AND a larger map (the route goes on into new rooms);
#  - fixed: one log of FIXED_SECONDS (default 20) with a FIXED_RATE Hz camera (default 20),
#    extracted with --by-motion false --every-n N for N in FIXED_EVERY (default "4 2 1"): the same
#    route and area seen by 1x, 2x, 4x the keyframes, so the map stays (nearly) the same.
# Usage: bench/rgbd_memory.sh BIN [SECONDS...]
#   env: FIXED_SECONDS, FIXED_RATE, FIXED_EVERY ("" skips the fixed series), MATCH=0 skips match.
set -euo pipefail
bin="$(cd "${1:?usage: rgbd_memory.sh BIN [SECONDS...]}" && pwd)"
shift
durations=("${@:-20 40 80}")
read -r -a durations <<< "${durations[*]}"
fixed_seconds="${FIXED_SECONDS:-20}"
fixed_rate="${FIXED_RATE:-20}"
read -r -a fixed_every <<< "${FIXED_EVERY-4 2 1}"
run_match="${MATCH:-1}"
here="$(cd "$(dirname "$0")/.." && pwd)"
scratch="$(mktemp -d /tmp/strata-rgbd-memory.XXXXXX)"
trap 'rm -rf "$scratch"' EXIT

# Runs a command under /usr/bin/time -v; prints "peak_MiB cpu_s".
measure() {
  /usr/bin/time -v -o "$scratch/time" "$@" > "$scratch/out" 2>&1 || { cat "$scratch/out" >&2; exit 1; }
  awk -F': ' '/Maximum resident set size/ {kb=$2} /User time/ {u=$2} /System time/ {s=$2}
              END {printf "%.0f %.2f\n", kb / 1024, u + s}' "$scratch/time"
}

# A field of a manifest's top level or of its "extra" block.
field() {
  python3 -c "import json,sys; m=json.load(open(sys.argv[1])); print(m.get(sys.argv[2], m.get('extra', {}).get(sys.argv[2], '?')))" "$1" "$2"
}

header() {
  printf '%-7s %-6s %-9s %-7s %-7s %-7s %-8s %-9s %-7s %-7s\n' "$1" "$2" keyframes extr_MiB \
    extr_s match_MiB match_s points fuse_MiB fuse_s
}

# stages NAME LOG LABEL1 LABEL2 [EXTRACT OPTIONS...]: one row.
stages() {
  local name="$1" log="$2" a="$3" b="$4"
  shift 4
  local e_mib e_cpu m_mib="-" m_cpu="-" c_mib c_cpu
  read -r e_mib e_cpu < <(measure "$bin/strata-extract" "$log" --out "$scratch/extract-$name" "$@")
  if [ "$run_match" != 0 ]; then
    read -r m_mib m_cpu < <(measure "$bin/strata-match" --sensor visual "$scratch/extract-$name" \
      --out "$scratch/match-$name")
  fi
  read -r c_mib c_cpu < <(measure "$bin/strata-cloudfuse" "$log/truth/trajectory.tum" \
    "$scratch/extract-$name" --out "$scratch/cloudfuse-$name")
  printf '%-7s %-6s %-9s %-7s %-7s %-7s %-8s %-9s %-7s %-7s\n' "$a" "$b" \
    "$(field "$scratch/extract-$name/manifest.json" keyframes)" "$e_mib" "$e_cpu" "$m_mib" \
    "$m_cpu" "$(field "$scratch/cloudfuse-$name/manifest.json" points)" "$c_mib" "$c_cpu"
  rm -rf "$scratch/extract-$name" "$scratch/match-$name" "$scratch/cloudfuse-$name"
}

if [ "${#durations[@]}" -gt 0 ]; then
  echo "# route: longer logs (5 Hz camera, keyframes by motion): more keyframes, larger map"
  header log_s cam_hz
  for s in "${durations[@]}"; do
    "$bin/strata-sim" "$here/examples/ward.json" --max-duration "$s" --out "$scratch/log-$s" \
      > /dev/null 2>&1
    stages "route-$s" "$scratch/log-$s" "$s" 5
    rm -rf "$scratch/log-$s"
  done
fi
if [ "${#fixed_every[@]}" -gt 0 ]; then
  echo "# fixed: one ${fixed_seconds} s log, ${fixed_rate} Hz camera, every n-th frame: same area"
  header log_s every_n
  log="$scratch/log-fixed"
  "$bin/strata-sim" "$here/examples/ward.json" --max-duration "$fixed_seconds" \
    --camera-rate "$fixed_rate" --out "$log" > /dev/null 2>&1
  for n in "${fixed_every[@]}"; do
    stages "fixed-$n" "$log" "$fixed_seconds" "$n" --by-motion false --every-n "$n"
  done
fi
