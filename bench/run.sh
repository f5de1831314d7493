#!/usr/bin/env bash
# bench/run.sh BIN_DIR [OUT_DIR] — run every benchmark and write OUT_DIR/results.json and
# OUT_DIR/results.txt (OUT_DIR defaults to bench/ beside this script). Called by `make bench`.
#
#  1. Every executable BIN_DIR/*_bench, in name order. A Google Benchmark executable (it knows
#     --benchmark_out) writes its JSON report to a scratch file (embedded verbatim) and its
#     console table and own figures to stdout (kept as text); any other harness is run bare and
#     its stdout embedded as JSON when it is a JSON object, as text otherwise.
#  2. The whole laser pipeline (import -> match -> loopclose -> optimize -> rasterize -> bundle)
#     on $STRATA_DATA/carmen/mit-csail/mit-csail.clf through pipelines/run.mk, from an empty
#     output folder, timed end to end and per stage (wall seconds and peak RSS per stage).
#
# Environment: STRATA_DATA (data root, default ../shared/data beside the checkout),
# BENCH_ARGS (extra arguments for every Google Benchmark executable, e.g.
# --benchmark_filter=...), BENCH_ONLY (space-separated executable names to run; default all),
# BENCH_PIPELINE=0 (skip the laser pipeline). Plain bash and coreutils only: no jq or python.
# Timings are never asserted; a failing benchmark is recorded with its exit code and the run
# goes on, and the script exits 1 at the end if any benchmark or the pipeline failed.
set -euo pipefail

