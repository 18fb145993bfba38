#!/usr/bin/env bash
# Idempotent set-up from nothing: .venv with pinned dependencies, the three ACLM packages
# installed editable, and the colcon workspace ros2_ws built with --symlink-install.
# A re-run with nothing changed only checks a stamp and re-runs colcon (a few seconds).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
VENV=.venv
stamp_src=$(cat requirements.txt constraints.txt */setup.py */setup.cfg */package.xml | sha1sum | cut -d' ' -f1)
if [ ! -x "$VENV/bin/python" ]; then
  echo "[setup] creating $VENV with $($PY --version)"
  "$PY" -m venv "$VENV"
fi
pip_log="$VENV/pip-install.log"
pip() { "$VENV/bin/python" -m pip --disable-pip-version-check "$@" >>"$pip_log" 2>&1 \
        || { tail -30 "$pip_log"; echo "[setup] pip failed (full log: $pip_log)"; exit 1; }; }
if [ "$(cat "$VENV/.aclm-stamp" 2>/dev/null)" != "$stamp_src" ]; then
  : > "$pip_log"
  echo "[setup] installing pinned dependencies (constraints.txt)"
  pip install --upgrade pip setuptools wheel -c constraints.txt
  pip install -r requirements.txt -c constraints.txt
  echo "[setup] installing aclm_msgs_json, aclm_airspace, aclm_planner (editable)"
  pip install --no-build-isolation --no-deps \
    --config-settings editable_mode=compat -e aclm_msgs_json -e aclm_airspace -e aclm_planner
  echo "$stamp_src" > "$VENV/.aclm-stamp"
fi
# Headless Chromium for the ground-station page test (tests/test_gcs_web_page.py): Debian's chromium
# and chromium-driver, installed when missing and we are root; otherwise that test skips and says why.
if ! command -v chromium >/dev/null || ! command -v chromedriver >/dev/null; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "[setup] installing chromium and chromium-driver (apt-get; log: $VENV/apt-chromium.log)"
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        chromium chromium-driver; } >"$VENV/apt-chromium.log" 2>&1 \
      || echo "[setup] chromium could not be installed (see $VENV/apt-chromium.log): the page test will skip"
  else
    echo "[setup] chromium/chromedriver missing and not root: tests/test_gcs_web_page.py will skip"
  fi
fi
# colcon: build the ament_python packages into ros2_ws/install (executables in lib/<pkg>/).
eval "$("$VENV/bin/python" -m aclm_msgs_json.ros_env --sh)"
cd ros2_ws
mkdir -p log
PATH="$PWD/../$VENV/bin:$PATH" "../$VENV/bin/colcon" --log-base log build --symlink-install \
  --base-paths src >log/colcon-build.out 2>&1 \
  || { tail -40 log/colcon-build.out; echo "[setup] colcon build failed (ros2_ws/log/colcon-build.out)"; exit 1; }
echo "[setup] ready: .venv and ros2_ws/install"
