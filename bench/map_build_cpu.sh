#!/usr/bin/env bash
# The compile step of a newcomer's first `make map`, measured: a fresh build folder configured as
# the Makefile does (Release, no ccache), the targets given, each compile and link step
# run under GNU time so that its CPU seconds (user + system) are summed whatever the machine's load.
#   bench/map_build_cpu.sh BUILD_DIR TARGET...
# e.g. the targets of the ward's `make map`: bench/map_build_cpu.sh /tmp/b $(make -s print-map-tools)
# Prints one line per step (CPU s, step) sorted by cost, then the units compiled, the link steps,
# their CPU seconds and the wall time. Run it under `nice -n 10` on a shared machine.
set -euo pipefail
build=$1
shift
targets=("$@")
src=$(cd "$(dirname "$0")/.." && pwd)
log=$(mktemp)
launcher=$(mktemp)
trap 'rm -f "$log" "$launcher"' EXIT
cat >"$launcher" <<LAUNCH
#!/usr/bin/env bash
out=step; prev=
for a in "\$@"; do [ "\$prev" = -o ] && out=\$a; prev=\$a; done
exec /usr/bin/time -f "%U %S \$out" -a -o "$log" "\$@"
LAUNCH
chmod +x "$launcher"
rm -rf "$build"
export CCACHE_DISABLE=1
cmake -S "$src" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" -DCMAKE_C_COMPILER_LAUNCHER="$launcher" \
  -DCMAKE_CXX_LINKER_LAUNCHER="$launcher" >/dev/null
start=$(date +%s)
cmake --build "$build" -j 2 --target "${targets[@]}" >/dev/null
end=$(date +%s)
awk '{printf "%8.1f %s\n", $1 + $2, $3}' "$log" | sort -rn
awk '{cpu = $1 + $2; if ($3 ~ /\.o$/) {n++; c += cpu} else {l++; lc += cpu}}
     END {printf "compile units: %d, %.0f CPU s; link steps: %d, %.0f CPU s; total %.0f CPU s\n",
          n, c, l, lc, c + lc}' "$log"
echo "wall: $((end - start)) s; load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
