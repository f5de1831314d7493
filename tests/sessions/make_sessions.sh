#!/usr/bin/env bash
# The sessions suite's fixtures: simulated sessions (strata-sim) and `make map` over several of
# them as a user runs it (top Makefile, `-o tools`: the calling build tree's tools as they are).
#   make_sessions.sh SOURCE_DIR BUILD_DIR ROOT CASE
# ROOT/logs/<name> holds the simulated logs (made by CASE=logs, once per ctest run); every other
# CASE makes bundles under ROOT/<bundle> (removed first), its make log in ROOT/<bundle>.log and
# GNU time's figures in ROOT/<bundle>.time:
#   logs      ward-a (the bundled route, seed 11), ward-b (starts in the Office, turned, seed
#             12), ward-c (the route reversed, seed 13): laser and odometry, 130 s each;
#             rgbd-a, rgbd-b (the bundled route with the Kinect, seeds 21 and 22, 60 s); other
#             (a different building, seed 31, 60 s, laser)
#   ward2     make map DATA="ward-a ward-b"                      (acceptance 1)
#   base      make map DATA=ward-a, then DATA=ward-b BASE=..., then DATA=ward-c BASE=...
#             (inc1, inc2, inc3), and make map DATA="ward-a ward-b ward-c" (together)
#   rgbd      make map DATA="rgbd-a rgbd-b" (the full pipeline: cloud and markers)
#   apart     make map DATA="ward-a other": the other building is not aligned
set -euo pipefail
src=$1 build=$2 root=$3 case=$4
bin=$build/bin
logs=$root/logs
cd "$src"

sim() {  # NAME WORLD ROUTE SEED SECONDS [--no-rgbd]
  local name=$1 world=$2 route=$3 seed=$4 seconds=$5
  shift 5
  [ -f "$logs/$name/manifest.json" ] && return 0
  "$bin/strata-sim" "$world" ${route:+--route "$route"} --seed "$seed" --max-duration "$seconds" \
    "$@" --out "$logs/$name" >"$logs/$name.log" 2>&1 || { tail -n 20 "$logs/$name.log"; exit 1; }
}

map() {  # BUNDLE make-map-arguments...
  local out=$root/$1
  shift
  rm -rf "$out"
  # The caller's make (make test -> ctest) must not hand its jobserver to this one.
  if ! env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL /usr/bin/time -v -o "$out.time" \
       make --no-print-directory -j2 -o tools map BUILD="$build" OUT="$out" "$@" >"$out.log" 2>&1; then
    tail -n 60 "$out.log"
    echo "make_sessions: make map $* failed (log: $out.log)"
    exit 1
  fi
  grep -E '^map:' "$out.log" || true
  grep -E 'Elapsed|Maximum resident' "$out.time" || true
}

case $case in
  logs)
    # Every run starts from nothing (STRATA_E2E_KEEP=1 keeps the logs of the last one).
    [ -n "${STRATA_E2E_KEEP:-}" ] || rm -rf "$logs"
    mkdir -p "$logs"
    sim ward-a examples/ward.json "" 11 130 --no-rgbd
    sim ward-b examples/ward.json examples/routes/ward_from_office.json 12 130 --no-rgbd
    sim ward-c examples/ward.json examples/routes/ward_reversed.json 13 130 --no-rgbd
    sim rgbd-a examples/ward.json "" 21 60
    sim rgbd-b examples/ward.json "" 22 60
    sim other tests/sessions/other_building.json "" 31 60 --no-rgbd
    ;;
  ward2) map ward2 DATA="$logs/ward-a $logs/ward-b" ;;
  base)
    map inc1 DATA="$logs/ward-a"
    map inc2 DATA="$logs/ward-b" BASE="$root/inc1"
    map inc3 DATA="$logs/ward-c" BASE="$root/inc2"
    map together DATA="$logs/ward-a $logs/ward-b $logs/ward-c"
    ;;
  rgbd) map rgbd DATA="$logs/rgbd-a $logs/rgbd-b" ;;
  apart) map apart DATA="$logs/ward-a $logs/other" ;;
  *) echo "make_sessions: unknown case $case" >&2; exit 2 ;;
esac
