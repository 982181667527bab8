#!/usr/bin/env bash
# Benchmark of sim_bridge (real-time factor, cost split, bridge vs bare PyBullet loop).
# Usage: scripts/bench.sh [--duration S] [--seed N] [--repeats N]
set -euo pipefail
# shellcheck disable=SC1091
source "$(dirname "$0")/_common.sh"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((60 + $$ % 40))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
exec python "$NAVGRASP_ROOT/scripts/bench_sim_bridge.py" "$@"
