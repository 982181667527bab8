"""Golden-bag regression: the sim bridge's scripted drive (bags/golden/sim_bridge_drive)."""
import os

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry

import regression as rg


def test_sim_bridge_replay_matches_golden_twice():
    golden_bag = os.path.join(rg.GOLDEN_DIR, rg.SIM_BRIDGE_DRIVE)
    golden = rg.load(golden_bag, rg.SIM_BRIDGE_OUTPUTS)
    assert len(golden["/ground_truth/odom"]) == int(rg.SIM_BRIDGE_DURATION * 50)
    assert rg.load(golden_bag, rg.SIM_BRIDGE_INPUTS)["/cmd_vel"], "golden bag has no inputs"
    first = rg.replay_sim_bridge(golden_bag)
    diffs = rg.compare_streams(golden, first, rg.SIM_BRIDGE_OUTPUTS)
    assert not diffs, "replay differs from the golden bag:\n" + "\n".join(diffs)
    second = rg.replay_sim_bridge(golden_bag)
    exact = {t: rg.Tolerance({"": 0.0}) for t in rg.SIM_BRIDGE_OUTPUTS}
    diffs = rg.compare_streams(first, second, exact)
    assert not diffs, "two replays of the same bag differ:\n" + "\n".join(diffs)


def test_a_difference_names_topic_message_field_and_amount():
    a, b = Odometry(), Odometry()
    a.header.frame_id = b.header.frame_id = "map"
    b.pose.pose.position.x = 0.003
    b.header.frame_id = "odom"
    diffs = rg.compare("/ground_truth/odom", 4, a, b, rg.Tolerance({"": 1e-3}))
    assert any("message 4" in d and "pose.pose.position.x" in d and "off by 0.003" in d for d in diffs)
    assert any("header.frame_id golden 'map' replay 'odom'" in d for d in diffs)
    assert not rg.compare("/x", 0, a, a, rg.Tolerance())
    t1, t2 = TwistStamped(), TwistStamped()
    t1.twist.angular.z, t2.twist.angular.z = 3.14, -3.14
    wrapped = rg.Tolerance({"": 0.01}, angles=("twist.angular",))
    assert not rg.compare("/a", 0, t1, t2, wrapped)
    assert rg.compare("/a", 0, t1, t2, rg.Tolerance({"": 0.01}))


def test_localization_replay_matches_golden_twice():
    """Replaying the golden sensor stream twice gives identical poses, within 1 mm of the
    poses the filter published live when the bag was recorded."""
    golden_bag = os.path.join(rg.GOLDEN_DIR, rg.LOCALIZATION_DRIVE)
    golden = rg.load(golden_bag, rg.LOCALIZATION_OUTPUTS)
    assert len(golden["/localization/pose"]) == int(rg.LOCALIZATION_DURATION * 20)
    golden = rg.replayable(golden_bag, golden)
    assert len(golden["/localization/pose"]) == int(rg.LOCALIZATION_DURATION * 20) - 1
    first = rg.replay_localization(golden_bag)
    diffs = rg.compare_streams(golden, first, rg.LOCALIZATION_OUTPUTS)
    assert not diffs, "replay differs from the golden bag:\n" + "\n".join(diffs)
    second = rg.replay_localization(golden_bag)
    exact = {t: rg.Tolerance({"": 0.0}) for t in rg.LOCALIZATION_OUTPUTS}
    diffs = rg.compare_streams(first, second, exact)
    assert not diffs, "two replays of the same bag differ:\n" + "\n".join(diffs)


def test_perception_replay_matches_golden_twice():
    """Replaying the golden camera frames and poses twice into a fresh perception node
    gives the golden outputs (exactly: the core seeds its generator per frame)."""
    golden_bag = os.path.join(rg.GOLDEN_DIR, rg.PERCEPTION_VIEW)
    golden = rg.load(golden_bag, rg.PERCEPTION_OUTPUTS)
    frames = int(rg.PERCEPTION_DURATION * rg.PERCEPTION_CAMERA_HZ)
    assert len(golden["/perception/detections"]) == frames
    assert golden["/perception/target_pose"], "golden bag has no target"
    first = rg.replay_perception(golden_bag)
    diffs = rg.compare_streams(golden, first, rg.PERCEPTION_OUTPUTS)
    assert not diffs, "replay differs from the golden bag:\n" + "\n".join(diffs)
    second = rg.replay_perception(golden_bag)
    exact = {t: rg.Tolerance({"": 0.0}) for t in rg.PERCEPTION_OUTPUTS}
    diffs = rg.compare_streams(first, second, exact)
    assert not diffs, "two replays of the same bag differ:\n" + "\n".join(diffs)
