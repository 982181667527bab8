#!/usr/bin/env bash
# Set up everything navgrasp needs, idempotently:
#   Debian packages (swi-prolog-nox; xvfb and Mesa GL for the PyBullet window's test;
#   iproute2 for the two-hosts test),
#   .venv (Python 3.12) with the pinned requirements.txt,
#   ros_ws built with colcon (symlink install), and env.sh to source.
# A second run with nothing changed takes seconds (hash stamps skip pip and colcon).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="$ROOT/.venv"

log() { echo "[setup] $*"; }

# Python 3.12: ROS 2 Jazzy's own Python, and the pinned numpy needs it.
PY_OK='import sys; sys.exit(0 if sys.version_info[:2] == (3, 12) else 1)'
find_python() {
  local c
  for c in "${NAVGRASP_PYTHON:-}" python3.12 /root/.pyenv/versions/3.12*/bin/python3.12 \
           /usr/local/bin/python3.12 /usr/bin/python3.12 python3; do
    [ -n "$c" ] || continue
    if "$c" -c "$PY_OK" 2>/dev/null; then
      echo "$c"; return 0
    fi
  done
  return 1
}

if [ -x "$VENV/bin/python" ] && ! "$VENV/bin/python" -c "$PY_OK" 2>/dev/null; then
  log "existing .venv is not Python 3.12: recreating it"
  rm -rf "$VENV"
fi
if [ ! -x "$VENV/bin/python" ]; then
  PY="$(find_python)" || { echo "[setup] error: need Python 3.12 (set NAVGRASP_PYTHON=/path/to/python3.12)" >&2; exit 1; }
  log "creating .venv with $PY ($("$PY" --version))"
  "$PY" -m venv "$VENV"
fi

# Debian packages, through apt-get: as root directly, else through sudo (without a password
# prompt); where neither works, the one command to run. A package already there costs one
# dpkg-query call.
#   apt_need required|optional "what they are for" package...
apt_need() {
  local need="$1" what="$2" missing=() pkg
  shift 2
  for pkg in "$@"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  [ ${#missing[@]} -gt 0 ] || return 0
  local sudo=()
  if [ "$(id -u)" != 0 ]; then
    if command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
      sudo=(sudo)
    elif [ "$need" = required ]; then
      echo "[setup] error: ${missing[*]} ($what) missing and this user can install no Debian package;" \
           "run: sudo apt-get install -y --no-install-recommends ${missing[*]}" >&2
      exit 1
    else
      echo "[setup] warning: ${missing[*]} ($what) missing and this user can install no Debian package;" \
           "run: sudo apt-get install -y --no-install-recommends ${missing[*]}" >&2
      return 0
    fi
  fi
  log "installing the Debian packages ${missing[*]} ($what)"
  apt_install() { DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null; }
  apt_install || { "${sudo[@]}" apt-get update -q >/dev/null && apt_install; }
}

# SWI-Prolog, the fsm's knowledge base (through pyswip)
if ! command -v swipl >/dev/null 2>&1; then
  apt_need required "SWI-Prolog, for the fsm's knowledge base" swi-prolog-nox
fi
# The sim bridge's gui:=true (run_mission.sh --gui) under a virtual X display, for its test
# (test/test_gui.py, skipped without Xvfb): the X server, X11 and Mesa's GLX with its
# software renderer, which PyBullet's OpenGL window loads
apt_need optional "Xvfb and Mesa OpenGL, for the PyBullet window's test" \
  xvfb libx11-6 libgl1 libglx-mesa0 libgl1-mesa-dri
# iproute2's ip, for the two-hosts test's network namespaces (test/test_two_hosts.py, skipped
# without it or without root)
apt_need optional "iproute2, for the two-hosts test's network namespaces" iproute2

req_hash="$(sha256sum requirements.txt | cut -c1-16)"
if [ "$(cat "$VENV/.requirements.sha" 2>/dev/null)" != "$req_hash" ]; then
  log "installing requirements.txt (first time: several minutes, pybullet compiles)"
  "$VENV/bin/python" -m pip install -q --upgrade pip
  # pybullet only returns camera images as numpy arrays (about 6 ms a frame faster than
  # tuples) when numpy is importable while it compiles: build it without isolation.
  pin() { grep -iE "^$1==" requirements.txt; }
  "$VENV/bin/python" -m pip install -q "$(pin numpy)" "$(pin setuptools)"
  if ! "$VENV/bin/python" -c 'import pybullet, sys; sys.exit(0 if pybullet.isNumpyEnabled() else 1)' 2>/dev/null; then
    "$VENV/bin/python" -m pip install -q --no-build-isolation --no-cache-dir --force-reinstall --no-deps "$(pin pybullet)"
  fi
  "$VENV/bin/python" -m pip install -q -r requirements.txt
  echo "$req_hash" > "$VENV/.requirements.sha"
else
  log "requirements up to date"
fi

# Rebuild the workspace when a package's file list or build files change;
# with --symlink-install, edits to existing Python and config files need no rebuild.
src_hash="$( (cd ros_ws/src && find . -type f -not -path '*/__pycache__/*' -not -name '*.pyc' | sort; \
             cat */package.xml */setup.py */setup.cfg) | sha256sum | cut -c1-16)"
if [ "$(cat ros_ws/.build.sha 2>/dev/null)" != "$src_hash" ] || [ ! -f ros_ws/install/setup.bash ]; then
  log "building ros_ws with colcon"
  (
    cd ros_ws
    export AMENT_PREFIX_PATH="$VENV"
    # colcon's own output goes to ros_ws/log; keep the console short.
    "$VENV/bin/colcon" build --symlink-install --event-handlers console_cohesion- summary+ \
      --cmake-args -DPython3_EXECUTABLE="$VENV/bin/python" >/dev/null
  )
  echo "$src_hash" > ros_ws/.build.sha
else
  log "ros_ws up to date"
fi

# Without ros2cli, `ros2` on PATH is navgrasp_cli's ros2-compatible command (run, topic, node, bag).
if ! "$VENV/bin/python" -c 'import ros2cli' 2>/dev/null; then
  printf '#!/usr/bin/env bash\nexec "%s" "$@"\n' \
    "$ROOT/ros_ws/install/navgrasp_cli/lib/navgrasp_cli/ros2" > "$VENV/bin/ros2"
  chmod +x "$VENV/bin/ros2"
fi

cat > "$ROOT/env.sh" <<ENV
# Generated by scripts/setup.sh: source this to use navgrasp from a shell.
export VIRTUAL_ENV="$VENV"
export PATH="$VENV/bin:\$PATH"
export AMENT_PREFIX_PATH="$VENV\${AMENT_PREFIX_PATH:+:\$AMENT_PREFIX_PATH}"
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
export ROS_AUTOMATIC_DISCOVERY_RANGE=\${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
# setup.bash reads unset variables; relax nounset while sourcing it.
_navgrasp_u=\$([[ \$- == *u* ]] && echo 1 || true); set +u
source "$ROOT/ros_ws/install/setup.bash"
[ -n "\$_navgrasp_u" ] && set -u; unset _navgrasp_u
ENV
log "ready: source env.sh"
