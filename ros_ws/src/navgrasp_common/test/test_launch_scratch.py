"""Node logs and scratch files of a Python process: gone when it exits, but for the logs
of nodes that failed (NAVGRASP_KEEP_LOGS=1: everything stays)."""
import os
import shutil
import subprocess
import sys

SCRIPT = """
import os, sys
from navgrasp_common.launch import NodeProcess, scratch_path
code = int(sys.argv[1])
p = NodeProcess("none", "node", launcher=[sys.executable, "-c", f"print('hello'); raise SystemExit({code})"])
p.wait(30)
p.stop()
extra = scratch_path("initial_map_", ".json")
open(extra, "w").write("{}")
assert "hello" in p.log()
print(p.log_path)
"""


def _run(code: int, **env):
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(code)], capture_output=True, text=True, timeout=60,
                         env={**os.environ, **env})
    assert out.returncode == 0, out.stderr
    return out.stdout.strip().splitlines()[-1], out.stderr


def test_a_clean_run_leaves_no_files():
    log, err = _run(0)
    assert not os.path.exists(os.path.dirname(log)) and "kept" not in err


def test_a_failed_node_keeps_its_log_and_says_where():
    log, err = _run(3)
    folder = os.path.dirname(log)
    try:
        assert os.listdir(folder) == [os.path.basename(log)]  # the map file is gone
        assert f"kept in {folder}: {os.path.basename(log)}" in err
    finally:
        shutil.rmtree(folder)


def test_keep_logs_on_request():
    log, err = _run(0, NAVGRASP_KEEP_LOGS="1")
    folder = os.path.dirname(log)
    try:
        assert sorted(f.split("_")[0] for f in os.listdir(folder)) == ["initial", "node"] and folder in err
    finally:
        shutil.rmtree(folder)
