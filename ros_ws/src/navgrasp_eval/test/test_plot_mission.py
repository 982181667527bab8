"""plot_mission on a tiny synthetic run directory (a bag written here, the run's JSON
files) and on the FSM's golden bag: it writes a PNG; a missing or broken input ends it
with exit code 2 and one line saying what is wrong."""
import json
import math
import pathlib

import pytest
import rclpy.serialization
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from navgrasp_bag.core.bagfile import BagWriter
from navgrasp_common.stamps import time_of
from navgrasp_common.core.world_gen import generate_world

from navgrasp_eval import plot_mission

ROOT = pathlib.Path(__file__).resolve().parents[4]
GOLDEN = ROOT / "bags" / "golden" / "fsm_mission"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
HISTORY = {"state": "approach", "history": [["idle", 0.0, ""], ["search", 0.2, ""],
                                            ["navigate", 1.0, "target found"], ["approach", 3.0, ""]]}


def _pose_msg(cls, t, x, y):
    msg = cls()
    msg.header.stamp, msg.header.frame_id = time_of(int(t * 1e9)), "map"
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    return msg


@pytest.fixture
def run_dir(tmp_path):
    """4 s of a drive along an arc, with the files scripts/run_mission.sh leaves."""
    d = tmp_path / "run_20260101T000000Z_seed3"
    writer = BagWriter(str(d))
    writer.add_topic("/ground_truth/odom", "nav_msgs/msg/Odometry")
    writer.add_topic("/localization/pose", "geometry_msgs/msg/PoseWithCovarianceStamped")
    for k in range(80):
        t = 0.05 * (k + 1)
        x, y = 2.0 * math.sin(t / 4), 1.0 - math.cos(t / 4)
        ns = int(t * 1e9)
        writer.write("/ground_truth/odom", rclpy.serialization.serialize_message(_pose_msg(Odometry, t, x, y)), ns)
        est = _pose_msg(PoseWithCovarianceStamped, t, x + 0.01, y - 0.01)
        writer.write("/localization/pose", rclpy.serialization.serialize_message(est), ns)
    writer.close()
    (d / "initial_map.json").write_text(generate_world(3).semantic_map().to_json())
    (d / "fsm_history.json").write_text(json.dumps(HISTORY))
    (d / "summary.json").write_text(json.dumps({"referee": {"success": False, "grasp_verified_s": None}}))
    return d


def _is_png(path):
    return path.read_bytes()[:8] == PNG_MAGIC


def test_a_run_directory_gives_a_png(run_dir, capsys):
    assert plot_mission.main([str(run_dir)]) == 0
    out = run_dir / "mission.png"
    assert _is_png(out) and out.stat().st_size < 300_000
    assert "wrote" in capsys.readouterr().out
    run = plot_mission.load_run(str(run_dir))
    assert [h[0] for h in run.history] == ["idle", "search", "navigate", "approach"]
    assert len(run.truth) == 80 and len(run.estimate) == 80 and run.semantic_map.seed == 3
    assert plot_mission.state_at(run.history, 0.5) == "search"
    assert plot_mission.state_at(run.history, 99.0) == "approach"


def test_a_bag_alone_gives_a_png_from_its_map_and_fsm_state(tmp_path):
    """The golden bag has no run files: the map and the history come from the bag."""
    out = tmp_path / "golden.png"
    assert plot_mission.main([str(GOLDEN), "-o", str(out)]) == 0
    assert _is_png(out)
    run = plot_mission.load_run(str(GOLDEN))
    assert [h[0] for h in run.history][:3] == ["idle", "search", "navigate"]


def _fails_with(args, capsys, words):
    assert plot_mission.main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("plot_mission: ") and err.count("\n") == 1, err
    assert words in err, err


def test_missing_or_broken_inputs_are_one_line_errors(run_dir, tmp_path, capsys):
    _fails_with([str(tmp_path / "nowhere")], capsys, "no run directory or bag at")
    empty = tmp_path / "empty"
    empty.mkdir()
    _fails_with([str(empty)], capsys, "no .mcap file in")
    (run_dir / "fsm_history.json").write_text("{not json")
    _fails_with([str(run_dir)], capsys, "is not valid JSON")
    (run_dir / "fsm_history.json").write_text(json.dumps({"history": [["dancing", 0.0, ""]]}))
    _fails_with([str(run_dir)], capsys, "unknown state")
    (run_dir / "fsm_history.json").write_text(json.dumps(HISTORY))
    (run_dir / "initial_map.json").write_text('{"room": 1}')
    _fails_with([str(run_dir)], capsys, "bad semantic map")
    mcap = next(run_dir.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[:200])  # torn
    _fails_with([str(run_dir)], capsys, "cannot read the bag")
