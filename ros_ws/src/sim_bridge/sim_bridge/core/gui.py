"""PyBullet's own window (``pybullet.GUI``) to watch the simulation: the bridge's
``gui:=true``.

The simulation stays in its DIRECT client: the window is a second PyBullet client in a
child process (``python -m sim_bridge.core.gui``) that builds the same world and, a few
times a (wall) second, moves its bodies and the robot's joints to the poses the
simulation sends it. Nothing simulated goes through the window, so with it the physics,
the camera and LiDAR images (TinyRenderer in the DIRECT client) and the lockstep's
determinism are exactly those without it, a mouse in the window cannot push the robot,
and the bridge never waits for the window's OpenGL rendering (PyBullet's GUI answers
each command only between the frames it draws: under a software renderer, tens of ms).
The child runs at a lower CPU priority, so on a busy machine the nodes go first and the
window's frame rate drops.

Pipe protocol (parent -> child stdin): records of one type byte and a little-endian
uint32 length, then the payload: ``W`` a pickled (WorldSpec, SimConfig, GuiCamera), the
world to build (at start and after /sim/reset); ``P`` float64 poses: per body (robot,
cylinder, cubes) its base position (3) and quaternion xyzw (4), then the robot's
movable joint positions. The child answers ``ready`` on its stdout once the first world
is built and shown; its own output (PyBullet's chatter) goes to /dev/null, its errors to
the bridge's stderr. It exits when its stdin closes (the bridge is gone).
"""
from __future__ import annotations

import ctypes
import logging
import math
import os
import pickle
import select
import struct
import subprocess
import sys
import time
from dataclasses import dataclass
from typing import List, Mapping, Optional, Sequence, Tuple

import numpy as np
import pybullet
from navgrasp_common.core.pose import Pose2D

from .sim import SimConfig, Simulation
from navgrasp_common.core.world_gen import ROOM_HALF

WINDOW_SIZE = (1024, 768)  # px, the window PyBullet opens
FRAME_PERIOD_US = 33000  # µs between the window's frames (PyBullet's default 4000 µs: 250 frames/s)
GUI_NICENESS = 5  # the window's process yields the CPU to the nodes
CAMERA_SHOWN_TIMEOUT_S = 20.0  # wall s for the window to draw its first frame with the camera set
CAMERA_POLL_S = 0.05  # wall s between looks at the window's camera
HEADER = struct.Struct("<cI")  # record type, payload length (bytes)
CAMERA_TARGET_Z = 0.4  # m, the window's camera looks at this height between robot and table
CAMERA_SPAN_GAIN = 0.8  # camera distance per metre between robot and table
CAMERA_MARGIN_M = 1.5  # m, camera distance added to that
CAMERA_DISTANCE_RANGE = (2.5, 8.0)  # m
CAMERA_PITCHES_DEG = (-40.0, -55.0, -70.0, -85.0)  # tried in turn until the camera is in the room
CAMERA_WALL_CLEARANCE_M = 0.3  # m, the camera stays this far inside the walls (10 m high)


class GuiUnavailable(RuntimeError):
    """gui:=true where PyBullet cannot open its window (no X display, no GLX)."""


@dataclass(frozen=True)
class GuiCamera:
    """PyBullet's debug-visualizer camera (``resetDebugVisualizerCamera``): it looks at
    ``target`` from ``distance`` m; yaw 0 looks along +y, 90 along -x; pitch < 0 looks down."""
    distance: float  # m
    yaw_deg: float
    pitch_deg: float
    target: Tuple[float, float, float]  # m, map

    def forward(self) -> np.ndarray:
        """Unit viewing direction in map."""
        yaw, pitch = math.radians(self.yaw_deg), math.radians(self.pitch_deg)
        return np.array([-math.sin(yaw) * math.cos(pitch), math.cos(yaw) * math.cos(pitch), math.sin(pitch)])

    def eye(self) -> np.ndarray:
        """The camera's position in map (m)."""
        return np.asarray(self.target) - self.distance * self.forward()


def gui_camera(robot_xy: Sequence[float], table: Pose2D) -> GuiCamera:
    """A camera that sees the robot and the table side by side: it looks across the line
    between them at its midpoint, from the side nearer the room's centre, as shallow as
    keeps it inside the walls."""
    rx, ry = float(robot_xy[0]), float(robot_xy[1])
    span = math.hypot(table.x - rx, table.y - ry)
    ux, uy = ((table.x - rx) / span, (table.y - ry) / span) if span > 1e-6 else (1.0, 0.0)
    mid = np.array([(rx + table.x) / 2, (ry + table.y) / 2])
    lo, hi = CAMERA_DISTANCE_RANGE
    distance = min(hi, max(lo, CAMERA_SPAN_GAIN * span + CAMERA_MARGIN_M))
    best = None
    for pitch in CAMERA_PITCHES_DEG:
        reach = distance * math.cos(math.radians(pitch))  # horizontal eye-to-target distance
        for fx, fy in ((-uy, ux), (uy, -ux)):  # the two directions across the line
            eye = mid - reach * np.array([fx, fy])
            margin = ROOM_HALF - float(np.max(np.abs(eye)))
            if best is None or margin > best[0]:
                best = (margin, pitch, fx, fy)
        if best[0] >= CAMERA_WALL_CLEARANCE_M:
            break
    _, pitch, fx, fy = best
    yaw = math.degrees(math.atan2(fy, fx)) - 90.0
    return GuiCamera(distance, (yaw + 180.0) % 360.0 - 180.0, pitch,
                     (float(mid[0]), float(mid[1]), CAMERA_TARGET_Z))


