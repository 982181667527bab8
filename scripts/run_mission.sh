#!/usr/bin/env bash
# The mission: set up on first use, start every node with `ros2 run` (sim bridge headless,
# particle filter, perception, planner, arm_control, fsm, the referee, the recorder) in
# lockstep on a seeded world, record every topic to MCAP (bags/run_<time>_seed<N>/), print
# the FSM's state changes as they happen and one outcome line judged by the referee from
# ground truth. Exits 0 only on a referee-confirmed success.
#   scripts/run_mission.sh [--seed N] [--budget S] [--realtime] [--gui] [--spawn-yaw RAD] [--world-edits JSON]
#                          [--max-restarts N] [--kill NODE@SIM_S]
#   --budget: sim seconds for the whole mission (the FSM's mission_budget_s; default 150)
#   --realtime: the bridge paced to the wall clock, nodes on timers (not deterministic)
#   --gui: open PyBullet's window to watch (needs an X display); `--gui --realtime` to watch at 1x
#   --spawn-yaw, --world-edits: test-only world changes (sim_bridge parameters spawn_yaw, world_edits)
#   --max-restarts: restarts of each crashed autonomy node (default 3; bridge, recorder, referee: none)
#   --kill: fault injection, kill -9 of NODE (particle_filter, perception, planner, arm_control,
#           fsm) once the sim clock reaches SIM_S; repeatable
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"
SEED=3
BUDGET=150
MODE=lockstep
GUI=false
SPAWN_YAW=0.0
EDITS=""
MAX_RESTARTS=3
declare -A KILL_AT=()
SUPERVISED="particle_filter perception planner arm_control fsm"
while [ $# -gt 0 ]; do
  case "$1" in
    --seed) SEED="$2"; shift 2 ;;
    --budget) BUDGET="$2"; shift 2 ;;
    --realtime) MODE=realtime; shift ;;
    --gui) GUI=true; shift ;;
    --spawn-yaw) SPAWN_YAW="$2"; shift 2 ;;
    --world-edits) EDITS="$2"; shift 2 ;;
    --max-restarts) MAX_RESTARTS="$2"; shift 2 ;;
    --kill)
      [[ "$2" =~ ^([a-z_]+)@([0-9]+([.][0-9]+)?)$ && " $SUPERVISED " == *" ${BASH_REMATCH[1]} "* ]] \
        || { echo "run_mission: --kill takes NODE@SIM_S, NODE one of: $SUPERVISED" >&2; exit 2; }
      KILL_AT[${BASH_REMATCH[1]}]="${BASH_REMATCH[2]}"; shift 2 ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "run_mission: unknown argument '$1' (use --seed N --budget S --realtime --gui --max-restarts N --kill NODE@SIM_S)" >&2; exit 2 ;;
  esac
done
[[ "$MAX_RESTARTS" =~ ^[0-9]+$ ]] || { echo "run_mission: --max-restarts must be a non-negative integer" >&2; exit 2; }
[[ "$SEED" =~ ^[0-9]+$ ]] || { echo "run_mission: --seed must be a non-negative integer" >&2; exit 2; }
[[ "$BUDGET" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "run_mission: --budget must be a number of seconds" >&2; exit 2; }
[[ "$SPAWN_YAW" =~ ^-?[0-9]+([.][0-9]+)?$ ]] || { echo "run_mission: --spawn-yaw must be a number (rad)" >&2; exit 2; }
SPAWN_YAW="$(printf '%.6f' "$SPAWN_YAW")"
EDITS_YAML="'${EDITS//\'/\'\'}'"  # a YAML single-quoted scalar: the JSON stays a string
BUDGET="$(printf '%.3f' "$BUDGET")"  # a double parameter, also for "150"
DURATION="$(python -c "print(f'{$BUDGET + 10:.3f}')")"  # the bridge's end: after the FSM's budget
if [ "$GUI" = true ]; then  # the bridge's own display check, before any node starts
  GUI_PROBLEM="$(python -c 'import os; from sim_bridge.core.gui import display_problem
print(display_problem(os.environ) or "")' 2>/dev/null | tail -n 1)"
  [ -z "$GUI_PROBLEM" ] || { echo "run_mission: --gui: $GUI_PROBLEM" >&2; exit 2; }
fi
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((10 + $$ % 90))}"
RUN_DIR="$NAVGRASP_ROOT/bags/run_$(date -u +%Y%m%dT%H%M%SZ)_seed${SEED}"
mkdir -p "$RUN_DIR"
echo "[mission] seed $SEED, budget $BUDGET s sim time, $MODE$([ "$GUI" = true ] && echo ", PyBullet window"); output in ${RUN_DIR#$NAVGRASP_ROOT/}"

