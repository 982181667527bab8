"""Golden-bag regression: every case of regression.CASES replayed twice into a fresh graph.

The first replay must match the golden outputs within each case's tolerances, the second
must equal the first exactly.
"""
import pytest
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry

import regression as rg


@pytest.mark.parametrize("name", sorted(rg.CASES))
def test_replay_matches_golden_twice(name):
    case = rg.CASES[name]
    golden = case.golden_outputs(case.bag)
    for topic, n in case.counts.items():
        assert len(golden[topic]) == n, f"golden bag {name}: {len(golden[topic])} messages on {topic}, not {n}"
    for topic in case.nonempty:
        assert golden[topic], f"golden bag {name} has no {topic}"
    first = case.replay(case.bag)
    diffs = rg.compare_streams(golden, first, case.outputs)
    assert not diffs, "replay differs from the golden bag:\n" + "\n".join(diffs)
    second = case.replay(case.bag)
    exact = {t: rg.Tolerance({"": 0.0}) for t in case.outputs}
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
