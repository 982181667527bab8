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
# ros2_supervise VAR NAME LOG [SUPERVISE_OPTIONS...] -- PKG EXE [ARGS...]: like ros2_start, but
# under navgrasp_common.supervise, which appends the node's output to LOG and restarts it
# after a crash (bounded, each restart logged); VAR gets the supervisor's PID (SIGINT and
# SIGTERM reach the node through it).
ros2_supervise() {
  local __var="$1" name="$2" logf="$3"; shift 3
  local opts=()
  while [ "$1" != "--" ]; do opts+=("$1"); shift; done
  shift
  local pkg="$1" exe="$2"; shift 2
  local launcher=("$NAVGRASP_ROOT/ros_ws/install/$pkg/lib/$pkg/$exe")
  command -v ros2 >/dev/null 2>&1 && launcher=(ros2 run "$pkg" "$exe")
  : > "$logf"
  python -m navgrasp_common.supervise --name "$name" --log "$logf" "${opts[@]}" -- "${launcher[@]}" "$@" &
  printf -v "$__var" '%s' "$!"
}
