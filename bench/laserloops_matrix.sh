#!/usr/bin/env bash
# Issue 21's matrix: the laser pipeline (pipelines/laser.mk: match -> loopclose -> optimize) on
# the simulated ward (strata-sim --no-rgbd, seeds 1-3), Intel and ACES corrected (synthetic
# odometry, seeds 1-3), CSAIL corrected and the raw mit-csail log, under one configuration of
# options, scored against each log's reference:
#   ward, aces, csailc   ATE RMSE against groundtruth.tum (strata-eval ate --max-dt 0.1)
#   intel                the same, and Kuemmerle's relations (mean over all / over distinct ends)
#   csail_raw            ATE against the 406 GMapping-corrected poses (strata-eval corrected)
#
#   bench/laserloops_matrix.sh BIN WORK NAME "MATCH_OPTS" "LOOPCLOSE_OPTS" [LOG...]
# The logs are imported (or simulated) once into WORK/logs; runs go to WORK/NAME. Two logs at a
# time (JOBS). Environment: STRATA_DATA (default ../shared/data beside the checkout).
set -euo pipefail
bin=$(realpath "$1")
work=$(realpath -m "$2")
name=$3
match_opts=$4
loopclose_opts=$5
shift 5
src=$(cd "$(dirname "$0")/.." && pwd)
data=$(realpath "${STRATA_DATA:-$src/../shared/data}")
logs=${*:-ward1 ward2 ward3 intel1 intel2 intel3 aces1 aces2 aces3 csailc csail_raw}
jobs=${JOBS:-2}
L=$work/logs
R=$work/$name
mkdir -p "$L" "$R"

import_log() {  # name
  local lg=$1 c=$data/carmen/corrected
  [ -f "$L/$lg/manifest.json" ] && return
  case $lg in
    ward[0-9]) "$bin/strata-sim" "$src/examples/ward.json" --seed "${lg#ward}" --no-rgbd --out "$L/$lg" ;;
    intel[0-9]) "$bin/strata-import" carmen "$c/intel-corrected.log.gz" --unordered-stamps drop \
                  --time-offset 976052857.337 --odometry synthetic --seed "${lg#intel}" --out "$L/$lg" ;;
    aces[0-9]) "$bin/strata-import" carmen "$c/aces-corrected.log.gz" --restamp 0.2 \
                 --odometry synthetic --seed "${lg#aces}" --out "$L/$lg" ;;
    csailc) "$bin/strata-import" carmen "$c/csail-corrected.log.gz" --restamp 0.2 \
              --odometry synthetic --out "$L/$lg" ;;
    csail_raw) "$bin/strata-import" carmen "$data/carmen/mit-csail/mit-csail.clf" --out "$L/$lg" ;;
    *) echo "unknown log $lg" >&2; return 1 ;;
  esac >/dev/null 2>&1
}

field() {  # python expression on the JSON `d` read from stdin
  python3 -c "import json,sys; d=json.load(sys.stdin); print($1)"
}

run() {  # name
  local lg=$1 out=$R/$1
  rm -rf "$out"
  (cd "$src" && env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s -f pipelines/laser.mk \
     DATA="$L/$lg" OUT="$out" BIN="$bin" LASER_MATCH_OPTS="$match_opts" \
     LASER_LOOPCLOSE_OPTS="$loopclose_opts" >"$out.log" 2>&1) || { echo "$lg FAILED ($out.log)"; return; }
  local t=$out/work/optimize/trajectory.tum r loops
  loops=$(field "'%d/%d' % (d['loops']['accepted'], d['loops']['candidates'])" \
            <"$out/work/loopclose/manifest.json")
  case $lg in
    csail_raw)
      import_log csailc
      r=$("$bin/strata-eval" corrected "$t" "$L/csail_raw" "$L/csailc" |
          field "'%.4f' % d['ate']['translation_m']['rmse']") ;;
    intel*)
      r=$("$bin/strata-eval" ate "$t" "$L/$lg/groundtruth.tum" --max-dt 0.1 |
          field "'%.4f' % d['translation_m']['rmse']")
      r="$r  relations $("$bin/strata-eval" relations "$t" "$data/carmen/intel/intel.relations" |
          field "'%.4f / distinct %.4f' % (d['translation_m']['mean'], d['distinct_ends']['translation_m']['mean'])")" ;;
    *)
      r=$("$bin/strata-eval" ate "$t" "$L/$lg/groundtruth.tum" --max-dt 0.1 |
          field "'%.4f' % d['translation_m']['rmse']") ;;
  esac
  local scale
  scale=$(field "'%.4f' % d.get('front_end', {}).get('odometry_scale', {}).get('scale', float('nan'))" \
            <"$out/work/match/manifest.json")
  printf "%-10s %-10s ATE %s  loops %s  odometry scale %s\n" "$name" "$lg" "$r" "$loops" "$scale"
}

echo "# $name: match '$match_opts', loopclose '$loopclose_opts'; commit $(git -C "$src" rev-parse --short HEAD)," \
     "$(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
for lg in $logs; do import_log "$lg"; done
n=0
for lg in $logs; do
  run "$lg" &
  n=$((n + 1))
  if [ $((n % jobs)) -eq 0 ]; then wait; fi
done
wait
