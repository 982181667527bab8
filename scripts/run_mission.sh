#!/usr/bin/env bash
# The main job: set up on first use, start the sim bridge headless in lockstep for a seed
# and a duration (sim seconds) with the particle filter and perception, record every topic to MCAP
# (bags/run_<time>_seed<N>/), report what is published, print a one-line summary (with
# the localization and target errors against ground truth) and where the bag is.
#   scripts/run_mission.sh [--seed N] [--duration S]
# Later issues grow this into the full mission (all nodes, recorded to MCAP).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"
SEED=0
DURATION=10
while [ $# -gt 0 ]; do
  case "$1" in
    --seed) SEED="$2"; shift 2 ;;
    --duration) DURATION="$2"; shift 2 ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "run_mission: unknown argument '$1' (use --seed N --duration S)" >&2; exit 2 ;;
  esac
done
[[ "$SEED" =~ ^[0-9]+$ ]] || { echo "run_mission: --seed must be a non-negative integer" >&2; exit 2; }
[[ "$DURATION" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "run_mission: --duration must be a number of seconds" >&2; exit 2; }
DURATION="$(printf '%.3f' "$DURATION")"  # a double parameter, also for "10"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((10 + $$ % 90))}"
RUN_DIR="$NAVGRASP_ROOT/bags/run_$(date -u +%Y%m%dT%H%M%SZ)_seed${SEED}"
mkdir -p "$RUN_DIR"
echo "[mission] seed $SEED, $DURATION s sim time, lockstep; output in ${RUN_DIR#$NAVGRASP_ROOT/}"

# the observer, the recorder, the particle filter and perception take part in lockstep, so
# the bridge never outruns them
ros2_start RECORDER navgrasp_bag recorder_node --ros-args -p output:="$RUN_DIR" -p lockstep:=true \
  -p use_sim_time:=true > "$RUN_DIR/recorder.log" 2>&1
ros2_start LOCALIZATION localization particle_filter_node --ros-args -p use_sim_time:=true \
  > "$RUN_DIR/particle_filter.log" 2>&1
ros2_start PERCEPTION perception perception_node --ros-args -p use_sim_time:=true \
  > "$RUN_DIR/perception.log" 2>&1
ros2_start OBSERVER navgrasp_eval observer --duration "$DURATION" --summary "$RUN_DIR/summary.json"
ros2_start BRIDGE sim_bridge sim_bridge_node --ros-args -p seed:="$SEED" -p duration_s:="$DURATION" \
  -p lockstep_participants:="[observer, recorder, particle_filter, perception]" \
  -p lockstep_followers:="[observer, recorder, particle_filter, perception]" -p initial_map_path:="$RUN_DIR/initial_map.json" \
  > "$RUN_DIR/sim_bridge.log" 2>&1
stop_all() { kill -TERM "$BRIDGE" "$OBSERVER" "$LOCALIZATION" "$PERCEPTION" "$RECORDER" 2>/dev/null || true; wait 2>/dev/null || true; }
trap 'echo "[mission] interrupted: stopping nodes, finishing the bag"; stop_all; exit 130' INT TERM
set +e
wait "$BRIDGE"; BRIDGE_RC=$?
wait "$OBSERVER"; OBS_RC=$?
kill -INT "$LOCALIZATION" 2>/dev/null; wait "$LOCALIZATION"; LOC_RC=$?
kill -INT "$PERCEPTION" 2>/dev/null; wait "$PERCEPTION"; PER_RC=$?
kill -TERM "$RECORDER" 2>/dev/null; wait "$RECORDER"; REC_RC=$?
set -e
trap - INT TERM
grep -E "world seed|finished|FATAL|ERROR" "$RUN_DIR/sim_bridge.log" | sed 's/^/[sim_bridge] /' || true
grep -E "bag finished|ERROR" "$RUN_DIR/recorder.log" | sed 's/^/[recorder] /' || true
grep -E "WARN|ERROR|FATAL" "$RUN_DIR/particle_filter.log" | sed 's/^/[particle_filter] /' || true
grep -E "target|WARN|ERROR|FATAL" "$RUN_DIR/perception.log" | sed 's/^/[perception] /' || true
if [ "$BRIDGE_RC" -ne 0 ] || [ "$OBS_RC" -ne 0 ] || [ "$REC_RC" -ne 0 ] || [ "$LOC_RC" -ne 0 ] \
   || [ "$PER_RC" -ne 0 ]; then
  echo "[mission] FAILED (bridge exit $BRIDGE_RC, observer $OBS_RC, particle filter $LOC_RC," \
       "perception $PER_RC, recorder $REC_RC); logs in $RUN_DIR" >&2
  exit 1
fi
echo "[mission] bag: ${RUN_DIR#$NAVGRASP_ROOT/} (ros2 bag info ${RUN_DIR#$NAVGRASP_ROOT/})"