LOCK=true; [ "$MODE" = realtime ] && LOCK=false
COMMON=(-p use_sim_time:=true -p lockstep:=$LOCK)
ros2_start RECORDER navgrasp_bag recorder_node --ros-args -p output:="$RUN_DIR" "${COMMON[@]}" \
  > "$RUN_DIR/recorder.log" 2>&1
# the autonomy nodes under a supervisor (restarted after a crash, resuming: see the READMEs)
supervise_opts() {  # NODE: the supervisor's options for it
  printf '%s\n' --max-restarts "$MAX_RESTARTS"
  [ -z "${KILL_AT[$1]:-}" ] || printf '%s\n' --kill-at "${KILL_AT[$1]}"
}
mapfile -t OPTS < <(supervise_opts particle_filter)
ros2_supervise LOCALIZATION particle_filter "$RUN_DIR/particle_filter.log" "${OPTS[@]}" -- \
  localization particle_filter_node --ros-args "${COMMON[@]}" -p resume_path:="$RUN_DIR/particle_filter_resume.json"
mapfile -t OPTS < <(supervise_opts perception)
ros2_supervise PERCEPTION perception "$RUN_DIR/perception.log" "${OPTS[@]}" -- \
  perception perception_node --ros-args "${COMMON[@]}"
mapfile -t OPTS < <(supervise_opts planner)
ros2_supervise PLANNER planner "$RUN_DIR/planner.log" "${OPTS[@]}" -- \
  planner planner_node --ros-args "${COMMON[@]}" -p "goal_sources:=[fsm]"
mapfile -t OPTS < <(supervise_opts arm_control)
ros2_supervise ARM arm_control "$RUN_DIR/arm_control.log" "${OPTS[@]}" -- \
  arm_control arm_control_node --ros-args "${COMMON[@]}" -p "goal_sources:=[fsm]"
mapfile -t OPTS < <(supervise_opts fsm)
ros2_supervise FSM fsm "$RUN_DIR/fsm.log" "${OPTS[@]}" -- \
  fsm fsm_node --ros-args "${COMMON[@]}" -p mission_budget_s:="$BUDGET" -p run_dir:="$RUN_DIR" \
  -p resume_path:="$RUN_DIR/fsm_resume.json"
ros2_start REFEREE navgrasp_eval referee --ros-args "${COMMON[@]}" -p duration_s:="$DURATION" \
  -p summary_path:="$RUN_DIR/summary.json" > "$RUN_DIR/referee.log" 2>&1
ros2_start BRIDGE sim_bridge sim_bridge_node --ros-args -p seed:="$SEED" -p duration_s:="$DURATION" \
  -p mode:="$MODE" -p gui:="$GUI" -p target_pose_rate_hz:=10.0 -p spawn_yaw:="$SPAWN_YAW" -p "world_edits:=$EDITS_YAML" \
  -p "lockstep_participants:=[referee, recorder, particle_filter, perception, planner, arm_control, fsm]" \
  -p "lockstep_followers:=[referee, recorder, particle_filter, perception]" \
  -p initial_map_path:="$RUN_DIR/initial_map.json" > "$RUN_DIR/sim_bridge.log" 2>&1
