# Sourced by the scripts: set up on first use, then load the environment.
NAVGRASP_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$NAVGRASP_ROOT/scripts/setup.sh" >&2
# shellcheck disable=SC1091
source "$NAVGRASP_ROOT/env.sh"
# ros2_start VAR PKG EXE [ARGS...]: start a node in the background the ROS 2 way (`ros2 run`
# when a ros2 command exists, else the installed executable) and put its PID in VAR.
# The PID is the node's own process, so `kill -TERM` reaches it (a background subshell
# would ignore SIGINT).
ros2_start() {
  local __var="$1" pkg="$2" exe="$3"; shift 3
  if command -v ros2 >/dev/null 2>&1; then
    ros2 run "$pkg" "$exe" "$@" &
  else
    "$NAVGRASP_ROOT/ros_ws/install/$pkg/lib/$pkg/$exe" "$@" &
  fi
  printf -v "$__var" '%s' "$!"
}
