#!/usr/bin/env bash
# Create .venv with everything the library, the CLI, the ROS 2 node and the tests need.
# Idempotent: a second run only checks. Usage: scripts/setup_env.sh [VENV_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${1:-.venv}
PY=${PYTHON:-python3}

# open3d needs the system library libusb-1.0.
libs=$(ldconfig -p 2>/dev/null || /sbin/ldconfig -p 2>/dev/null || true)
if ! grep -q 'libusb-1.0.so.0' <<<"$libs"; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo '[setup] installing libusb-1.0-0 (needed by open3d)' >&2
    apt-get update -qq >/dev/null && apt-get install -y -qq libusb-1.0-0 >/dev/null
  else
    echo '[setup] error: open3d needs libusb-1.0; run: sudo apt-get install libusb-1.0-0' >&2
    exit 1
  fi
fi

stamp="$VENV/.setup-stamp"
reqs_hash=$(cat requirements.txt requirements-ros.txt setup.py scripts/setup_env.sh \
  scripts/build_interfaces.sh room_segmentation_interfaces/CMakeLists.txt \
  room_segmentation_interfaces/package.xml room_segmentation_interfaces/srv/* \
  room_segmentation_interfaces/msg/* 2>/dev/null | sha1sum | cut -c1-12)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$reqs_hash" ]; then
  exit 0
fi

if [ ! -x "$VENV/bin/python" ]; then
  echo "[setup] creating virtual environment $VENV" >&2
  "$PY" -m venv "$VENV"
fi
echo '[setup] installing Python packages (numpy, scipy, PyMaxflow, hdbscan, open3d, ROS 2 Jazzy wheels)' >&2
"$VENV/bin/python" -m pip install -q --upgrade pip
"$VENV/bin/python" -m pip install -q -r requirements.txt -r requirements-ros.txt 2>&1 \
  | grep -v "^WARNING: Location .* is ignored" >&2 || true
"$VENV/bin/python" -c "import numpy, scipy, maxflow, hdbscan, open3d, rclpy" \
  || { echo "[setup] error: the Python packages did not install (see above)" >&2; exit 1; }
if [ -x scripts/build_interfaces.sh ]; then
  echo '[setup] building room_segmentation_interfaces into the virtual environment' >&2
  scripts/build_interfaces.sh "$VENV"
fi
echo '[setup] installing room_segmentation (editable)' >&2
"$VENV/bin/python" -m pip install -q --no-deps -e .
echo "$reqs_hash" > "$stamp"
