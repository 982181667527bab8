"""What the benchmarks in bench/ share: CPU time of processes, the machine's description,
results files, the figures table with PASS / FAIL per target, argument checks, progress
lines, the camera pose of a simulated robot, and one timed run of the sim bridge.

Printing here is the benchmarks' report output (the table, the progress lines).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import resource
import subprocess
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np
from navgrasp_common.launch import executable, ros_args, ros_env

ROOT = Path(__file__).resolve().parents[1]
RESULTS_DIR = ROOT / "results"
CLK_TCK = os.sysconf("SC_CLK_TCK")  # /proc/<pid>/stat CPU times are in these ticks per second


# ---------------------------------------------------------------------- CPU, machine
def cpu_seconds(pid: int) -> float:
    """CPU seconds (user + system) process ``pid`` and every process it started (a
    worker pool's processes, say) have used so far, from /proc."""
    got = tree_cpu_seconds({"": pid})
    if "" not in got:
        raise FileNotFoundError(f"no process {pid}")
    return got[""]


def tree_cpu_seconds(roots: Dict[str, int]) -> Dict[str, float]:
    """name -> CPU seconds used so far by the process ``roots[name]`` and its descendants
    (those running, and those that ended and were waited for), from one look at /proc;
    a root that is gone is left out."""
    parent: Dict[int, int] = {}
    used: Dict[int, float] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:  # ended meanwhile
            continue
        pid = int(entry)
        parent[pid] = int(fields[1])
        # utime + stime, and cutime + cstime: the children it has waited for
        used[pid] = sum(int(f) for f in fields[11:15]) / CLK_TCK
    children: Dict[int, List[int]] = {}
    for pid, ppid in parent.items():
        children.setdefault(ppid, []).append(pid)
    out: Dict[str, float] = {}
    for name, root in roots.items():
        if root not in used:
            continue
        total, todo = 0.0, [root]
        while todo:
            pid = todo.pop()
            total += used.get(pid, 0.0)
            todo.extend(children.get(pid, ()))
        out[name] = total
    return out


def children_cpu_seconds() -> float:
    """CPU seconds (user + system) of this process's waited-for children so far: taken
    around one child's run (while other children still run), that child's."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def load_average() -> float:
    """The 1-minute load average (nan where the platform has none)."""
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan


def machine() -> Dict[str, object]:
    """Python, numpy, CPU count, platform and load averages, for a results file."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {"python": platform.python_version(), "numpy": np.__version__,
            "cpu_count": os.cpu_count(), "platform": platform.platform(),
            "loadavg": list(load) if load else None}


def machine_line() -> str:
    """'2 CPUs, load average 1.37': the conditions a speed figure was measured under."""
    return f"{os.cpu_count()} CPUs, load average {load_average():.2f}"


# ---------------------------------------------------------------------- statistics
def percentile(values: Iterable[float], q: float) -> float:
    """The ``q``-th percentile (0-100) of ``values``; nan when there are none."""
    a = np.asarray(list(values), dtype=float)
    return float(np.percentile(a, q)) if a.size else math.nan


# ---------------------------------------------------------------------- results
def write_results(name: str, doc: Mapping[str, object], path: Optional[Path] = None) -> Path:
    """Write ``doc`` as indented JSON to ``path`` (default ``results/<name>.json``);
    returns the path written."""
    out = Path(path) if path is not None else RESULTS_DIR / f"{name}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    return out


SHORTEST_DRIVES = RESULTS_DIR / "shortest_drives.json"  # cache of shortest_drive_length


