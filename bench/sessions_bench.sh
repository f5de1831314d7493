#!/usr/bin/env bash
# Issue 17 acceptance 7: adding a session to a bundle of N sessions (make map DATA=new BASE=bundle)
# against recompiling all N + 1 (make map DATA="s0 ... sN"), for N = 1, 2, 4, in the same run on
# the same machine: wall time, CPU time and peak RSS of each `make map` (GNU time; the peak is
# the largest single process's, make runs -j2), and their ratio. The sessions are simulated ward
# logs (laser and odometry; the bundled route with seeds 1..5, so they overlap; SECONDS each).
#   bench/sessions_bench.sh BUILD_DIR [OUT_TXT]     (default OUT_TXT: stdout only)
# Environment: STRATA_SESSIONS_SECONDS (default 90), STRATA_SESSIONS_KEEP=1 keeps the scratch.
set -euo pipefail
build=$(cd "$1" && pwd)
out_txt=${2:-}
src=$(cd "$(dirname "$0")/.." && pwd)
seconds=${STRATA_SESSIONS_SECONDS:-90}
scratch=$(mktemp -d "${TMPDIR:-/tmp}/strata-sessions-bench.XXXXXX")
[ -n "${STRATA_SESSIONS_KEEP:-}" ] || trap 'rm -rf "$scratch"' EXIT
cd "$src"

for s in 0 1 2 3 4 5; do
  "$build/bin/strata-sim" examples/ward.json --seed $((s + 1)) --max-duration "$seconds" --no-rgbd \
    --out "$scratch/logs/s$s" >/dev/null 2>&1
done
log() { echo "$scratch/logs/s$1"; }

# make map into OUT with the rest as make's arguments; prints "wall_s cpu_s peak_mib".
run_map() {
  local out=$1
  shift
  env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL /usr/bin/time -f '%e %U %S %M' -o "$out.time" \
    make --no-print-directory -j2 -o tools map BUILD="$build" OUT="$out" "$@" >"$out.log" 2>&1 ||
    { tail -n 40 "$out.log" >&2; exit 1; }
  awk '{printf "%.1f %.1f %.0f\n", $1, $2 + $3, $4 / 1024}' "$out.time"
}

machine="$(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo), $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -n 1)"
{
  echo "# strata sessions benchmark (issue 17 acceptance 7)"
  echo "# machine: $machine"
  echo "# command: bench/sessions_bench.sh $1 (sessions: examples/ward.json, ${seconds} s each, laser + odometry, seeds 1..6)"
  echo "# load before: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "# add = make map DATA=s<N> BASE=<bundle of s0..s<N-1>>; all = make map DATA=\"s0 .. s<N>\" (from nothing)"
  printf "%-3s %10s %10s %10s %10s %10s %10s %9s %9s %9s\n" N add_wall_s all_wall_s add_cpu_s all_cpu_s add_peak_MiB all_peak_MiB wall_ratio cpu_ratio peak_ratio
} | tee "$scratch/table.txt"

# The bundles of N sessions the additions start from: b1 = s0 alone, b2 = s0 s1, b4 = s0 .. s3
# (each made once, untimed).
run_map "$scratch/b1" DATA="$(log 0)" >/dev/null
run_map "$scratch/b2" DATA="$(log 1)" BASE="$scratch/b1" >/dev/null
run_map "$scratch/b3" DATA="$(log 2)" BASE="$scratch/b2" >/dev/null
run_map "$scratch/b4" DATA="$(log 3)" BASE="$scratch/b3" >/dev/null
for n in 1 2 4; do
  read -r aw ac am < <(run_map "$scratch/add$n" DATA="$(log "$n")" BASE="$scratch/b$n")
  all=""
  for s in $(seq 0 "$n"); do all="$all $(log "$s")"; done
  read -r tw tc tm < <(run_map "$scratch/all$n" DATA="${all# }")
  awk -v n="$n" -v aw="$aw" -v tw="$tw" -v ac="$ac" -v tc="$tc" -v am="$am" -v tm="$tm" 'BEGIN {
    printf "%-3s %10s %10s %10s %10s %10s %10s %9.3f %9.3f %9.3f\n", n, aw, tw, ac, tc, am, tm,
      aw / tw, ac / tc, am / tm }' | tee -a "$scratch/table.txt"
done
echo "# load after: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$scratch/table.txt"
[ -z "$out_txt" ] || cp "$scratch/table.txt" "$out_txt"
