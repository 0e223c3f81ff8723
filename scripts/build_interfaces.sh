#!/usr/bin/env bash
# Build room_segmentation_interfaces (the .msg/.srv package) with cmake and install it into a
# virtual environment that holds the ROS 2 Jazzy wheels (requirements-ros.txt).
#
# Usage: scripts/build_interfaces.sh VENV_DIR
#
# Idempotent: builds out of tree in build/interfaces (git-ignored), reuses it when VENV_DIR is
# unchanged, and re-installs (cmake only copies changed files). Fails loudly with a reason.
# The wheel workarounds (AMENT_PREFIX_PATH, prefix paths, /opt/python include paths) are
# described in docs/ros.md; on a normal ROS 2 install use colcon instead.
set -euo pipefail

die() { echo "[build_interfaces] error: $*" >&2; exit 1; }

[ $# -eq 1 ] || die 'usage: scripts/build_interfaces.sh VENV_DIR'
cd "$(dirname "$0")/.."
repo=$(pwd)
[ -d "$1" ] || die "virtual environment '$1' does not exist"
venv=$(cd "$1" && pwd)
py="$venv/bin/python"
[ -x "$py" ] || die "$py not found: is '$1' a virtual environment?"

command -v cmake >/dev/null || die 'cmake not found (apt-get install cmake)'
command -v make >/dev/null || die 'make not found (apt-get install build-essential)'
command -v cc >/dev/null || die 'no C compiler found (apt-get install build-essential)'
command -v c++ >/dev/null || die 'no C++ compiler found (apt-get install build-essential)'
[ -f "$venv/share/rosidl_default_generators/cmake/rosidl_default_generatorsConfig.cmake" ] \
  || die "ROS 2 build wheels missing in $venv: pip install -r requirements-ros.txt first"

src="$repo/room_segmentation_interfaces"
build="$repo/build/interfaces"
# A build tree configured for another virtual environment is thrown away.
if [ -f "$build/.venv-path" ] && [ "$(cat "$build/.venv-path")" != "$venv" ]; then
  rm -rf "$build"
fi
mkdir -p "$build"
echo "$venv" > "$build/.venv-path"

export VIRTUAL_ENV="$venv"
export AMENT_PREFIX_PATH="$venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export PATH="$venv/bin:$PATH"
log="$build/build.log"
run() {
  if ! "$@" >>"$log" 2>&1; then
    tail -n 40 "$log" >&2
    die "'$*' failed; full log: $log"
  fi
}
: > "$log"
run cmake -S "$src" -B "$build" \
  -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$venv" \
  -DCMAKE_INSTALL_PREFIX="$venv" \
  -DPython3_EXECUTABLE="$py" \
  -DPYTHON_EXECUTABLE="$py" \
  -DBUILD_TESTING=OFF
run cmake --build "$build" -j "$(nproc 2>/dev/null || echo 2)"
run cmake --install "$build"

# The generated package must import and work with no extra environment.
if ! "$py" -c 'from room_segmentation_interfaces.srv import GetRoomId; GetRoomId.Request()' \
    >>"$log" 2>&1; then
  tail -n 20 "$log" >&2
  die "room_segmentation_interfaces was installed into $venv but does not import"
fi
echo "[build_interfaces] room_segmentation_interfaces installed into $venv" >&2
