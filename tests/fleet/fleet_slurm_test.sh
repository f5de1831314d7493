#!/usr/bin/env bash
# The fleet on both engines, on a real one-node Slurm (issue "Fleets"):
#   fleet_slurm_test.sh SOURCE_DIR BIN_DIR SCRATCH
# Five short simulated logs in two buildings and one corrupt CARMEN log:
#  1. local engine: the good rows' bundles byte-identical to `make map` on each log alone (every
#     file but resources.json and report.html, which hold wall times), the corrupt row failed with
#     the importer's error (file and line) in the status, no temporary folder left;
#  2. Slurm engine: the same bundles, the same status;
#  3. fault (a longer log): slurmd and the running task killed with -9 mid-task; Slurm marks the node down and
#     requeues the task when slurmd is back; the same bundles, no temporary folder left;
#  4. a second `make fleet` submits nothing; one row's changed options re-run that row and its
#     building's merge only;
#  5. a task cancelled by Slurm shows as slurm-failed, told apart from our own failures;
#  6. on both engines each building's mapped logs are merged into OUT/<building>/merged (the
#     policy: afterany, the failed rows listed in the merged manifest's left_out), identical
#     between the engines.
# Exit 77 (CTest: skipped) when not root or Slurm is not installed, unless STRATA_REQUIRE_SLURM=1.
set -euo pipefail
src=$(cd "$1" && pwd) bin=$(cd "$2" && pwd) scratch=$3
here=$(cd "$(dirname "$0")" && pwd)
need=(slurmctld slurmd sbatch squeue scontrol munged mungekey)
for t in "${need[@]}"; do
  if ! command -v "$t" >/dev/null; then
    echo "fleet_slurm_test: $t not installed (make deps installs Slurm)"
    [ -n "${STRATA_REQUIRE_SLURM:-}" ] && exit 1
    exit 77
  fi
done
if [ "$(id -u)" -ne 0 ]; then
  echo "fleet_slurm_test: the one-node Slurm runs as root"
  [ -n "${STRATA_REQUIRE_SLURM:-}" ] && exit 1
  exit 77
fi

rm -rf "$scratch"
mkdir -p "$scratch"
scratch=$(cd "$scratch" && pwd)
source "$here/slurm_cluster.sh"
trap 'slurm_stop' EXIT
unset MAKEFLAGS MFLAGS MAKELEVEL
t0=$SECONDS
fail() { echo "FAIL: $*" >&2; exit 1; }
note() { echo "[$((SECONDS - t0)) s] $*"; }

# ---- the logs: two buildings of the bundled ward world, laser only, short ---------------------
logs=$scratch/logs
make_log() {  # make_log NAME SEED SECONDS
  "$bin/strata-sim" "$src/examples/ward.json" --no-rgbd --seed "$2" --max-duration "$3" \
    --out "$logs/$1" >/dev/null 2>&1 || fail "strata-sim $1"
}
make_log east-1 1 12 & make_log east-2 2 10 & wait
make_log east-3 3 14 & make_log west-1 4 10 & wait
make_log west-2 5 12 & make_log east-long 6 90 & wait
printf 'FLASER 3 1.0 1.0 1.0 0 0 0 0 0 0 1.0 host 0\nFLASER 3 1.0 x 1.0 0 0 0 0 0 0 2.0 host 0\n' \
  > "$logs/broken.clf"
fleet=$scratch/fleet.tsv
{
  printf '# strata.fleet 1\n# building\tlog\toptions\n'
  printf 'east\tlogs/east-1\n'
  printf 'east\tlogs/east-2\tPIPELINE=laser\n'
  printf 'east\tlogs/broken.clf\n'
  printf 'west\tlogs/west-1\n'
  printf 'east\tlogs/east-3\n'
  printf 'west\tlogs/west-2\tSLURM_MEM_MB=2000\n'
} > "$fleet"
good=(east/east-1 east/east-2 east/east-3 west/west-1 west/west-2)
note "logs made"

