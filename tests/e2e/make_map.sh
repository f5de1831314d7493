#!/usr/bin/env bash
# The e2e suite's fixtures: `make map` as a user runs it (top Makefile, `-o tools` so the tools of
# the calling build tree are used as they are), into one bundle folder that the tests then read.
#   make_map.sh SOURCE_DIR BUILD_DIR OUT JOBS [DATA_RELATIVE]
# JOBS is make's -j and every stage's thread count (STRATA_THREADS): the fixture uses the
# processors CTest gives it.
# DATA_RELATIVE is a path under STRATA_DATA (default SOURCE_DIR/../shared/data); without it the
# bundled simulated ward is mapped. When that data is missing the fixture makes nothing (the
# tests then skip, or fail under STRATA_REQUIRE_DATA=1). The make log goes to OUT.log and the
# run's CPU time and peak memory (GNU time) to OUT.time. STRATA_E2E_KEEP=1 keeps an existing OUT
# (make then re-runs only what changed); by default every run starts from nothing.
set -euo pipefail
src=$1 build=$2 out=$3 jobs=$4 data_rel=${5:-}
data=
if [ -n "$data_rel" ]; then
  root=${STRATA_DATA:-$src/../shared/data}
  data=$root/$data_rel
  if [ ! -e "$data" ]; then
    echo "make_map: $data missing: no bundle made"
    rm -rf "$out"
    exit 0
  fi
fi
[ -n "${STRATA_E2E_KEEP:-}" ] || rm -rf "$out"
mkdir -p "$(dirname "$out")"
cd "$src"
# The caller's make (make test -> ctest) must not hand its jobserver to this one.
if ! env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL STRATA_THREADS="$jobs" /usr/bin/time -v -o "$out.time" \
     make --no-print-directory -j"$jobs" -o tools map BUILD="$build" OUT="$out" DATA="$data" \
     >"$out.log" 2>&1; then
  tail -n 60 "$out.log"
  echo "make_map: make map DATA=$data failed (log: $out.log)"
  exit 1
fi
grep -E '^map:' "$out.log" || true
grep -E 'User time|System time|Elapsed|Maximum resident' "$out.time" || true
