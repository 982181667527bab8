"""The base placement worker process: its answer is the in-process computation, bit for bit.

This is what lets the node publish a base goal computed off the control loop at a fixed
instant after the request without losing determinism: when and where the placement runs
cannot change what it gives.
"""
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import Room, SemanticMap, Walls

from arm_control.core.config import ArmConfig
from arm_control.placement_worker import PlacementWorker, compute

from arm_fixtures import target_on


def _map_json(table):
    room = Room((10.0, 10.0, 10.0), Walls(-5.0, 5.0, -5.0, 5.0), 0.1)
    return SemanticMap("map", 0, room, table, ()).to_json()


def test_worker_answers_what_the_node_would_compute(arm, table, urdf_text):
    smap_json = _map_json(table)
    first = compute(arm, 0, target_on(table, 0.3, -0.2), smap_json)
    # a good one, one off the table, one 1 cm on with the first goal to keep
    targets = [target_on(table, 0.3, -0.2), (20.0, 20.0, 0.685), target_on(table, 0.31, -0.2)]
    keeps = [None, None, first.pose]
    worker = PlacementWorker(urdf_text, ArmConfig())
    try:
        for i, (target, keep) in enumerate(zip(targets, keeps), start=1):
            worker.submit(i, target, smap_json, keep)
        local_answers = [compute(arm, i, target, smap_json, keep)
                         for i, (target, keep) in enumerate(zip(targets, keeps), start=1)]
        answers = [worker.poll(120.0) for _ in targets]
    finally:
        worker.close()
    assert [a.request for a in answers] == [1, 2, 3]
    assert answers[2].pose == first.pose  # still good for the moved estimate: kept
    for answer, local in zip(answers, local_answers):
        assert answer.ok == local.ok and answer.reason == local.reason
        assert answer.pose == local.pose and answer.target == local.target  # exact floats
        assert (answer.edge, answer.grasp) == (local.edge, local.grasp)
    assert answers[0].ok and isinstance(Pose2D(*answers[0].pose), Pose2D)
    assert not answers[1].ok and answers[1].reason


def test_worker_closes_promptly(urdf_text):
    worker = PlacementWorker(urdf_text, ArmConfig())
    worker.close()
    assert not worker._proc.is_alive()
