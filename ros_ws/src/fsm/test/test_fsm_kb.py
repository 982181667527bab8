"""The knowledge base's rules against a real SWI-Prolog: facts in, answers out."""
import math

import pytest
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import Obstacle, Room, SemanticMap, Table, Walls

from fsm.core.kb import KnowledgeBase, KnowledgeBaseUnavailable

TABLE = Table(Pose2D(2.0, -1.0, math.radians(30)), (1.5, 0.8), 0.625, 0.05, 0.06, ())
CUBES = (Obstacle("obstacle0", "blue", Pose2D(-1.0, 2.0, 0.0), (0.4, 0.4, 0.4), 10.0),
         Obstacle("obstacle1", "pink", Pose2D(1.0, 3.0, 0.3), (0.4, 0.4, 0.4), 10.0))
MAP = SemanticMap("map", 3, Room((10, 10, 10), Walls(-5, 5, -5, 5), 0.1), TABLE, CUBES)
ON_TABLE = TABLE.to_world(0.5, -0.2) + (0.685,)  # the cylinder's centre on the top, near a corner
BASE = Pose2D(2.3, -2.0, 1.2)


@pytest.fixture
def kb():
    kb = KnowledgeBase()
    kb.load_map(MAP)
    return kb


def test_only_red_objects_are_goals(kb):
    kb.update_target(*ON_TABLE, width=0.08, stamp_ns=5)
    assert kb.is_goal("target")
    assert not kb.is_goal("obstacle0") and not kb.is_goal("obstacle1") and not kb.is_goal("table")
    kb.update_target(*ON_TABLE, width=0.08, stamp_ns=6, color="blue")
    assert not kb.is_goal("target") and not kb.target_found()


def test_target_found_needs_a_detection_on_the_table(kb):
    assert not kb.target_found()  # nothing detected yet
    kb.update_target(*ON_TABLE, width=0.08, stamp_ns=5)
    assert kb.target_found() and kb.holds("on(target, table)")
    off_side = TABLE.to_world(0.5, 0.45)  # 5 cm beyond the top's long edge (rotated table)
    kb.update_target(*off_side, 0.685, width=0.08, stamp_ns=6)
    assert not kb.holds("on(target, table)") and not kb.target_found()
    kb.update_target(*ON_TABLE[:2], 0.04, width=0.08, stamp_ns=7)  # under the top, on the floor
    assert not kb.target_found()
    kb.update_target(*ON_TABLE, width=0.08, stamp_ns=8)
    kb.forget_target()
    assert not kb.target_found()


def test_one_position_fact_per_object(kb):
    for k in range(3):
        kb.update_target(ON_TABLE[0] + 0.01 * k, ON_TABLE[1], ON_TABLE[2], width=0.08, stamp_ns=k)
    facts = kb.facts()
    assert [p for p in facts["position"] if p[0] == "target"] == [["target", pytest.approx(ON_TABLE[0] + 0.02),
                                                                   pytest.approx(ON_TABLE[1]), pytest.approx(ON_TABLE[2])]]
    assert [d for d in facts["detected"]] == [["target", 2]]
    kb.load_map(MAP)  # again: replaced, not duplicated
    assert len([o for o in kb.facts()["object"] if o[0] == "obstacle0"]) == 1
    assert sorted(c for c in kb.facts()["color"]) == [["obstacle0", "blue"], ["obstacle1", "pink"], ["target", "red"]]


def test_can_grasp_chains_affordance_gripper_and_reach(kb):
    kb.update_target(*ON_TABLE, width=0.08, stamp_ns=5)
    assert kb.holds("can_pick(target)") and not kb.holds("can_pick(obstacle0)")
    assert not kb.can_grasp()  # no base goal, no pose
    kb.update_base_goal(BASE)
    kb.update_robot(BASE)
    assert kb.can_grasp()
    kb.update_robot(Pose2D(BASE.x + 0.04, BASE.y - 0.02, BASE.yaw + math.radians(2.5)))
    assert kb.can_grasp()  # inside 5 cm and 3 degrees
    kb.update_robot(Pose2D(BASE.x + 0.06, BASE.y, BASE.yaw))
    assert not kb.can_grasp()
    kb.update_robot(Pose2D(BASE.x, BASE.y, BASE.yaw - math.radians(3.5)))
    assert not kb.can_grasp()
    kb.update_robot(Pose2D(BASE.x, BASE.y, BASE.yaw + 2 * math.pi))  # the same heading, wrapped
    assert kb.can_grasp()
    kb.update_target(*ON_TABLE, width=0.12, stamp_ns=6)  # wider than the open pads
    assert not kb.can_grasp() and not kb.holds("fits_gripper(target)")
    kb.update_target(*ON_TABLE, width=0.08, stamp_ns=7)
    kb.update_base_goal(None)
    assert not kb.can_grasp()


def test_near_the_table(kb):
    kb.update_robot(Pose2D(2.5, -1.5, 0.0))
    assert kb.holds("near(robot, table)")
    kb.update_robot(Pose2D(-3.0, 3.0, 0.0))
    assert not kb.holds("near(robot, table)")


def test_a_new_knowledge_base_starts_empty(kb):
    kb.update_target(*ON_TABLE, width=0.08, stamp_ns=5)
    fresh = KnowledgeBase()
    assert not fresh.target_found() and fresh.facts()["position"] == []
    assert fresh.facts()["gripper_range"] == [[pytest.approx(0.03), pytest.approx(0.11)]]


def test_missing_rules_are_refused(tmp_path):
    with pytest.raises(KnowledgeBaseUnavailable, match="does not exist"):
        KnowledgeBase(rules=str(tmp_path / "none.pl"))


def test_non_finite_facts_are_refused(kb):
    with pytest.raises(ValueError, match="finite"):
        kb.update_target(float("nan"), 0.0, 0.7, width=0.08, stamp_ns=1)