def display_problem(environ: Mapping[str, str]) -> Optional[str]:
    """Why PyBullet could not open its window on this machine (None: it can): no
    ``$DISPLAY``, an X display that does not open, or one without GLX. PyBullet itself
    would exit the process (status 0) or crash there, so this is asked first."""
    display = environ.get("DISPLAY", "")
    if not display:
        return ("gui:=true opens PyBullet's window and needs an X display, but $DISPLAY is not set "
                "(run it on a desktop, or under Xvfb: xvfb-run -s '-screen 0 1280x1024x24' ...)")
    try:
        x11 = ctypes.CDLL("libX11.so.6")
    except OSError:
        return f"gui:=true cannot load libX11.so.6 (Debian: libx11-6) to open the X display '{display}'"
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XQueryExtension.argtypes = [ctypes.c_void_p, ctypes.c_char_p] + [ctypes.POINTER(ctypes.c_int)] * 3
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    dpy = x11.XOpenDisplay(display.encode())
    if not dpy:
        return f"gui:=true cannot open the X display '{display}' ($DISPLAY): no X server there, or no access"
    try:
        codes = [ctypes.c_int() for _ in range(3)]
        if not x11.XQueryExtension(dpy, b"GLX", *(ctypes.byref(c) for c in codes)):
            return f"gui:=true: the X display '{display}' has no GLX (OpenGL), which PyBullet's window needs"
    finally:
        x11.XCloseDisplay(dpy)
    try:
        ctypes.CDLL("libGL.so.1")
    except OSError:
        return "gui:=true: no OpenGL library libGL.so.1 (Debian: libgl1 libglx-mesa0 libgl1-mesa-dri)"
    return None


def movable_joints(client, body: int) -> List[int]:
    """Indices of the body's joints that are not fixed."""
    return [j for j in range(client.getNumJoints(body))
            if client.getJointInfo(body, j)[2] != pybullet.JOINT_FIXED]


def pose_snapshot(sim: Simulation, joints: Sequence[int]) -> np.ndarray:
    """The ``P`` record's payload for the simulation's current state (reads only);
    ``joints``: the robot's movable joints."""
    c = sim.client
    values: List[float] = []
    for body in [sim.robot_id, sim.target_id, *sim.cube_ids]:
        position, quat = c.getBasePositionAndOrientation(body)
        values += [*position, *quat]
    values += [s[0] for s in c.getJointStates(sim.robot_id, joints)]
    return np.asarray(values, dtype="<f8")


