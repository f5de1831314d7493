#!/usr/bin/env bash
# Issue 24, acceptance 4: what the fusion of both sensors' loops costs on one log, against the
# same tools without it, in one run on one machine.
#
#   bench/fusion_cost.sh BIN OUT [RUNS]
# OUT: a full-pipeline bundle folder (`make map` with PIPELINE=full, or bench/fusion_matrix.sh's
# <route>-s<seed>/full); its work folder's stage outputs are the inputs. In a scratch folder beside
# it, RUNS times (default 1) in turn:
#   with the fusion (full.mk's commands, default options): strata-loopclose --sensor visual
#     (OPTS_vloopclose of pipelines/full.mk), strata-merge --visual-loops, strata-optimize
#     --robust dcs;
#   without it (the pipeline before issue 24): strata-merge --icp false --loop-check false (the
#     visual pairs by RANSAC, no visual loops, no loop check, no variance components), then
#     strata-optimize without a robust loss.
# Each command's CPU seconds (user + system, /usr/bin/time) and wall seconds are printed; the
# stages both pipelines share (match, loopclose, rasterize, extract, cloudfuse, label, the object
# database) add their cpu_s from OUT/resources.json. The ratio is the full pipeline's stage CPU
# with the fusion over that without it (the simulator left out). Environment: STRATA_THREADS (the
# stages' threads; default every core).
set -euo pipefail
bin=$(realpath "$1")
out=$(realpath "$2")
runs=${3:-1}
src=$(cd "$(dirname "$0")/.." && pwd)
w=$out/work
log=$(python3 -c 'import json,os,sys; m=json.load(open(sys.argv[1])); print(os.path.normpath(os.path.join(os.path.dirname(sys.argv[1]), [i["path"] for i in m["inputs"] if i["role"]=="log"][0])))' "$w/extract/manifest.json")
log=$(dirname "$log")
scratch=$(mktemp -d "$out.cost.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
vopts=$(sed -n 's/^OPTS_vloopclose := \(.*\) \$(VISUAL_LOOPCLOSE_OPTS)$/\1/p' "$src/pipelines/full.mk")

timed() {  # name command...: prints "name cpu_s wall_s", adds cpu_s to $scratch/sum
  local name=$1
  shift
  /usr/bin/time -f "%U %S %e" -o "$scratch/time" "$@" >"$scratch/$name.log" 2>&1
  read -r user sys wall <"$scratch/time"
  python3 -c "print('%-22s %8.2f %8.2f' % ('$name', $user + $sys, $wall))"
  python3 -c "print($user + $sys)" >>"$scratch/sum"
}
sum() { python3 -c "import sys; print(sum(float(l) for l in open(sys.argv[1])))" "$scratch/sum"; }

shared=$(python3 - "$out/resources.json" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
fusion = {"strata-merge", "strata-optimize"}
total = 0.0
for s in r["stages"]:
    tool = s["tool"]
    if tool in fusion or tool == "strata-sim":
        continue
    if tool == "strata-loopclose" and s.get("cpu_s", 0) > 2:  # the visual loop closer
        continue
    total += s["cpu_s"]
print("%.2f" % total)
EOF
)
echo "# issue 24 cost: $(basename "$(dirname "$out")")/$(basename "$out"), host $(hostname), $(nproc) cores,"
echo "# threads ${STRATA_THREADS:-all}, load at start: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "# commit $(git -C "$src" rev-parse --short HEAD)$(git -C "$src" diff --quiet || echo +changes)"
echo "# stages shared by both (cpu_s of resources.json): $shared s"
printf "%-22s %8s %8s\n" command cpu_s wall_s
for run in $(seq "$runs"); do
  f=$scratch/with$run b=$scratch/without$run
  : >"$scratch/sum"
  timed vloopclose "$bin/strata-loopclose" "$w/extract" "$w/extract" --sensor visual $vopts \
    --out "$f/vloopclose"
  timed merge "$bin/strata-merge" "$w/loopclose" "$w/extract" "$log" --visual-loops \
    "$f/vloopclose" --out "$f/merge"
  timed optimize "$bin/strata-optimize" "$f/merge" --robust dcs --out "$f/optimize"
  with=$(sum)
  : >"$scratch/sum"
  timed merge-before "$bin/strata-merge" "$w/loopclose" "$w/extract" "$log" --icp false \
    --loop-check false --out "$b/merge"
  timed optimize-before "$bin/strata-optimize" "$b/merge" --out "$b/optimize"
  without=$(sum)
  ate_with=$("$bin/strata-eval" ate "$f/optimize/trajectory.tum" "$log/truth/trajectory.tum" |
    python3 -c 'import json,sys; print("%.4f" % json.load(sys.stdin)["translation_m"]["rmse"])')
  ate_without=$("$bin/strata-eval" ate "$b/optimize/trajectory.tum" "$log/truth/trajectory.tum" |
    python3 -c 'import json,sys; print("%.4f" % json.load(sys.stdin)["translation_m"]["rmse"])')
  python3 -c "
w, wo, s = $with, $without, $shared
print('run $run: fusion stages %.2f s, before %.2f s; pipeline %.2f against %.2f CPU s: ratio %.3f (bar 1.10); ATE %s m with, %s m without' % (w, wo, s + w, s + wo, (s + w) / (s + wo), '$ate_with', '$ate_without'))"
done
echo "# load at end: $(cut -d' ' -f1-3 /proc/loadavg)"
