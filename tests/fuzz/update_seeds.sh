#!/usr/bin/env bash
# Rewrites tests/fuzz/corpus/<target>/seed-* from the replay executables of a build folder.
set -euo pipefail
build=${1:?usage: update_seeds.sh BUILD_DIR}
here=$(cd "$(dirname "$0")" && pwd)
for replay in "$build"/bin/fuzz_*_replay; do
  target=$(basename "$replay"); target=${target#fuzz_}; target=${target%_replay}
  rm -f "$here/corpus/$target"/seed-*
  "$replay" --write-seeds "$here/corpus/$target"
done
