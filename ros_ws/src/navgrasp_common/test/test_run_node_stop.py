"""run_node with its own signal handling (the bridge, the player): a stop signal that lands
while rclpy's C++ converts a message comes out as pybind11's RuntimeError; that is the stop,
an exit 0. The same error without a signal is a real one."""
import subprocess
import sys

SCRIPT = """
import os, signal, sys
from rclpy.node import Node
from navgrasp_common.node_support import run_node

def body(node):
    if sys.argv[1] == "signal":
        try:
            os.kill(os.getpid(), signal.SIGINT)  # the handler raises KeyboardInterrupt here ...
            signal.pause()
        except KeyboardInterrupt:  # ... which pybind11 would have turned into this
            raise RuntimeError("Unable to convert call argument '0' to Python object")
    raise RuntimeError("a real error")

run_node(lambda: Node("stop_probe"), body, ["stop_probe"], own_signals=True)
print("clean exit")
"""


def _run(mode):
    return subprocess.run([sys.executable, "-c", SCRIPT, mode], capture_output=True, text=True, timeout=60)


def test_the_conversion_error_of_a_stop_signal_is_a_clean_exit():
    out = _run("signal")
    assert out.returncode == 0 and "clean exit" in out.stdout, out.stderr


def test_the_same_error_without_a_signal_is_raised():
    out = _run("none")
    assert out.returncode != 0 and "a real error" in out.stderr