def shortest_drive_length(world, start: Sequence[float], goal: Sequence[float]) -> float:
    """Length (m) of ``navgrasp_eval.shortest_drive.shortest_drive`` from ``start`` to
    ``goal`` (x, y, yaw) in ``world`` (a SemanticMap: the true map): 10-20 s a world, so
    kept in ``results/shortest_drives.json`` by the map, the poses (to 0.1 mm, 0.001 rad)
    and the lattice's defaults; inf when there is no drive."""
    import hashlib
    import inspect

    from navgrasp_eval.shortest_drive import shortest_drive
    defaults = {k: v.default for k, v in inspect.signature(shortest_drive).parameters.items()
                if v.default is not inspect.Parameter.empty}
    key_doc = {"map": world.to_dict(), "start": [round(float(v), 4) for v in start],
               "goal": [round(float(v), 4) for v in goal], "lattice": defaults}
    key = hashlib.sha256(json.dumps(key_doc, sort_keys=True).encode()).hexdigest()[:20]
    try:
        cache = json.loads(SHORTEST_DRIVES.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        cache = {}
    if key not in cache:
        cache[key] = shortest_drive(world, start, goal).length  # json writes inf as Infinity
        write_results("shortest_drives", cache, SHORTEST_DRIVES)
    return float(cache[key])


def shown_path(path: Path) -> str:
    """``path`` relative to the repository when it is inside it."""
    try:
        return str(Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


# ---------------------------------------------------------------------- figures table
def verdict(passed: Optional[bool]) -> str:
    """'PASS', 'FAIL', or 'info' for a figure without a target (``None``)."""
    return "info" if passed is None else ("PASS" if passed else "FAIL")


@dataclass
class Figure:
    """One reported figure: ``measured`` in ``unit``, shown as ``text`` when given (else
    with ``decimals``), against ``target`` (text) with ``passed`` (None: no target)."""
    name: str
    measured: float
    unit: str = ""
    target: str = "-"
    passed: Optional[bool] = None
    text: str = ""
    decimals: int = 3

    @property
    def verdict(self) -> str:
        return verdict(self.passed)

    @property
    def shown(self) -> str:
        return self.text or f"{self.measured:.{self.decimals}f}"

    def as_dict(self) -> Dict[str, object]:
        return {"name": self.name, "measured": self.measured, "unit": self.unit, "target": self.target,
                "passed": self.passed, "shown": self.shown, "verdict": self.verdict}


def print_figures(figs: Sequence[Figure]) -> None:
    """The figures as a table: name, value, unit, target, PASS / FAIL / info."""
    width = max(len(f.name) for f in figs)
    value_w = max(10, *(len(f.shown) for f in figs))
    unit_w = max(4, *(len(f.unit) for f in figs))
    target_w = max(6, *(len(f.target) for f in figs))
    print(f"\n{'figure':<{width}}  {'measured':>{value_w}}  {'unit':<{unit_w}}  {'target':<{target_w}}  result")
    for f in figs:
        print(f"{f.name:<{width}}  {f.shown:>{value_w}}  {f.unit:<{unit_w}}  {f.target:<{target_w}}  {f.verdict}")


def missed(figs: Sequence[Figure]) -> List[str]:
    """Names of the figures whose target is missed."""
    return [f.name for f in figs if f.passed is False]


def finish(name: str, args: argparse.Namespace, figs: Sequence[Figure], **doc: object) -> int:
    """Print the figures, write them with ``args``, the machine and ``doc`` to
    ``results/<name>.json``, and return the exit code: 1 when a target is missed."""
    print_figures(figs)
    path = write_results(name, {"args": vars(args), "machine": machine(),
                                "figures": [f.as_dict() for f in figs], **doc})
    print(f"results written to {shown_path(path)}")
    return 1 if missed(figs) else 0


def print_checks(checks: Mapping[str, bool], indent: str = "  ") -> None:
    """One 'PASS name' / 'FAIL name' line per check."""
    for name, ok in checks.items():
        print(f"{indent}{verdict(ok)}  {name}")


def summary(checks: Mapping[str, bool]) -> str:
    """'ALL PASS', or 'FAIL: ' and the names of the checks that failed."""
    failed = [k for k, ok in checks.items() if not ok]
    return "ALL PASS" if not failed else "FAIL: " + ", ".join(failed)


# ---------------------------------------------------------------------- arguments, progress
def require(ap: argparse.ArgumentParser, ok: bool, message: str) -> None:
    """Exit with ``ap``'s usage and ``message`` (status 2) unless ``ok``."""
    if not ok:
        ap.error(message)


def require_at_least(ap: argparse.ArgumentParser, args: argparse.Namespace,
                     minimum: float, *names: str) -> None:
    """Each option ``names`` (attribute names of ``args``) must be >= ``minimum``."""
    for name in names:
        require(ap, getattr(args, name) >= minimum,
                f"--{name.replace('_', '-')} must be >= {minimum:g}, got {getattr(args, name)}")


def require_positive(ap: argparse.ArgumentParser, args: argparse.Namespace, *names: str) -> None:
    """Each option ``names`` (attribute names of ``args``) must be > 0."""
    for name in names:
        require(ap, getattr(args, name) > 0, f"--{name.replace('_', '-')} must be > 0, got {getattr(args, name)}")


def progress(k: int, n: int, text: str) -> None:
    """'[k/n] text', flushed at once (a long run shows where it is)."""
    print(f"[{k:{len(str(n))}d}/{n}] {text}", flush=True)


def description(doc: Optional[str]) -> str:
    """The first paragraph of a module docstring, for ``--help``."""
    return (doc or "").split("\n\n")[0]


# ---------------------------------------------------------------------- simulated camera
def T_map_optical(sim) -> np.ndarray:
    """4 x 4 pose of the RGB-D camera's optical frame (z forward, x right, y down) in the
    map, for a ``sim_bridge.core.sim.Simulation`` with a robot in it."""
    pos, quat = sim.link_pose("rgbd_camera_link")
    R_link = np.array(sim.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([-R_link[:, 1], -R_link[:, 2], R_link[:, 0]])
    T[:3, 3] = pos
    return T


# ---------------------------------------------------------------------- timed bridge run
START_MARK = "world seed"  # logged once the world is built
PARTICIPANTS_MARK = "lockstep participants present"  # with participants: stepping starts here
FINISH_RE = re.compile(r"finished at t=([0-9.]+) s sim time")
LOG_STAMP_RE = re.compile(r"\[(\d+\.\d+)\]")  # ROS console format: [LEVEL] [stamp] [node]: msg
BRIDGE_START_TIMEOUT_S = 60.0  # wall s allowed before the start mark appears
BRIDGE_MIN_RTF_FOR_TIMEOUT = 0.2  # kill the bridge if it runs slower than this
UNBUFFERED = {"RCUTILS_LOGGING_BUFFERED_STREAM": "0", "PYTHONUNBUFFERED": "1"}  # lines arrive when logged


@dataclass
class BridgeResult:
    wall_s: float  # pipe arrival of "finished at" minus pipe arrival of the start mark
    sim_s: float  # from the "finished at" line
    wall_logstamp_s: Optional[float]  # same interval from the log lines' own stamps
    returncode: int

    @property
    def rtf(self) -> float:
        """Real-time factor: sim seconds per wall second."""
        return self.sim_s / self.wall_s


def _log_stamp(line: str) -> Optional[float]:
    m = LOG_STAMP_RE.search(line)
    return float(m.group(1)) if m else None


def _watch(proc: subprocess.Popen, start_mark: str) -> Tuple[Dict[str, Tuple[float, str]], List[str]]:
    """Read the merged output line by line: {"start" | "finish": (wall arrival, line)}, lines."""
    marks: Dict[str, Tuple[float, str]] = {}
    lines: List[str] = []
    for line in proc.stdout:
        now = time.perf_counter()
        lines.append(line.rstrip())
        if start_mark in line and "start" not in marks:
            marks["start"] = (now, line)
        elif FINISH_RE.search(line):
            marks["finish"] = (now, line)
    return marks, lines


def run_bridge(duration_s: float, seed: int, params: Optional[Mapping[str, object]] = None,
               start_mark: str = START_MARK) -> BridgeResult:
    """Run the installed sim bridge in lockstep for ``duration_s`` sim s in world ``seed``
    (more node ``params`` on top) and time it from the log line containing ``start_mark``
    to its "finished at" line, as the lines arrive on the pipe. Raises RuntimeError (with
    the end of the log) when the run fails."""
    map_path = f"/tmp/bench_sim_bridge_{os.getpid()}.json"
    all_params = {"duration_s": float(duration_s), "seed": int(seed), "initial_map_path": map_path,
                  "mode": "lockstep", **(params or {})}
    cmd = [executable("sim_bridge", "sim_bridge_node"), *ros_args(all_params)]
    limit = BRIDGE_START_TIMEOUT_S + duration_s / BRIDGE_MIN_RTF_FOR_TIMEOUT
    proc = subprocess.Popen(cmd, env=ros_env(UNBUFFERED), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, bufsize=1)
    killer = threading.Timer(limit, proc.kill)
    killer.start()
    try:
        marks, lines = _watch(proc, start_mark)
        rc = proc.wait()
    finally:
        killer.cancel()
        if os.path.exists(map_path):
            os.remove(map_path)
    if rc != 0 or "start" not in marks or "finish" not in marks:
        tail = "\n".join(lines[-20:])
        raise RuntimeError(f"bridge run failed (rc {rc}, marks {sorted(marks)}):\n{tail}")
    (t_start, l_start), (t_end, l_end) = marks["start"], marks["finish"]
    s_start, s_end = _log_stamp(l_start), _log_stamp(l_end)
    stamp_wall = s_end - s_start if s_start is not None and s_end is not None else None
    sim_s = float(FINISH_RE.search(l_end).group(1))
    return BridgeResult(t_end - t_start, sim_s, stamp_wall, rc)
