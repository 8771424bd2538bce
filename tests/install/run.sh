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
DANGERFIELD_DATA_DIR="$prefix/share/dangerfield" "$work/build/with_sim"
"$work/build/with_cell"
"$work/build/with_io" | tee "$work/with_io.txt"
grep -q "from $prefix/share/dangerfield/robots/irb140/irb140.yaml" "$work/with_io.txt" ||
  { echo "with_io did not read the install's robot"; exit 1; }
# The installed CLI finds the robots beside it, by name.
"$prefix/bin/dangerfield" robot irb140 | grep -q '"dof": 6' ||
  { echo "the installed CLI did not find its robots"; exit 1; }
# The installed Python package (when the build has it) imports from the
# moved install and finds the install's robots.
pydir=$(sed -n 's/^DANGERFIELD_PYTHON_INSTALL_DIR:STRING=//p' "$build/CMakeCache.txt")
if [ -n "$pydir" ] && grep -q '^DANGERFIELD_PYTHON:BOOL=ON' "$build/CMakeCache.txt"; then
  PYTHONPATH="$prefix/$pydir" /usr/bin/python3 -c "
import dangerfield, sys
assert dangerfield.__file__.startswith('$prefix/'), dangerfield.__file__
assert dangerfield.data_dir() == '$prefix/share/dangerfield', dangerfield.data_dir()
robot = dangerfield.load_robot('irb140')
r = dangerfield.evaluate(robot, [0.3, 0.2, -0.1, 0, 0.5, 0], None, [dangerfield.Sphere([0.8, 0.25, 1.5], 0.12)])
assert r.sdf > 0 and robot.dof == 6
print('the installed Python package', dangerfield.__version__, 'from', dangerfield.__file__)
" || { echo "the installed Python package did not work from the moved install"; exit 1; }
fi
echo "installed, moved and used from $prefix"
