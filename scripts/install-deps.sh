#!/usr/bin/env bash
# Installs the Debian 12 packages dangerfield needs, only those missing, and
# the replay viewer's npm packages (viewer/package-lock.json, with npm ci).
# Runs apt-get as root, or through sudo; prints what to run otherwise.
set -euo pipefail

packages=(
  # build
  g++ make cmake pkg-config
  # core and tools
  libeigen3-dev liburdfdom-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  # mesh files of static obstacles (STL, OBJ, ...)
  libassimp-dev
  # device drivers (EGM is protobuf)
  libprotobuf-dev protobuf-compiler
  # fuzzing (libFuzzer comes with clang)
  clang
  # tests and benchmarks (FCL and KDL are test-only references)
  libgtest-dev libgmock-dev libbenchmark-dev libfcl-dev liborocos-kdl-dev
  # a test counts the files a run opens
  strace
  # figures (run with the system interpreter /usr/bin/python3)
  python3-matplotlib
  # the Python module (pybind11, against /usr/bin/python3 and its numpy) and its tests
  pybind11-dev python3-pybind11 python3-numpy python3-pytest
  # pip install . (setuptools drives CMake) and the type stubs (stubgen, mypy)
  python3-setuptools python3-wheel python3-venv python3-pip python3-mypy mypy
  # the replay viewer's browser test (headless)
  chromium
  # campaigns: the worst-case search (NLopt) and the one-node Slurm cluster of the tests
  libnlopt-cxx-dev slurm-wlm munge
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
# Node.js and npm (the viewer's bundler): any install will do, Debian's or another.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  missing+=(nodejs npm)
fi

if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#packages[@]} Debian packages present"
else
  echo "deps: installing ${missing[*]}"
  if [ "$(id -u)" -eq 0 ]; then
    sudo=()
  elif command -v sudo >/dev/null 2>&1; then
    sudo=(sudo)
  else
    echo "deps: not root and no sudo; as root run:" >&2
    echo "  apt-get update && apt-get install -y --no-install-recommends ${missing[*]}" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update
  "${sudo[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
fi

# The viewer's packages, exactly as locked, when the lock changed.
viewer="$(dirname "$0")/../viewer"
stamp="$viewer/node_modules/.package-lock.json"
if [ ! -f "$stamp" ] || [ "$viewer/package-lock.json" -nt "$stamp" ]; then
  echo "deps: npm ci in viewer/"
  # esbuild needs no install script: its binary is the optional @esbuild/* package.
  (cd "$viewer" && npm ci --no-audit --no-fund --ignore-scripts)
else
  echo "deps: viewer/node_modules up to date"
fi