fleet_make() {  # fleet_make OUT ARGS... (make's exit code is returned)
  local out=$1; shift
  make --no-print-directory -C "$src" -o build -o tools BIN="$bin" FLEET="$fleet" OUT="$out" "$@"
}
same_bundle() {  # same_bundle A B
  diff -r -q -x resources.json -x report.html "$1" "$2" >/dev/null || {
    diff -r -q -x resources.json -x report.html "$1" "$2" | head -5 >&2
    fail "$1 and $2 differ"
  }
}
same_merge() {  # same_merge A B: as same_bundle, but for Make's options stamps (*.opts), which
  # hold the command line and so OUT's own path to its left-out file
  diff -r -q -x resources.json -x report.html -x '*.opts' "$1" "$2" >/dev/null || {
    diff -r -q -x resources.json -x report.html -x '*.opts' "$1" "$2" | head -5 >&2
    fail "$1 and $2 differ"
  }
}
no_temporaries() {
  local left
  left=$(find "$1" -name '.*.tmp.*' -o -name '.*.old.*' | head -5)
  [ -z "$left" ] || fail "temporary folders left: $left"
}
check_status() {  # check_status OUT: the five good rows done, the corrupt one failed by us
  local out=$1 status
  status=$(fleet_make "$out" fleet-status || true)
  echo "$status"
  [ "$(grep -c ' done ' <<<"$status")" = 7 ] || fail "five rows and two merges done expected"
  grep -q "^east *broken *failed *1 .*strata-import: error: .*broken.clf:2: " <<<"$status" ||
    fail "the corrupt row's status has no importer error naming broken.clf:2"
  python3 - "$out/fleet.json" <<'PY' || fail "fleet.json"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["format"] == "strata.fleet-status" and j["version"] == 1, j
states = {r["building"] + "/" + r["name"]: r for r in j["rows"]}
assert states["east/broken"]["state"] == "failed" and states["east/broken"]["exit_code"] == 1
for k, r in states.items():
    if k != "east/broken":
        assert r["state"] == "done" and r["wall_s"] > 0 and r["peak_mib"] > 0, r
merges = {m["building"]: m for m in j["merges"]}
assert merges["east"]["state"] == "done", merges
assert merges["east"]["sessions"] == ["east-1", "east-2", "east-3"], merges["east"]
assert merges["east"]["left_out"] == ["broken"], merges["east"]
assert merges["west"]["state"] == "done" and merges["west"]["left_out"] == [], merges["west"]
PY
  # The merged bundles: every mapped log a session, the failed row in the manifest's left_out.
  python3 - "$out" <<'PY' || fail "merged manifests"
import json, sys
out = sys.argv[1]
for building, names, left in (("east", 3, ["broken"]), ("west", 2, [])):
    m = json.load(open(f"{out}/{building}/merged/manifest.json"))
    assert m["format"] == "strata.bundle", m["format"]
    assert len(m["sessions"]) == names, (building, m["sessions"])
    assert [r["name"] for r in m["left_out"]] == left, (building, m["left_out"])
    for r in m["left_out"]:
        assert r["state"] == "failed" and "broken.clf:2:" in r["error"], r
PY
}

# ---- the reference: `make map` on each log alone, at the same depth as the fleet's bundles -------
map_alone() {  # map_alone BUILDING/NAME
  local b=${1%/*} n=${1#*/} opts=()
  [ "$n" = east-2 ] && opts=(PIPELINE=laser)
  make --no-print-directory -C "$src" -o build -o tools BIN="$bin" map DATA="$logs/$n" \
    OUT="$scratch/alone/$b/$n" "${opts[@]}" >"$scratch/alone-$n.log" 2>&1 ||
    fail "make map on $n alone (log: $scratch/alone-$n.log)"
}
map_alone east/east-1 & map_alone east/east-2 & wait
map_alone east/east-3 & map_alone west/west-1 & wait
map_alone west/west-2 & map_alone east/east-long & wait
note "five logs mapped alone"

# ---- 1. local engine --------------------------------------------------------------------------
if fleet_make "$scratch/local" fleet JOBS=2 >"$scratch/local.log" 2>&1; then
  fail "make fleet must fail when a row fails"
fi
for g in "${good[@]}"; do same_bundle "$scratch/alone/$g" "$scratch/local/$g"; done
[ ! -e "$scratch/local/east/broken" ] || fail "the corrupt row left a bundle"
no_temporaries "$scratch/local"
check_status "$scratch/local"
note "local engine: 5 bundles as alone, the corrupt row failed"

# ---- 2. Slurm engine --------------------------------------------------------------------------
slurm_start "$scratch/slurm"
note "slurm up: $(sinfo -h -o '%P %T %c')"
fleet_make "$scratch/slurm-out" fleet ENGINE=slurm FLEET_WAIT=150 >"$scratch/slurm.log" 2>&1 ||
  { cat "$scratch/slurm.log"; fail "make fleet ENGINE=slurm"; }
grep -c "job array" "$scratch/slurm.log" | grep -qx 2 || fail "one job array per building expected"
for g in "${good[@]}"; do same_bundle "$scratch/alone/$g" "$scratch/slurm-out/$g"; done
grep -q "building east: merge job [0-9]* after array" "$scratch/slurm.log" ||
  fail "a merge job after building east's array expected"
no_temporaries "$scratch/slurm-out"
check_status "$scratch/slurm-out"
for b in east west; do same_merge "$scratch/local/$b/merged" "$scratch/slurm-out/$b/merged"; done
note "slurm engine: 5 bundles as alone, the corrupt row failed, the merges as local"

# ---- 4. resubmission submits nothing; a changed row re-runs alone ------------------------------
fleet_make "$scratch/slurm-out" fleet ENGINE=slurm >"$scratch/again.log" 2>&1 || fail "second fleet"
grep -q "nothing to submit" "$scratch/again.log" || { cat "$scratch/again.log"; fail "resubmitted"; }
[ -z "$(squeue -h)" ] || fail "jobs queued by a second make fleet"
sed -i 's|^west\tlogs/west-1$|west\tlogs/west-1\tLASER_MATCH_OPTS=--keyframe-distance 0.3|' "$fleet"
fleet_make "$scratch/slurm-out" fleet ENGINE=slurm FLEET_WAIT=120 >"$scratch/changed.log" 2>&1 ||
  { cat "$scratch/changed.log"; fail "changed fleet"; }
