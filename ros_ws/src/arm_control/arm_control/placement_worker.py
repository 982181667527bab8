"""Base placement off the control loop: a worker process that runs BasePlacer.place.

No ROS here. A base goal takes 0.6-2.4 s of CPU (``core/placement.py``), far longer than
a control period, and a thread would share the interpreter lock with the node's control
loop. The worker is a separate process (``spawn``: a fresh interpreter, nothing of the
node's DDS state is copied) that builds the arm once from the URDF and answers
``(request id, target, semantic map JSON, current base goal or None)`` with a
:class:`PlacementResult`.

The result is a pure function of the request (same code, same inputs, same numbers, in
whichever process it runs), so *when* it is computed cannot change *what* is published:
the node publishes it at a fixed instant after the request (``placement_delay_s``),
waiting for the worker there in lockstep if it is late. :func:`compute` is the same
computation in the calling process (``placement_worker: false``).
"""
from __future__ import annotations

import math
import multiprocessing
import signal
import time
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import parse_semantic_map

from .core.arm import Arm, make_arm
from .core.config import ArmConfig


@dataclass(frozen=True)
class PlacementResult:
    """What the node needs of a :class:`~arm_control.core.placement.BasePlacement`."""
    request: int
    ok: bool
    reason: str
    pose: Optional[Tuple[float, float, float]]  # x, y, yaw (map)
    target: Tuple[float, float, float]  # the estimate it is for (map)
    edge: str = ""
    front_gap: float = math.nan  # m
    worst_margin: float = math.nan  # m, over the tolerance box
    grasp: str = ""  # the nominal grasp kind/mode
    cpu_s: float = 0.0  # CPU seconds the placement took (informative only: never published)


def compute(arm: Arm, request: int, target: Sequence[float], smap_json: str,
            keep: Optional[Tuple[float, float, float]] = None) -> PlacementResult:
    """One base placement for the cylinder at ``target`` (map) in the semantic map; ``keep``
    (x, y, yaw): the current base goal, kept if it still passes."""
    smap = parse_semantic_map(smap_json)
    t0 = time.process_time()
    placement = arm.placer.place(np.asarray(target, dtype=float), smap.table, smap,
                                 keep=None if keep is None else Pose2D(*keep))
    cpu = time.process_time() - t0
    tgt = tuple(float(v) for v in target)
    if not placement.ok:
        return PlacementResult(request, False, placement.reason, None, tgt, cpu_s=cpu)
    p = placement.pose
    return PlacementResult(request, True, "", (float(p.x), float(p.y), float(p.yaw)), tgt, placement.edge,
                           float(placement.front_gap), float(placement.worst_margin),
                           placement.plan.candidate if placement.plan is not None else "", cpu)


def _serve(conn, urdf_text: str, config: ArmConfig) -> None:
    """The worker's loop: requests in, results out, until the pipe closes or None comes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C stops the node; the node stops us
    arm = make_arm(urdf_text, config)
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        request, target, smap_json, keep = job
        try:
            result = compute(arm, request, target, smap_json, keep)
        except Exception as exc:  # an answer in every case: the node must not wait forever
            result = PlacementResult(request, False, f"placement raised {type(exc).__name__}: {exc}", None,
                                     tuple(float(v) for v in target))
        conn.send(result)


class PlacementWorker:
    """A worker process running base placements one at a time, in request order."""

    def __init__(self, urdf_text: str, config: ArmConfig) -> None:
        ctx = multiprocessing.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, urdf_text, config), daemon=True,
                                 name="arm_control_placement")
        self._proc.start()
        child.close()

    def submit(self, request: int, target: Sequence[float], smap_json: str,
               keep: Optional[Tuple[float, float, float]] = None) -> None:
        self._conn.send((request, tuple(float(v) for v in target), smap_json, keep))

    def poll(self, timeout_s: float = 0.0) -> Optional[PlacementResult]:
        """The next result if one is there within ``timeout_s`` wall seconds, else None.
        Raises RuntimeError if the worker died."""
        if self._conn.poll(timeout_s):
            try:
                return self._conn.recv()
            except (EOFError, OSError) as exc:
                raise RuntimeError(f"placement worker gone: {exc}") from exc
        if not self._proc.is_alive():
            raise RuntimeError(f"placement worker exited with {self._proc.exitcode}")
        return None

    def close(self) -> None:
        try:
            self._conn.send(None)
        except (OSError, ValueError):
            pass
        self._proc.join(0.5)
        if self._proc.is_alive():
            self._proc.terminate()  # mid-placement: its answer is no longer wanted
            self._proc.join(1.0)
        self._conn.close()
