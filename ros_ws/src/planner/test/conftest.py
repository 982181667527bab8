"""Test setup: the package is importable from its source tree."""
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
SRC = HERE.parents[1]  # ros_ws/src
for path in (str(SRC / "planner"), str(SRC / "navgrasp_common"), str(HERE)):
    if path not in sys.path:
        sys.path.insert(0, path)
