#!/usr/bin/env bash
# The test suite: set up on first use, then unit tests of the pure cores and system tests
# (real nodes in separate processes over Fast DDS on loopback). Extra args go to pytest.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((10 + $$ % 90))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
cd "$NAVGRASP_ROOT"
echo "[test] ROS_DOMAIN_ID=$ROS_DOMAIN_ID"
exec python -m pytest -p no:cacheprovider --timeout=600 -q ros_ws/src/*/test test "$@"
