#!/usr/bin/env bash
# Regenerate a golden regression bag on purpose: scripts/regen_golden.sh <case>
# (cases: test/regression.py CASES: sim_bridge_drive, localization_drive, perception_view,
# planner_drive, arm_grasp, fsm_mission). Review the change, then commit bags/golden/<case>.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((10 + $$ % 90))}"
python "$NAVGRASP_ROOT/test/regression.py" "$@"
