"""The main job's script, end to end: nodes started with ros2 run, a bag, a summary."""
import glob
import json
import os
import subprocess

from navgrasp_common.launch import ros_env

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_run_mission_records_a_bag_and_scores_localization():
    env = {**ros_env(), "ROS_DOMAIN_ID": str(40 + os.getpid() % 50)}
    before = set(glob.glob(os.path.join(ROOT, "bags", "run_*_seed4")))
    proc = subprocess.run([os.path.join(ROOT, "scripts", "run_mission.sh"), "--seed", "4", "--duration", "4"],
                          env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "SUMMARY: 4.0 s sim" in proc.stdout + proc.stderr
    (run_dir,) = set(glob.glob(os.path.join(ROOT, "bags", "run_*_seed4"))) - before
    summary = json.load(open(os.path.join(run_dir, "summary.json")))
    assert summary["topics"]["/localization/pose"]["messages"] >= 4 * 20 - 2
    assert summary["localization_error_m"] is not None and summary["localization_error_max_m"] < 0.05
    # perception handles every frame in lockstep (the last may still be in flight at the end)
    assert summary["topics"]["/perception/detections"]["messages"] >= 4 * 10 - 1
    assert glob.glob(os.path.join(run_dir, "*_0.mcap")) and os.path.exists(os.path.join(run_dir, "metadata.yaml"))
    for log in ("sim_bridge.log", "particle_filter.log", "perception.log", "recorder.log"):
        assert os.path.exists(os.path.join(run_dir, log)), log
