# Sourced by the scripts: set up on first use, then load the environment.
NAVGRASP_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$NAVGRASP_ROOT/scripts/setup.sh" >&2
# shellcheck disable=SC1091
source "$NAVGRASP_ROOT/env.sh"
# Start a package's executable the ROS 2 way when a ros2 command exists.
ros2_run() {
  local pkg="$1" exe="$2"; shift 2
  if command -v ros2 >/dev/null 2>&1; then
    ros2 run "$pkg" "$exe" "$@"
  else
    "$NAVGRASP_ROOT/ros_ws/install/$pkg/lib/$pkg/$exe" "$@"
  fi
}
