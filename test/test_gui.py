"""The bridge's gui:=true (PyBullet's own window, run_mission.sh --gui), on a virtual X
display (Xvfb, the Debian package scripts/setup.sh installs; skipped without it).

- Under Xvfb, a lockstep drive with the window open: a screenshot of the display shows
  the scene (the room, the brown table, the cubes' colours: a black, uniform or empty
  window fails), and /ground_truth/odom and the camera images are byte for byte those of
  the same drive without the window.
- Without a display, gui:=true stops the bridge at start with one FATAL line that says
  so, and exit status 2 (PyBullet would otherwise exit 0 or crash).
"""
import os
import select
import shutil
import subprocess
import tempfile
import time

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image

from navgrasp_eval.drive_scripts import MIXED, cmd_vel_driver
from navgrasp_eval.harness import DRIVER, RELIABLE, BridgeProcess, ros_node, run_lockstep
from navgrasp_common.core.world_gen import CUBE_COLORS

SEED = 3
DURATION_S = 2.0  # sim s; MIXED drives from 1 s on
SHOT_AT_NS = 1_200_000_000  # the instant at which the driver looks at the window
SHOT_TIMEOUT_S = 40.0  # wall s for the window to show the scene (it draws at a lowered priority)
XVFB_START_TIMEOUT_S = 20.0
SCREEN = "1280x1024x24"
LOCKSTEP_TIMEOUT_S = 60.0  # the driver holds its ack while it takes screenshots
# the scene's colours (sim_bridge core/sim.py and world_gen.py), compared as chromaticity
# (r, g, b) / (r + g + b), which the window's shading leaves nearly unchanged
ROOM_RGB = (0.75, 0.75, 0.7)  # floor; the walls' (0.9, 0.9, 0.88) is the same chromaticity
TABLE_RGB = (0.55, 0.35, 0.2)
CHROMA_TOLERANCE = 0.025
MIN_BRIGHTNESS = 60  # r + g + b of a pixel counted (0-765): not a shadow or the black cube
MIN_ROOM_FRACTION = 0.10  # of the screen
MIN_TABLE_PIXELS = 1000  # the table is about 7000 px in the window at this camera
MIN_CUBE_PIXELS = 200
MIN_CUBES_SEEN = 2  # of the four coloured cubes (one may be hidden behind the robot)


def _chroma_mask(rgb: np.ndarray, colour) -> np.ndarray:
    s = rgb.sum(axis=2)
    chroma = rgb / np.maximum(s, 1.0)[..., None]
    target = np.asarray(colour, dtype=float) / sum(colour)
    return (np.abs(chroma - target).max(axis=2) < CHROMA_TOLERANCE) & (s > MIN_BRIGHTNESS)


def scene_in(screenshot) -> dict:
    """What of the scene a screenshot shows: the room's share of the screen, the table's
    pixels, and the pixels of each coloured cube."""
    rgb = np.asarray(screenshot.convert("RGB"), dtype=float)
    cubes = {name: int(_chroma_mask(rgb, rgba[:3]).sum()) for name, rgba in CUBE_COLORS if name != "black"}
    return {"room_fraction": float(_chroma_mask(rgb, ROOM_RGB).mean()),
            "table_px": int(_chroma_mask(rgb, TABLE_RGB).sum()), "cubes_px": cubes}


def shows_the_scene(seen: dict) -> bool:
    return (seen["room_fraction"] >= MIN_ROOM_FRACTION and seen["table_px"] >= MIN_TABLE_PIXELS
            and sum(n >= MIN_CUBE_PIXELS for n in seen["cubes_px"].values()) >= MIN_CUBES_SEEN)


