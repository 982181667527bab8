"""Static check of every Python file of the project: no unused imports or variables, no
undefined names (pyflakes)."""
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_pyflakes_is_clean():
    files = [str(p) for d in ("ros_ws/src", "test", "scripts", "bench") for p in (ROOT / d).rglob("*.py")]
    assert len(files) > 40
    out = subprocess.run([sys.executable, "-m", "pyflakes", *files], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
