"""Starting nodes as processes (there is no ros2 launch on a pip-only machine).

Used by system tests, benchmarks and the mission tooling: :func:`executable` is the one
place that knows where ``ros2 run <pkg> <exe>`` finds an executable, :func:`ros_env` the
environment every child gets (loopback discovery, Fast DDS), :class:`NodeProcess` a node
in its own process with its output in a log file, stopped with SIGINT like Ctrl-C.

Files made for a run (log files without a given path, :func:`scratch_path`) go in one
temporary directory per Python process, removed when it exits; the logs of node
processes that exited with an error stay (and the directory's path is printed), and
``NAVGRASP_KEEP_LOGS=1`` keeps everything.
"""
from __future__ import annotations

import atexit
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from typing import Dict, List, Mapping, Optional, Sequence

from ament_index_python.packages import get_package_prefix


CLEAN_EXITS = (0, -signal.SIGINT, -signal.SIGTERM)
_scratch: Dict[str, object] = {"dir": None, "failed": set()}  # failed: logs of nodes that exited with an error


def _remove_scratch() -> None:
    path = _scratch["dir"]
    if path is None or not os.path.isdir(path):
        return
    if os.environ.get("NAVGRASP_KEEP_LOGS") == "1":
        print(f"[navgrasp] node logs kept in {path}", file=sys.stderr)
        return
    kept = sorted(f for f in os.listdir(path) if os.path.join(path, f) in _scratch["failed"])
    if not kept:
        shutil.rmtree(path, ignore_errors=True)
        return
    for f in os.listdir(path):
        if f not in kept:
            os.remove(os.path.join(path, f))
    print(f"[navgrasp] logs of nodes that exited with an error kept in {path}: {', '.join(kept)}", file=sys.stderr)


def scratch_path(prefix: str, suffix: str) -> str:
    """A new file path (not created) in this process's scratch directory (see the module
    doc)."""
    if _scratch["dir"] is None:
        _scratch["dir"] = tempfile.mkdtemp(prefix=f"navgrasp_{os.getpid()}_")
        atexit.register(_remove_scratch)
    fd, path = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=_scratch["dir"])
    os.close(fd)
    os.remove(path)
    return path


def executable(package: str, name: str) -> str:
    """Path of an installed executable (``<prefix>/lib/<package>/<name>``)."""
    path = os.path.join(get_package_prefix(package), "lib", package, name)
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f"no executable '{name}' in package '{package}' ({path})")
    return path


def ros_env(extra: Optional[Mapping[str, str]] = None) -> Dict[str, str]:
    """This process's environment for a child node: its own ROS_DOMAIN_ID (kept if set),
    discovery on loopback only, Fast DDS."""
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    env.update(extra or {})
    return env


def param_text(value) -> str:
    """A Python value as a ``-p name:=value`` argument."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(param_text(v) for v in value) + "]"
    if isinstance(value, str):  # a YAML single-quoted scalar: JSON text stays a string
        return "'" + value.replace("'", "''") + "'"
    return repr(value)


def ros_args(params: Mapping[str, object], extra: Sequence[str] = ()) -> List[str]:
    """``--ros-args -p k:=v ...`` for ``params`` (plus any further ROS arguments)."""
    args = ["--ros-args"]
    for k, v in params.items():
        args += ["-p", f"{k}:={param_text(v)}"]
    return args + list(extra)


def interrupt(proc: subprocess.Popen, timeout: float) -> int:
    """SIGINT (a node's clean shutdown), then SIGKILL if it is not gone within
    ``timeout`` s; the exit code."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


class NodeProcess:
    """``package``'s executable ``name`` in its own process, its output in a log file
    (``log_path``, a temporary file unless given); ``params`` become ``--ros-args -p``;
    ``args`` go before them; ``env`` adds variables; ``launcher`` replaces the executable's
    path (for example ``["ros2", "run", package, name]``)."""

    def __init__(self, package: str, name: str, params: Optional[Mapping[str, object]] = None,
                 args: Sequence[str] = (), env: Optional[Mapping[str, str]] = None,
                 log_path: Optional[str] = None, launcher: Optional[Sequence[str]] = None) -> None:
        self.name = name
        self.log_path = log_path or scratch_path(f"{name}_", ".log")
        cmd = [*(launcher or [executable(package, name)]), *args] + ros_args(params or {})
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(cmd, env=ros_env(env), stdout=self._log, stderr=subprocess.STDOUT)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def log(self) -> str:
        if not self._log.closed:
            self._log.flush()
        with open(self.log_path) as fh:
            return fh.read()

    def alive(self) -> bool:
        return self.proc.poll() is None

    def wait(self, timeout: float) -> int:
        return self.proc.wait(timeout)

    def stop(self, timeout: float = 10.0, sig: int = signal.SIGINT) -> int:
        """Stop with ``sig`` (SIGINT: Ctrl-C), SIGKILL after ``timeout`` s; the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._log.close()
        if self.proc.returncode not in CLEAN_EXITS:
            _scratch["failed"].add(self.log_path)  # its log may be what explains a failure
        return self.proc.returncode
