"""Helpers of the system tests that talk to one node under test from an in-process node.

A test starts the node (``regression.start_filter``, ``start_perception`` or any
:class:`~navgrasp_common.launch.NodeProcess`), then, inside :func:`node_under_test`,
makes the publishers and subscriptions that play its inputs and take its outputs, and
waits for them to match with :func:`~navgrasp_eval.harness.wait_matched`.
"""
from __future__ import annotations

from contextlib import contextmanager

from navgrasp_common.launch import NodeProcess
from navgrasp_eval.harness import ros_node

STOP_TIMEOUT_S = 15.0  # wall s the node under test has to exit after SIGINT


@contextmanager
def node_under_test(proc: NodeProcess, name: str):
    """(node, executor) of an in-process node called ``name`` beside ``proc``. On exit
    ``proc`` is stopped (SIGINT) while that node is still up, and must exit with status 0
    (unless the body raised: then that error is what the test reports)."""
    with ros_node(name) as (node, executor):
        try:
            yield node, executor
        except BaseException:
            proc.stop(STOP_TIMEOUT_S)
            raise
        code = proc.stop(STOP_TIMEOUT_S)
        assert code == 0, f"{proc.name} exited with {code}\n{proc.log()[-3000:]}"
