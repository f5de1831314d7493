#!/usr/bin/env bash
# Issue 24's matrix: the simulated ward on three routes (the bundled one, examples/routes/*.json)
# and seeds 1 to 3, each log through the laser-only, the RGB-D-only and the full pipeline as
# `make map` runs them (pipelines/run.mk, default options), the full bundle scored against the
# simulator's truth (tests/fullpipe/bundle_score.h: ATE, markers within 10 cm, issue 8's routes).
# With BASE_BIN and BASE_SRC (a build and a checkout of an earlier commit), the full pipeline of
# that commit runs on the same logs too: its ATE, and its wall time beside this one's (same
# machine, same run, same make -j), so the cost is a ratio between peers.
#
#   bench/fusion_matrix.sh BIN WORK [BASE_BIN BASE_SRC] > bench/results.fusion.txt
# Environment: ROUTES (default "bundled reversed rooms"), SEEDS ("1 2 3"), JOBS (make -j, 2),
# KEEP_FULL (set: the full pipeline's folder is kept, so make re-runs only the stages whose tool
# or inputs changed; its wall time then says nothing).
# The RGB-D-only pipeline starts from the full pipeline's extract folder (the same keyframes).
set -euo pipefail
bin=$(realpath "$1")
work=$(realpath -m "$2")
base_bin=${3:+$(realpath "$3")}
base_src=${4:+$(realpath "$4")}
src=$(cd "$(dirname "$0")/.." && pwd)
score=$(dirname "$bin")/tests/fullpipe/fullpipe_score_bundle
[ -x "$score" ] || score=$(find "$(dirname "$bin")" -name fullpipe_score_bundle -type f | head -1)
jobs=${JOBS:-2}
mkdir -p "$work"

run_make() {  # dir-of-pipelines bin out pipeline log target
  (cd "$1" && env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make --no-print-directory -j"$jobs" \
     -f pipelines/run.mk PIPELINE="$4" DATA="$5" BIN="$2" OUT="$3" "$6" >"$3.log" 2>&1)
}
seconds() { date +%s.%N; }
ate() { "$bin/strata-eval" ate "$1" "$2" | python3 -c 'import json,sys; print("%.4f" % json.load(sys.stdin)["translation_m"]["rmse"])'; }

echo "# issue 24: ward routes x seeds, ATE RMSE (m) per pipeline on the same log; full pipeline's"
echo "# markers (within 10 cm of 5), routes (issue 8: routed of 5, worst length excess, least"
echo "# clearance on the true grid); wall seconds of the full pipeline (make -j$jobs), this and base"
echo "# host $(hostname), $(nproc) cores, load at start: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "# commit ${COMMIT:-$(git -C "$src" rev-parse --short HEAD)}${base_src:+, base $(git -C "$base_src" rev-parse --short HEAD 2>/dev/null || echo "$base_src")}"
printf "%-9s %-4s %-7s %-7s %-7s %-7s %-6s %-7s %-6s %-7s %-6s %-7s %-7s %-6s %s\n" \
  route seed laser rgbd full base 'full<=min' markers routed excess clear wall_s base_s ratio load
for route in ${ROUTES:-bundled reversed rooms}; do
  for seed in ${SEEDS:-1 2 3}; do
    d="$work/$route-s$seed"
    mkdir -p "$d"
    route_opt=()
    [ "$route" = bundled ] || route_opt=(--route "$src/examples/routes/ward_$route.json")
    [ -f "$d/log/manifest.json" ] ||
      "$bin/strata-sim" "$src/examples/ward.json" "${route_opt[@]}" --seed "$seed" \
        --out "$d/log" >"$d/sim.log" 2>&1
    truth="$d/log/truth/trajectory.tum"
    run_make "$src" "$bin" "$d/laser" laser "$d/log" laser
    [ -n "${KEEP_FULL:-}" ] || rm -rf "$d/full"
    t0=$(seconds)
    run_make "$src" "$bin" "$d/full" full "$d/log" bundle
    t1=$(seconds)
    # The RGB-D-only pipeline from the same keyframes (extract's options are the same in both).
    if [ ! -f "$d/rgbd/work/extract/manifest.json" ]; then
      mkdir -p "$d/rgbd/work"
      cp -a "$d/full/work/extract" "$d/full/work/extract.opts" "$d/rgbd/work/"
    fi
    run_make "$src" "$bin" "$d/rgbd" rgbd "$d/log" "$d/rgbd/work/voptimize/manifest.json"
    base_ate=- base_s=- ratio=-
    if [ -n "$base_bin" ]; then
      rm -rf "$d/base"
      t2=$(seconds)
      run_make "$base_src" "$base_bin" "$d/base" full "$d/log" bundle
      t3=$(seconds)
      base_ate=$(ate "$d/base/trajectory.tum" "$truth")
      base_s=$(python3 -c "print('%.1f' % ($t3 - $t2))")
      ratio=$(python3 -c "print('%.3f' % (($t1 - $t0) / ($t3 - $t2)))")
    fi
    l=$(ate "$d/laser/work/rasterize/trajectory.tum" "$truth")
    r=$(ate "$d/rgbd/work/voptimize/trajectory.tum" "$truth")
    "$score" "$d/full" "$d/log/truth" >"$d/score.json"
    python3 - "$d/score.json" "$route" "$seed" "$l" "$r" "$base_ate" "$(python3 -c "print('%.1f' % ($t1 - $t0))")" "$base_s" "$ratio" "$(cut -d' ' -f1 /proc/loadavg)" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))
route, seed, laser, rgbd, base, wall, base_s, ratio, load = sys.argv[2:]
full = s["ate_rmse_m"]
ok = "yes" if full <= min(float(laser), float(rgbd)) and full <= 0.03 else "NO"
print("%-9s %-4s %-7s %-7s %-7.4f %-7s %-6s %-7s %-6s %-+7.2f %-6.3f %-7s %-6s %-7s %s" % (
    route, seed, laser, rgbd, full, base, ok, "%d/%d" % (s["markers_within_0.1m"], s["markers_truth"]),
    "%d/%d" % (s["routed"], s["markers_truth"]), 100 * s["worst_length_excess"],
    s["min_clearance_m"], wall, base_s, ratio, load))
EOF
  done
done
echo "# load at end: $(cut -d' ' -f1-3 /proc/loadavg)"
