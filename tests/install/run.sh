#!/bin/sh
# Installs the build tree BUILD into a temporary prefix and moves the install
# elsewhere (a relocated install must still work), then builds and runs the
# downstream project of this folder against it, and runs the installed CLI:
# both must use the install's data, not the source tree's.
# Usage: run.sh BUILD_DIR
set -eu
build=$1
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
step() { log=$work/$1.log; shift; "$@" > "$log" 2>&1 || { cat "$log"; exit 1; }; }
step install cmake --install "$build" --prefix "$work/first"
mv "$work/first" "$work/moved"
prefix=$work/moved
step configure cmake -S "$here" -B "$work/build" -DCMAKE_PREFIX_PATH="$prefix"
step build cmake --build "$work/build"
"$work/build/core_only"
"$work/build/with_io" | tee "$work/with_io.txt"
grep -q "from $prefix/share/dangerfield/robots/irb140/irb140.yaml" "$work/with_io.txt" ||
  { echo "with_io did not read the install's robot"; exit 1; }
# The installed CLI finds the robots beside it, by name.
"$prefix/bin/dangerfield" robot irb140 | grep -q '"dof": 6' ||
  { echo "the installed CLI did not find its robots"; exit 1; }
echo "installed, moved and used from $prefix"
