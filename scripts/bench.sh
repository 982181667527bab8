#!/usr/bin/env bash
# Benchmarks: scripts/bench.sh [sim_bridge|graph|recorder|localization|localization_core|perception|perception_core|navigation|planner_core|planner_model|grasp|mission|crash] [args]
# runs bench/bench_<name>.py (see bench/README.md); each writes its figures under results/.
#   sim_bridge (default): real-time factor, cost split, bridge vs bare PyBullet loop
#                         [--duration S] [--seed N] [--repeats N]
#   graph:                the mission graph in lockstep: RTF, start-up, CPU and waits per node,
#                         alone / plain barrier / pipelined [--seeds N..] [--duration S] [--nodes ..]
#   recorder:             bridge RTF with and without the recorder, its CPU, drops
#                         [--duration S] [--seed N] [--repeats N]
#   localization:         particle filter vs ground truth over 20 worlds, baselines,
#                         recovery, CPU [--worlds N] [--plot]  (15-25 min)
#   localization_core:    one filter update's time [--particles N]
#   perception:           perception accuracy over 30 worlds vs ground truth, seed-report
#                         baseline, speed [--seeds N..] [--plot]  (about 40 s)
#   perception_core:      the perception pipeline's time per frame [--seeds N..] [--repeats N]
#   navigation:           planner_node (bridge + filter + planner in lockstep) to the approach pose
#                         of 30 worlds vs the seed report's method, a two-cube world, the
#                         planner's CPU in realtime [--seeds N..] [--plot]  (25-35 min)
#   planner_core:         a full-room replan's time over 30 worlds [--seeds N..] [--lengths]
#   planner_model:        the planner's navigator driving an ideal skid-steer model to the
#                         navigation benchmark's approach poses, no ROS [--seeds N..] [--cost-weight W]
#                         [--align-distance M] [--replan-min-gain G]  (1-2 min; 7 min more the first time: the shortest drives)
#   mission:              the whole mission per world, judged by the referee: success rate,
#                         time to a stable grasp, failures [--seeds N..] [--worlds N] [--budget S] [--jobs N]
#   grasp:                arm_control grasps from the perceived pose over 30 worlds in lockstep,
#                         judged from ground truth [--worlds N] [--seeds N..]  (about 30 s a world)
#   crash:                the mission with one node killed (kill -9) mid-run and restarted by the
#                         supervisor, judged by the referee; the filter's error after the kill
#                         [--seeds N..] [--kills NODE@SIM_S ..] [--keep-bags]  (2-4 min a run)
set -euo pipefail
# shellcheck disable=SC1091
source "$(dirname "$0")/_common.sh"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((60 + $$ % 40))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
which="sim_bridge"
case "${1:-}" in sim_bridge|graph|recorder|localization|localization_core|perception|perception_core|navigation|planner_core|planner_model|grasp|mission|crash) which="$1"; shift ;; esac
exec python "$NAVGRASP_ROOT/bench/bench_$which.py" "$@"