NODES=("$FSM" "$ARM" "$PLANNER" "$PERCEPTION" "$LOCALIZATION")
STOP_TIMEOUT_S=15  # a node still running this long after SIGINT is killed (and named)
stop_all() {
  local pids=("$BRIDGE" "${NODES[@]}" "$REFEREE") left p waited=0
  kill -INT "${pids[@]}" 2>/dev/null || true
  while :; do
    left=(); for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && left+=("$p"); done
    [ ${#left[@]} -eq 0 ] && break
    if [ "$waited" -ge $((STOP_TIMEOUT_S * 10)) ]; then
      for p in "${left[@]}"; do
        echo "[mission] still running ${STOP_TIMEOUT_S} s after SIGINT, killed: $(ps -o args= -p "$p" | cut -c1-120)"
        pkill -KILL -P "$p" 2>/dev/null || true; kill -KILL "$p" 2>/dev/null || true
      done
      break
    fi
    sleep 0.1; waited=$((waited + 1))
  done
  wait "${pids[@]}" 2>/dev/null || true
  kill -TERM "$RECORDER" 2>/dev/null || true; wait "$RECORDER" 2>/dev/null || true
  kill "$PROGRESS" 2>/dev/null || true
}
# progress: the FSM's state changes, with sim time
# ($! is tail's own PID: stop_all ends it, and nothing of the pipeline outlives the script
# holding its stdout open)
tail -n +1 -F "$RUN_DIR/fsm.log" 2>/dev/null \
  > >(grep --line-buffered -E " -> |FATAL|ERROR" | sed -u 's/^.*\]: /[fsm] /') &
PROGRESS=$!
trap 'echo "[mission] interrupted: stopping nodes, finishing the bag"; stop_all; exit 130' INT TERM
set +e
# the referee ends after the FSM's final state, or at the bridge's end; a crash of the
# bridge or the recorder (never restarted) ends the run at once
while true; do
  wait -n -p DONE "$REFEREE" "$BRIDGE" "$RECORDER"; RC=$?
  if [ "$DONE" = "$REFEREE" ]; then REF_RC=$RC; break; fi
  if [ "$DONE" = "$BRIDGE" ] && [ "$RC" = 0 ]; then wait "$REFEREE"; REF_RC=$?; break; fi
  WHO=recorder; [ "$DONE" = "$BRIDGE" ] && WHO=sim_bridge
  echo "[mission] $WHO exited with code $RC before the referee's verdict: the run ends (not restarted)" >&2
  REF_RC=1
  break
done
stop_all
set -e
trap - INT TERM
grep -E "world seed|FATAL|ERROR" "$RUN_DIR/sim_bridge.log" | sed 's/^/[sim_bridge] /' || true
grep -E "FATAL|ERROR" "$RUN_DIR"/{particle_filter,perception,planner,arm_control,fsm,recorder}.log \
  | sed "s|^$RUN_DIR/||" || true
python - "$RUN_DIR" <<'PY'
import json, os, sys
run = sys.argv[1]
try:
    v = json.load(open(os.path.join(run, "summary.json")))["referee"]
except (OSError, ValueError, KeyError) as exc:
    print(f"[mission] outcome: no referee verdict ({exc})")
    sys.exit(0)
try:
    fsm = json.loads(open(os.path.join(run, "fsm_history.json")).read())
except (OSError, ValueError):
    fsm = {}
grasp = f"grasp verified at {v['grasp_verified_s']:.2f} sim-s" if v["grasp"] else "no verified grasp"
fsm_text = f"FSM {fsm.get('state', '?')}" + (f" ({fsm['reason']})" if fsm.get("reason") else "") \
    + f", {fsm.get('failures', '?')} failures"
print(f"[mission] outcome: referee {'SUCCESS' if v['success'] else 'FAILURE'}"
      + (f" ({'; '.join(v['reasons'])})" if v["reasons"] else "")
      + f"; {grasp}; lift {v['lift_m'] * 100:.1f} cm; placed {v['placed']}; max effort ratio "
      f"{v['max_effort_ratio']:.2f}; {fsm_text}")
PY
echo "[mission] bag: ${RUN_DIR#$NAVGRASP_ROOT/} (ros2 bag info ${RUN_DIR#$NAVGRASP_ROOT/})"
exit "$REF_RC"
