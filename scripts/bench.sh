#!/usr/bin/env bash
# Benchmarks: scripts/bench.sh [sim_bridge|recorder] [--duration S] [--seed N] [--repeats N]
#   sim_bridge (default): real-time factor, cost split, bridge vs bare PyBullet loop
#   recorder:             bridge RTF with and without the recorder, its CPU, drops
set -euo pipefail
# shellcheck disable=SC1091
source "$(dirname "$0")/_common.sh"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((60 + $$ % 40))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
which="sim_bridge"
case "${1:-}" in sim_bridge|recorder) which="$1"; shift ;; esac
exec python "$NAVGRASP_ROOT/scripts/bench_$which.py" "$@"