usage() {
  echo "usage: bench/run.sh BIN_DIR [OUT_DIR]" >&2
  exit 2
}
[[ $# -ge 1 && $# -le 2 ]] || usage
BIN=$(cd "$1" 2>/dev/null && pwd) || {
  echo "bench/run.sh: $1: not a folder (expected the build's bin folder)" >&2
  exit 1
}
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
OUT_DIR=${2:-$SRC/bench}
mkdir -p "$OUT_DIR"
OUT_DIR=$(cd "$OUT_DIR" && pwd)
STRATA_DATA=${STRATA_DATA:-$SRC/../shared/data}
STRATA_DATA=$(cd "$STRATA_DATA" 2>/dev/null && pwd || echo "$STRATA_DATA")
export STRATA_DATA STRATA_SOURCE_DIR=$SRC
PIPELINE_TARGET_S=10

SCRATCH=$(mktemp -d "${TMPDIR:-/tmp}/strata-bench.XXXXXX")
trap 'rm -rf "$SCRATCH"' EXIT

# ---- helpers ---------------------------------------------------------------------------------
# json_string < text: the text as one JSON string (control characters other than \n and \t
# dropped).
json_string() {
  LC_ALL=C tr -d '\000-\010\013\014\016-\037' |
    LC_ALL=C sed -e 's/\\/\\\\/g' -e 's/"/\\"/g' -e 's/\t/\\t/g' |
    LC_ALL=C awk 'BEGIN { ORS = ""; printf "\"" } { if (NR > 1) print "\\n"; print } END { printf "\"" }'
}
# is_json_object FILE: the file starts with '{' and ends with '}' (whitespace aside) — enough to
# tell a complete Google Benchmark report from a truncated one.
is_json_object() {
  [[ -s $1 ]] || return 1
  local first last
  first=$(LC_ALL=C tr -d ' \t\r\n' <"$1" | head -c 1)
  last=$(LC_ALL=C tr -d ' \t\r\n' <"$1" | tail -c 1)
  [[ $first == "{" && $last == "}" ]]
}
now_ns() { date +%s%N; }
seconds_between() { # start_ns end_ns -> seconds with 3 decimals
  local d=$(($2 - $1))
  printf '%d.%03d' $((d / 1000000000)) $(((d / 1000000) % 1000))
}
# stage_figures FILE: "wall_s peak_kib cpu_s" from a stage's "%e %M %U %S" line (0 if absent).
stage_figures() {
  awk 'NF >= 4 { printf "%s %d %.2f\n", $1, $2, $3 + $4; ok = 1 } END { if (!ok) print "0 0 0" }' "$1"
}
loadavg() { cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo "unknown"; }

# ---- the machine -----------------------------------------------------------------------------
NPROC=$(nproc)
CPU_MODEL=$(grep -m1 '^model name' /proc/cpuinfo 2>/dev/null | sed 's/^[^:]*: *//' || true)
CPU_MODEL=${CPU_MODEL:-unknown}
MEM_KB=$(grep -m1 '^MemTotal' /proc/meminfo 2>/dev/null | awk '{print $2}' || echo 0)
DATE=$(date -u +%Y-%m-%dT%H:%M:%SZ)
COMMIT=$(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown)
LOAD_START=$(loadavg)
echo "bench: $NPROC cores, $CPU_MODEL, load average $LOAD_START, commit $COMMIT"

failed=0
declare -a NAMES=() KINDS=() CODES=() WALLS=()

# ---- 1. the *_bench executables --------------------------------------------------------------
shopt -s nullglob
for exe in "$BIN"/*_bench; do
  [[ -f $exe && -x $exe ]] || continue
  name=$(basename "$exe")
  if [[ -n ${BENCH_ONLY:-} && " $BENCH_ONLY " != *" $name "* ]]; then continue; fi
  kind=harness
  # Google Benchmark may be linked dynamically: look for its entry point's name.
  if grep -q -a 'RunSpecifiedBenchmarks' "$exe"; then kind=gbench; fi
  echo "bench: $name ($kind), load average $(loadavg)"
  start=$(now_ns)
  code=0
  if [[ $kind == gbench ]]; then
    # shellcheck disable=SC2086
    (cd "$SRC" && "$exe" --benchmark_out="$SCRATCH/$name.json" --benchmark_out_format=json \
      ${BENCH_ARGS:-}) >"$SCRATCH/$name.txt" 2>"$SCRATCH/$name.err" || code=$?
  else
    (cd "$SRC" && "$exe") >"$SCRATCH/$name.txt" 2>"$SCRATCH/$name.err" || code=$?
    if is_json_object "$SCRATCH/$name.txt"; then cp "$SCRATCH/$name.txt" "$SCRATCH/$name.json"; fi
  fi
  end=$(now_ns)
  wall=$(seconds_between "$start" "$end")
  [[ $code -eq 0 ]] || {
    failed=1
    echo "bench: $name exited with $code (stderr in results.json)" >&2
  }
  echo "bench: $name done in $wall s"
  NAMES+=("$name") KINDS+=("$kind") CODES+=("$code") WALLS+=("$wall")
done

# ---- 2. the laser pipeline on mit-csail -------------------------------------------------------
PIPE_STATUS=skipped PIPE_WALL=null PIPE_CODE=null
CLF=$STRATA_DATA/carmen/mit-csail/mit-csail.clf
STAGES=(strata-import strata-match strata-loopclose strata-optimize strata-rasterize strata-bundle)
if [[ ${BENCH_PIPELINE:-1} != 0 ]]; then
  if [[ ! -f $CLF ]]; then
    PIPE_STATUS="missing $CLF"
    echo "bench: $CLF not found (set STRATA_DATA): laser pipeline skipped" >&2
  else
    # Each stage binary behind a wrapper that records its wall time and peak memory.
    WRAP=$SCRATCH/bin
    mkdir -p "$WRAP" "$SCRATCH/stage-times"
    for tool in "${STAGES[@]}"; do
      if [[ ! -x $BIN/$tool ]]; then
        echo "bench: $BIN/$tool missing: build it first" >&2
        exit 1
      fi
      cat >"$WRAP/$tool" <<EOF
#!/usr/bin/env bash
if [[ -x /usr/bin/time ]]; then
  exec /usr/bin/time -f '%e %M %U %S' -o "$SCRATCH/stage-times/$tool" "$BIN/$tool" "\$@"
fi
start=\$(date +%s%N); code=0; "$BIN/$tool" "\$@" || code=\$?
end=\$(date +%s%N); d=\$((end - start))
printf '%d.%03d 0 0 0\n' \$((d / 1000000000)) \$(((d / 1000000) % 1000)) >"$SCRATCH/stage-times/$tool"
exit \$code
EOF
      chmod +x "$WRAP/$tool"
    done
    echo "bench: laser pipeline on $CLF, load average $(loadavg)"
    start=$(now_ns)
    PIPE_CODE=0
    # Run alone: no flags or jobserver inherited from a calling make (`make -j bench`).
    (cd "$SRC" && env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make --no-print-directory -f pipelines/run.mk BIN="$WRAP" OUT="$SCRATCH/laser" \
      DATA="$CLF" PIPELINE=laser bundle) >"$SCRATCH/pipeline.txt" 2>&1 || PIPE_CODE=$?
    end=$(now_ns)
    PIPE_WALL=$(seconds_between "$start" "$end")
    if [[ $PIPE_CODE -eq 0 ]]; then PIPE_STATUS=ok; else
      PIPE_STATUS=failed
      failed=1
      echo "bench: laser pipeline failed ($PIPE_CODE):" >&2
      tail -n 20 "$SCRATCH/pipeline.txt" >&2
    fi
    echo "bench: laser pipeline $PIPE_WALL s (target $PIPELINE_TARGET_S s)"
  fi
fi
LOAD_END=$(loadavg)
# The stages' summed CPU seconds: the steadier figure on a shared, loaded machine.
PIPE_CPU=null
if [[ $PIPE_STATUS == ok ]]; then
  PIPE_CPU=$(cat "$SCRATCH"/stage-times/* | awk 'NF >= 4 { t += $3 + $4 } END { printf "%.2f", t }')
fi

# ---- 3. results.json -------------------------------------------------------------------------
J=$SCRATCH/results.json
{
  printf '{\n  "format": "strata-bench-results",\n  "version": 1,\n'
  printf '  "machine": {"nproc": %d, "cpu_model": %s, "mem_total_kib": %d, ' \
    "$NPROC" "$(printf '%s' "$CPU_MODEL" | json_string)" "${MEM_KB:-0}"
  printf '"date": "%s", "commit": "%s", "load_average_start": "%s", "load_average_end": "%s"},\n' \
    "$DATE" "$COMMIT" "$LOAD_START" "$LOAD_END"
  printf '  "benchmarks": {'
  for i in "${!NAMES[@]}"; do
    n=${NAMES[$i]}
    [[ $i -eq 0 ]] || printf ','
    printf '\n    "%s": {"kind": "%s", "exit_code": %d, "wall_s": %s,\n' \
      "$n" "${KINDS[$i]}" "${CODES[$i]}" "${WALLS[$i]}"
    printf '      "console": %s,\n' "$(json_string <"$SCRATCH/$n.txt")"
    printf '      "stderr": %s,\n' "$(tail -c 4000 "$SCRATCH/$n.err" | json_string)"
    printf '      "report": '
    if is_json_object "$SCRATCH/$n.json" 2>/dev/null; then cat "$SCRATCH/$n.json"; else printf 'null'; fi
    printf '}'
  done
  printf '\n  },\n'
  printf '  "laser_pipeline": {"data": "carmen/mit-csail/mit-csail.clf", "status": %s, ' \
    "$(printf '%s' "$PIPE_STATUS" | json_string)"
  printf '"exit_code": %s, "wall_s": %s, "cpu_s": %s, "target_s": %d, "stages": {' \
    "$PIPE_CODE" "$PIPE_WALL" "$PIPE_CPU" "$PIPELINE_TARGET_S"
  first=1
  for tool in "${STAGES[@]}"; do
    f=$SCRATCH/stage-times/$tool
    [[ -s $f ]] || continue
    read -r s kib cpu_s <<<"$(stage_figures "$f")"
    [[ $first -eq 1 ]] || printf ', '
    first=0
    printf '"%s": {"wall_s": %s, "cpu_s": %s, "peak_rss_kib": %s}' "${tool#strata-}" "$s" "$cpu_s" "$kib"
  done
  printf '}}\n}\n'
} >"$J"

# ---- 4. results.txt --------------------------------------------------------------------------
T=$SCRATCH/results.txt
{
  echo "Strata benchmarks (strata-bench-results v1)"
  echo "date $DATE  commit $COMMIT"
  echo "machine: $NPROC cores, $CPU_MODEL, $((${MEM_KB:-0} / 1024)) MiB"
  echo "load average (1, 5, 15 min): $LOAD_START at start, $LOAD_END at end"
  echo
  printf '%-28s %-8s %6s %10s\n' "benchmark" "kind" "exit" "wall_s"
  for i in "${!NAMES[@]}"; do
    printf '%-28s %-8s %6s %10s\n' "${NAMES[$i]}" "${KINDS[$i]}" "${CODES[$i]}" "${WALLS[$i]}"
  done
  echo
  echo "laser pipeline on mit-csail.clf: $PIPE_STATUS, $PIPE_WALL s end to end, $PIPE_CPU s CPU (target < $PIPELINE_TARGET_S s)"
  if [[ $PIPE_STATUS == ok ]]; then
    printf '  %-12s %8s %8s %10s\n' "stage" "wall_s" "cpu_s" "peak_MiB"
    for tool in "${STAGES[@]}"; do
      f=$SCRATCH/stage-times/$tool
      [[ -s $f ]] || continue
      read -r s kib cpu_s <<<"$(stage_figures "$f")"
      printf '  %-12s %8s %8s %10s\n' "${tool#strata-}" "$s" "$cpu_s" "$((kib / 1024))"
    done
  fi
  for i in "${!NAMES[@]}"; do
    echo
    echo "==== ${NAMES[$i]} (exit ${CODES[$i]}, ${WALLS[$i]} s)"
    cat "$SCRATCH/${NAMES[$i]}.txt"
  done
} >"$T"

# Both files replace the old ones only once complete (rename within OUT_DIR).
cp "$J" "$OUT_DIR/.results.json.tmp" && mv -f "$OUT_DIR/.results.json.tmp" "$OUT_DIR/results.json"
cp "$T" "$OUT_DIR/.results.txt.tmp" && mv -f "$OUT_DIR/.results.txt.tmp" "$OUT_DIR/results.txt"
echo "bench: wrote $OUT_DIR/results.json and $OUT_DIR/results.txt"
exit $failed
