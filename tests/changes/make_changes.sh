#!/usr/bin/env bash
# The change layer suite's fixture: the second session of the ward (seed 2, after
# examples/moves/ward_rearranged.json: the same route, furniture moved) added to the e2e suite's
# ward bundle (seed 1) by `make map BASE=` as a user runs it (top Makefile, `-o tools`: the
# calling build tree's tools as they are).
#   make_changes.sh SOURCE_DIR BUILD_DIR ROOT WARD_BUNDLE
# Writes ROOT/log-b (the log), ROOT/bundle (the two-session bundle), ROOT/bundle.log (make's
# output) and ROOT/bundle.time (GNU time). Every run starts from nothing.
set -euo pipefail
src=$1 build=$2 root=$3 ward=$4
rm -rf "$root"
mkdir -p "$root"
cd "$src"
"$build/bin/strata-sim" examples/ward.json --moves examples/moves/ward_rearranged.json --seed 2 \
  --out "$root/log-b" >"$root/log-b.log" 2>&1 || { tail -n 20 "$root/log-b.log"; exit 1; }
# The caller's make (make test -> ctest) must not hand its jobserver to this one.
if ! env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL /usr/bin/time -v -o "$root/bundle.time" \
     make --no-print-directory -j2 -o tools map BUILD="$build" OUT="$root/bundle" \
     DATA="$root/log-b" BASE="$ward" >"$root/bundle.log" 2>&1; then
  tail -n 60 "$root/bundle.log"
  echo "make_changes: make map DATA=$root/log-b BASE=$ward failed (log: $root/bundle.log)"
  exit 1
fi
grep -E '^map:' "$root/bundle.log" || true
grep -E 'Elapsed|Maximum resident' "$root/bundle.time" || true
