"""Ctrl-C stops a busy bridge cleanly every time, and a recorder that cannot write says so
in one line (issue 16 defect 8, issue 17 defect 4).

A Ctrl-C in a terminal reaches every process of its group, and a launcher that forwards
it (``ros2 run`` of ros2cli, a script's trap) sends a second one: with rclpy's own signal
handler the first shut the context down under the running loop (RCLError from a publish
or the executor's timer) and the second came in the clean-up (KeyboardInterrupt in
``destroy_node`` or ``sim.close``, exit -2). Measured before the fix: 6 of 6 bad with two
SIGINTs up to 0.3 s apart.
"""
import random
import signal
import subprocess
import time

import pytest

from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image

from navgrasp_common.launch import NodeProcess, executable, ros_env
from navgrasp_common.node_support import EXIT_FATAL
from navgrasp_eval.harness import ros_node, spin_until

TRIES = 10  # half realtime (3x), half lockstep with nobody to wait for (as fast as it goes)
START_TIMEOUT_S = 30.0
STOP_TIMEOUT_S = 20.0


def test_sigint_of_a_busy_bridge_exits_0_without_a_traceback_every_time():
    rng = random.Random(16)
    bad = []
    with ros_node("clean_stop_probe") as (node, executor):
        # a camera subscriber: the bridge renders every frame, its loop is busy
        node.create_subscription(Image, "/camera/color/image_raw", lambda m: None, qos_profile_sensor_data)
        for i in range(TRIES):
            params = {"seed": 3, "mode": "realtime", "realtime_factor": 3.0} if i % 2 else \
                {"seed": 3, "mode": "lockstep"}
            proc = NodeProcess("sim_bridge", "sim_bridge_node", params)
            try:
                spin_until(executor, lambda: "world seed" in proc.log(), START_TIMEOUT_S, proc, "the bridge")
                end = time.monotonic() + rng.uniform(0.2, 1.0)
                while time.monotonic() < end:
                    executor.spin_once(timeout_sec=0.02)
                proc.proc.send_signal(signal.SIGINT)
                if i % 5:  # and a second one (the terminal's and the launcher's), most times
                    time.sleep(rng.uniform(0.0, 0.3))
                    proc.proc.send_signal(signal.SIGINT)
            finally:
                code = proc.stop(STOP_TIMEOUT_S)
            log = proc.log()
            if code != 0 or "Traceback" in log or "RCLError" in log:
                bad.append(f"try {i} ({params['mode']}): exit {code}\n{log[-1500:]}")
    assert not bad, f"{len(bad)} of {TRIES} stops were not clean:\n" + "\n".join(bad)


def test_a_recorder_that_cannot_create_its_bag_says_so_in_one_line(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    out = subprocess.run([executable("navgrasp_bag", "recorder_node"), "--ros-args", "-p",
                          f"output:={blocker / 'bag'}"], env=ros_env(), capture_output=True, text=True,
                         timeout=60)
    text = (out.stdout + out.stderr).strip()
    assert out.returncode == EXIT_FATAL, text
    assert "Traceback" not in text, text
    fatal = [line for line in text.splitlines() if "[FATAL]" in line]
    assert len(fatal) == 1 and "cannot create the bag" in fatal[0] and "Not a directory" in fatal[0], text


def _private_tmpfs_works() -> bool:
    try:
        return subprocess.run(["unshare", "-m", "sh", "-c", "mount -t tmpfs -o size=64k tmpfs /mnt"],
                              capture_output=True, timeout=20).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def test_a_recorder_whose_disk_fills_says_so_in_one_line(tmp_path):
    """The bag on a 64 kB filesystem (a tmpfs in the recorder's own mount namespace, gone
    with it): the write that finds the disk full stops the recording with one FATAL line
    and exit code 4, not a traceback per message."""
    import pytest
    from std_msgs.msg import String
    if not _private_tmpfs_works():
        pytest.skip("cannot mount a tmpfs in a private mount namespace here (needs unshare -m and mount)")
    disk = tmp_path / "disk"
    disk.mkdir()
    recorder = executable("navgrasp_bag", "recorder_node")
    script = (f"mount -t tmpfs -o size=64k tmpfs {disk} && exec {recorder} --ros-args "
              f"-p output:={disk / 'bag'} -p chunk_size:=8192 -p topics:=\"['/filler']\"")
    log = tmp_path / "recorder.log"
    with open(log, "w") as fh:
        proc = subprocess.Popen(["unshare", "-m", "sh", "-c", script], env=ros_env(), stdout=fh,
                                stderr=subprocess.STDOUT)
    try:
        with ros_node("disk_filler") as (node, executor):
            from navgrasp_eval.harness import RELIABLE
            pub = node.create_publisher(String, "/filler", RELIABLE)
            rng = random.Random(16)

            def full():  # random text: the bag's zstd chunks do not shrink it much
                pub.publish(String(data="".join(rng.choice("abcdefghijklmnopqrstuvwxyz0123456789")
                                                for _ in range(4000))))
                executor.spin_once(timeout_sec=0.01)
                return proc.poll() is not None
            spin_until(executor, full, 60.0, what="the recorder stopping on a full disk")
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(20)
    text = log.read_text()
    assert proc.returncode == EXIT_FATAL, text[-2000:]
    assert "Traceback" not in text, text[-2000:]
    fatal = [line for line in text.splitlines() if "[FATAL]" in line]
    assert len(fatal) == 1 and "bag output failed" in fatal[0] and "No space left" in fatal[0], text[-2000:]


def test_a_callback_that_fails_once_the_context_is_down_is_not_a_fatal_error():
    """NavgraspNode wraps every subscription and timer callback: an exception while the
    context is up passes (the executor logs it), one raised after Ctrl-C shut the context
    down (a publish: "publisher's context is invalid") is dropped; the wrapper keeps the
    callback's signature, so rclpy still passes the message info to a two-argument one."""
    import rclpy
    from rclpy.subscription import Subscription
    from std_msgs.msg import String

    from navgrasp_common.core.params import Param, ParamTable
    from navgrasp_common.node_support import NavgraspNode

    context = rclpy.Context()
    rclpy.init(context=context)
    node = NavgraspNode(ParamTable("quiet_probe", [Param("unused", "Nothing.", default=0)]), context=context)
    calls = []

    def failing(msg):
        calls.append(msg)
        raise RuntimeError("Failed to publish: publisher's context is invalid")

    sub = node.create_subscription(String, "/quiet_probe", failing, 1)
    with_info = node.create_subscription(String, "/quiet_probe", lambda msg, info: None, 1)
    timer = node.create_timer(10.0, lambda: failing("tick"))
    assert with_info._callback_type is Subscription.CallbackType.WithMessageInfo
    assert sub._callback_type is Subscription.CallbackType.MessageOnly
    try:
        with pytest.raises(RuntimeError):
            sub.callback(String(data="up"))
    finally:
        node.destroy_node()
        context.try_shutdown()
    assert sub.callback(String(data="down")) is None and timer.callback() is None
    assert [getattr(m, "data", m) for m in calls] == ["up", "down", "tick"]