class GuiWindow:
    """The parent's side: starts the window's process and sends it the world and poses.
    Raises :class:`GuiUnavailable` at once where no window can open."""

    def __init__(self, environ: Optional[Mapping[str, str]] = None) -> None:
        env = dict(os.environ if environ is None else environ)
        problem = display_problem(env)
        if problem:
            raise GuiUnavailable(problem)
        self.proc = subprocess.Popen([sys.executable, "-m", "sim_bridge.core.gui"], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        self.ready = False
        self.gone_reason = ""  # why the window stopped taking poses ('' while it takes them)
        self.skipped = 0  # pose records not sent because the window was behind
        self.joints: List[int] = []

    @property
    def alive(self) -> bool:
        return not self.gone_reason

    def _gone(self, reason: str) -> None:
        if not self.gone_reason:
            self.gone_reason = reason

    def show_world(self, sim: Simulation, camera: GuiCamera) -> None:
        """Build (or rebuild) the window's copy of ``sim``'s world; blocking write."""
        if not self.alive:
            return
        self.joints = movable_joints(sim.client, sim.robot_id)
        payload = pickle.dumps((sim.spec, sim.cfg, camera))
        try:
            os.set_blocking(self.proc.stdin.fileno(), True)
            self.proc.stdin.write(HEADER.pack(b"W", len(payload)) + payload)
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError) as exc:
            self._gone(f"the window's process ended ({exc})")

    def update(self, sim: Simulation) -> None:
        """Send the current poses, without ever waiting: a window that has not read the
        last ones yet (a full pipe) skips these."""
        if not self.alive:
            return
        if self.proc.poll() is not None:
            self._gone(f"the window's process exited with status {self.proc.returncode}")
            return
        payload = pose_snapshot(sim, self.joints).tobytes()
        fd = self.proc.stdin.fileno()
        try:
            os.set_blocking(fd, False)
            os.write(fd, HEADER.pack(b"P", len(payload)) + payload)  # < PIPE_BUF: all or nothing
        except BlockingIOError:
            self.skipped += 1
        except (BrokenPipeError, OSError) as exc:
            self._gone(f"the window's process ended ({exc})")

    def wait_ready(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` wall seconds for the window to show the first world."""
        deadline = time.monotonic() + timeout_s
        while not self.ready and self.alive:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return False
            readable, _, _ = select.select([self.proc.stdout], [], [], min(remaining, 0.5))
            if readable:
                line = self.proc.stdout.readline()
                if line.strip() == b"ready":
                    self.ready = True
                elif not line:
                    self.proc.wait()
                    self._gone(f"the window's process exited with status {self.proc.returncode}")
        return self.ready

    def close(self, timeout_s: float = 5.0) -> None:
        """Close the pipe (the child exits), then wait for it, killing it after ``timeout_s``."""
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.proc.stdout.close()


# ---------------------------------------------------------------------- the window's process
def _read_exact(fd: int, n: int) -> Optional[bytes]:
    """n bytes from ``fd`` (blocking); None at end of file."""
    chunks, got = [], 0
    while got < n:
        chunk = os.read(fd, n - got)
        if not chunk:
            return None
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _read_record(fd: int) -> Optional[Tuple[bytes, bytes]]:
    header = _read_exact(fd, HEADER.size)
    if header is None:
        return None
    kind, length = HEADER.unpack(header)
    payload = _read_exact(fd, length)
    return None if payload is None else (kind, payload)


class _Window:
    """The child's PyBullet GUI client and its copy of the world."""

    def __init__(self) -> None:
        self.view: Optional[Simulation] = None

    def build(self, spec, cfg: SimConfig, camera: GuiCamera) -> None:
        if self.view is None:
            options = f"--width={WINDOW_SIZE[0]} --height={WINDOW_SIZE[1]} --minGraphicsUpdateTimeMs={FRAME_PERIOD_US}"
            self.view = Simulation(cfg, connection_mode=pybullet.GUI, options=options)
            c = self.view.client
            for flag, on in ((pybullet.COV_ENABLE_GUI, 0), (pybullet.COV_ENABLE_MOUSE_PICKING, 0)):
                c.configureDebugVisualizer(flag, on)
        c = self.view.client
        c.configureDebugVisualizer(pybullet.COV_ENABLE_RENDERING, 0)  # no frames while loading
        self.view.build(spec)
        c.configureDebugVisualizer(pybullet.COV_ENABLE_RENDERING, 1)
        c.resetDebugVisualizerCamera(camera.distance, camera.yaw_deg, camera.pitch_deg, camera.target)
        # the camera is taken at the window's next frame: until then it shows the last world
        deadline = time.monotonic() + CAMERA_SHOWN_TIMEOUT_S
        while (abs(c.getDebugVisualizerCamera()[8] - camera.yaw_deg) > 0.01
               and time.monotonic() < deadline):
            time.sleep(CAMERA_POLL_S)
        self.bodies = [self.view.robot_id, self.view.target_id, *self.view.cube_ids]
        self.joints = movable_joints(c, self.view.robot_id)

    def show(self, poses: np.ndarray) -> None:
        if self.view is None:
            return
        c = self.view.client
        n = 7 * len(self.bodies)
        if poses.size != n + len(self.joints):
            return
        for i, body in enumerate(self.bodies):
            p = poses[7 * i:7 * i + 7]
            c.resetBasePositionAndOrientation(body, p[:3].tolist(), p[3:].tolist())
        c.resetJointStatesMultiDof(self.view.robot_id, self.joints, [[float(q)] for q in poses[n:]])


def main() -> None:
    """The window's process: build the worlds and show the poses read on stdin."""
    logging.basicConfig(format="[sim_bridge gui] %(levelname)s: %(message)s", level=logging.INFO)
    log = logging.getLogger("sim_bridge.gui")
    os.nice(GUI_NICENESS)
    channel = os.fdopen(os.dup(1), "w")  # 'ready' goes here; PyBullet's printf chatter to /dev/null
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    fd = sys.stdin.fileno()
    window = _Window()
    try:
        ended = False
        while not ended:
            record = _read_record(fd)  # waits for the bridge
            latest = None
            while record is not None:
                kind, payload = record
                if kind == b"W":
                    window.build(*pickle.loads(payload))
                    latest = None
                    if not channel.closed:
                        channel.write("ready\n")
                        channel.close()
                elif kind == b"P":
                    latest = payload
                if not select.select([fd], [], [], 0)[0]:
                    break  # everything sent so far is taken: show only the newest poses
                record = _read_record(fd)
            ended = record is None  # the bridge closed the pipe
            if latest is not None:
                window.show(np.frombuffer(latest, dtype="<f8"))
    except KeyboardInterrupt:
        pass
    except pybullet.error as exc:  # the window was closed
        log.warning(f"the PyBullet window is gone: {exc}")
    finally:
        if window.view is not None:
            window.view.close()


if __name__ == "__main__":
    main()
