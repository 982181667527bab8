"""Fixtures of navgrasp_cli's tests (helpers in cli_testing.py, imported by module name)."""
import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from cli_testing import BRIDGE_START_TIMEOUT_S, Bridge, ros2_until  # noqa: E402


@pytest.fixture(scope="module")
def bridge(tmp_path_factory):
    """A running realtime bridge whose sensor topics are discovered."""
    proc = Bridge()
    try:
        listed = ros2_until(["topic", "list"], lambda r: "/imu\n" in r.stdout or
                            proc.proc.poll() is not None, BRIDGE_START_TIMEOUT_S)
        assert "/imu\n" in listed.stdout, f"bridge topics not seen\n{proc.log()[-3000:]}"
        yield proc
    finally:
        proc.stop()