@pytest.fixture
def xvfb():
    """A virtual X display of its own (Xvfb picks a free number): its name, ':N'."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (Debian package xvfb; scripts/setup.sh installs it)")
    read_fd, write_fd = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(write_fd), "-screen", "0", SCREEN, "-nolisten", "tcp"],
                            pass_fds=[write_fd], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    os.close(write_fd)
    try:
        ready, _, _ = select.select([read_fd], [], [], XVFB_START_TIMEOUT_S)
        number = os.read(read_fd, 64).decode().strip() if ready else ""
        assert number.isdigit(), f"Xvfb did not start: {proc.stderr.read1().decode(errors='replace') if proc.poll() is not None else 'no display number'}"
        yield f":{number}"
    finally:
        os.close(read_fd)
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        proc.stderr.close()


def drive(gui_display: str = ""):
    """A lockstep drive (MIXED) of DURATION_S: the raw /ground_truth/odom and camera
    messages, and with ``gui_display`` (the window open there) what a screenshot showed."""
    from PIL import ImageGrab

    params = {"seed": SEED, "duration_s": DURATION_S, "lockstep_participants": [DRIVER],
              "lockstep_timeout_s": LOCKSTEP_TIMEOUT_S, "gui": bool(gui_display)}
    proc = BridgeProcess(params, env={"DISPLAY": gui_display})
    seen = {}
    try:
        with ros_node() as (node, executor):
            odom, images = [], []
            subs = [node.create_subscription(Odometry, "/ground_truth/odom", odom.append, RELIABLE, raw=True),
                    node.create_subscription(Image, "/camera/color/image_raw", images.append, RELIABLE, raw=True)]
            command = cmd_vel_driver(node, MIXED)

            def on_instant(stamp_ns: int) -> None:
                command(stamp_ns)
                if gui_display and stamp_ns == SHOT_AT_NS:  # hold the lockstep until the window shows it
                    deadline = time.monotonic() + SHOT_TIMEOUT_S
                    while True:
                        shot = ImageGrab.grab(xdisplay=gui_display)
                        seen.update(scene_in(shot))
                        seen["screenshot"] = shot
                        if shows_the_scene(seen) or time.monotonic() > deadline:
                            break
                        time.sleep(0.5)

            run_lockstep(node, executor, proc, on_instant, timeout=120.0, matched=subs)
            executor.spin_once(timeout_sec=0.2)
        log = proc.log()
    finally:
        proc.stop()
    return [bytes(m) for m in odom], [bytes(m) for m in images], seen, log


def test_window_shows_the_scene_and_changes_nothing_simulated(xvfb):
    plain_odom, plain_images, _, _ = drive()
    odom, images, seen, log = drive(xvfb)
    assert "PyBullet window open" in log, log[-3000:]
    if not shows_the_scene(seen):
        path = tempfile.mktemp(prefix="test_gui_", suffix=".png")
        if "screenshot" in seen:
            seen.pop("screenshot").save(path)
        pytest.fail(f"the screenshot ({path}) does not show the scene: {seen}\n{log[-2000:]}")
    assert len(plain_odom) == int(DURATION_S * 50) and len(plain_images) == int(DURATION_S * 10)
    assert len(odom) == len(plain_odom) and len(images) == len(plain_images)
    first_diff = next((i for i, (a, b) in enumerate(zip(odom, plain_odom)) if a != b), None)
    assert first_diff is None, f"/ground_truth/odom differs with the window from message {first_diff} on"
    first_diff = next((i for i, (a, b) in enumerate(zip(images, plain_images)) if a != b), None)
    assert first_diff is None, f"the camera images differ with the window from frame {first_diff} on"


def test_gui_without_a_display_stops_at_start_saying_so():
    proc = BridgeProcess({"gui": True, "duration_s": 1.0}, env={"DISPLAY": ""})
    try:
        code = proc.wait(60.0)
    finally:
        proc.stop()
    log = proc.log()
    fatal = [line for line in log.splitlines() if "FATAL" in line]
    assert code == 2, f"exit status {code}\n{log[-2000:]}"
    assert len(fatal) == 1 and "$DISPLAY is not set" in fatal[0], log[-2000:]