grep -q "building west: job array [0-9]* over rows 3 " "$scratch/changed.log" ||
  { cat "$scratch/changed.log"; fail "only the changed row (3) should be submitted"; }
[ "$(grep -c 'job array' "$scratch/changed.log")" = 1 ] || fail "only building west resubmitted"
grep -q "building west: merge job" "$scratch/changed.log" || fail "west's merge not re-run"
! grep -q "building east: merge job" "$scratch/changed.log" || fail "east's merge re-run"
fleet_make "$scratch/slurm-out" fleet-status >/dev/null 2>&1 || true
python3 - "$scratch/slurm-out/fleet.json" <<'PY' || fail "changed row not done"
import json, sys
j = json.load(open(sys.argv[1]))
rows = {r["name"]: r for r in j["rows"]}
assert rows["west-1"]["state"] == "done", rows["west-1"]
merges = {m["building"]: m for m in j["merges"]}
assert merges["west"]["state"] == "done", merges["west"]
assert merges["west"]["dropped_options"] == ["west-1: LASER_MATCH_OPTS=--keyframe-distance 0.3"], merges
PY
sed -i 's|\tLASER_MATCH_OPTS=--keyframe-distance 0.3$||' "$fleet"
note "resubmission: nothing; changed row: only it and its building's merge"

# ---- 3. fault: slurmd and the running task killed with -9 ---------------------------------------
# A row long enough to be killed in its middle on an idle machine (a 90-s log).
fleet=$scratch/fleet-fault.tsv
printf '# strata.fleet 1\neast\tlogs/east-long\n' > "$fleet"
out=$scratch/fault
fleet_make "$out" fleet ENGINE=slurm >"$scratch/fault.log" 2>&1 || fail "fault submit"
# The row's record by its own name (a glob would also catch an atomic write's temporary file,
# renamed away before it is read).
running=""
for i in $(seq 1 150); do
  record=$out/.fleet/rows/east/east-long.json
  grep -q '"state": "running"' "$record" 2>/dev/null && pgrep -f "OUT=$out/" >/dev/null &&
    running=$record && break
  sleep 0.2
done
[ -n "$running" ] || fail "no task started"
job=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["job"])' "$running")
# The node is lost at once: its job steps first (a live slurmstepd would report the task's death
# to slurmctld as the job's own failure), slurmd, then the task's processes.
slurm_kill_node_and_steps
pkill -9 -f "strata-fleet run-row $fleet --out $out" || true
pkill -9 -f "OUT=$out/" || true
note "killed slurmd and task $job"
for i in $(seq 1 60); do
  sinfo -h -o %T | grep -q '^down' && break
  sleep 1
done
sinfo -h -o %T | grep -q '^down' || fail "the node was not marked down"
note "node down: $(sinfo -h -o '%T %E')"
slurm_restart_node
for i in $(seq 1 60); do
  scontrol show job -o "$job" | grep -q 'Restarts=[1-9]' && break
  sleep 1
done
scontrol show job -o "$job" | grep -q 'Restarts=[1-9]' || fail "task $job was not requeued"
# A requeued job waits out Slurm's hold (about 120 s) before it is eligible again; the site's
# admin (here the test) may release it at once: every task of the arrays the kill requeued.
for array in $(squeue -h -t PD -o %F | sort -u); do
  scontrol update JobId="$array" StartTime=now >/dev/null 2>&1 || true
done
"$bin/strata-fleet" wait "$fleet" --out "$out" --repo "$src" --bin "$bin" --timeout 150 ||
  fail "the fleet did not finish after the fault"
same_bundle "$scratch/alone/east/east-long" "$out/east/east-long"
no_temporaries "$out"
fleet_make "$out" fleet-status >/dev/null 2>&1 || fail "the fault row is not done"
note "fault: task $job requeued ($(scontrol show job -o "$job" | grep -o 'Restarts=[0-9]*')), bundles as alone"
# ---- 5. Slurm's own ending of a task is told apart from ours ------------------------------------
fleet=$scratch/fleet-one.tsv
printf '# strata.fleet 1\neast\tlogs/east-long\n' > "$fleet"
out=$scratch/cancel
fleet_make "$out" fleet ENGINE=slurm >"$scratch/cancel.log" 2>&1 || fail "cancel submit"
for i in $(seq 1 150); do
  grep -q '"state": "running"' "$out/.fleet/rows/east/east-long.json" 2>/dev/null && break
  sleep 0.2
done
scancel --full "$(squeue -h -o %F | head -1)"
"$bin/strata-fleet" wait "$fleet" --out "$out" --repo "$src" --bin "$bin" --timeout 60 || true
status=$(fleet_make "$out" fleet-status 2>&1 || true)
echo "$status"
grep -q "^east *east-long *slurm-failed .*Slurm CANCELLED" <<<"$status" ||
  fail "a cancelled task must show as slurm-failed (Slurm CANCELLED)"
note "cancelled task: slurm-failed"
echo "fleet_slurm_test: passed in $((SECONDS - t0)) s"
