"""Test setup: the package is importable from its source tree."""
import pathlib
import sys

SRC = pathlib.Path(__file__).resolve().parents[2]  # ros_ws/src
for pkg in ("perception", "navgrasp_common"):
    path = str(SRC / pkg)
    if path not in sys.path:
        sys.path.insert(0, path)
