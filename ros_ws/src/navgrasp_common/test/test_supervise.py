"""The supervisor with plain processes (no ROS): a crash is restarted a bounded number of
times and logged, a clean exit is not restarted, SIGTERM reaches the child and ends it all."""
import os
import signal
import subprocess
import sys
import time

from navgrasp_common.supervise import exit_text

CRASH = "import os; open(os.environ['COUNT'], 'a').write('x'); os.kill(os.getpid(), 9)"


def supervise(tmp_path, *args, code=CRASH):
    log = tmp_path / "node.log"
    count = tmp_path / "starts"
    proc = subprocess.Popen([sys.executable, "-m", "navgrasp_common.supervise", "--name", "n", "--log", str(log),
                             *args, "--", sys.executable, "-c", code],
                            env={**os.environ, "COUNT": str(count)}, stdout=subprocess.PIPE, text=True)
    return proc, log, count


def test_a_crashing_node_is_restarted_at_most_max_restarts_times(tmp_path):
    proc, log, count = supervise(tmp_path, "--max-restarts", "2")
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 128 + 9
    assert count.read_text() == "xxx"  # the first start and two restarts
    assert "restart 1 of 2" in out and "restart 2 of 2" in out and "no restart left (max 2)" in out
    assert "exited with signal 9 (SIGKILL); restart 1 of 2" in log.read_text()


def test_a_clean_exit_is_not_restarted(tmp_path):
    proc, _, count = supervise(tmp_path, code="import os; open(os.environ['COUNT'], 'a').write('x')")
    proc.communicate(timeout=60)
    assert proc.returncode == 0 and count.read_text() == "x"


def test_sigterm_is_passed_on_and_nothing_is_restarted(tmp_path):
    code = ("import os, signal, time; open(os.environ['COUNT'], 'a').write('x'); "
            "signal.signal(signal.SIGTERM, lambda *a: os._exit(7)); time.sleep(60)")
    proc, _, count = supervise(tmp_path, code=code)
    deadline = time.monotonic() + 30
    while not (count.exists() and count.read_text()) and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=30)
    assert proc.returncode == 7 and count.read_text() == "x"


def test_exit_text():
    assert exit_text(-9) == "signal 9 (SIGKILL)" and exit_text(3) == "code 3"
