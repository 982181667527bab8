"""The node edge of :class:`~navgrasp_common.core.clock_window.ClockWindow`: a node's one
/clock subscription, judging input stamps against it and reporting /clock going back.

In lockstep the node's participant takes its /clock from here (``subscribe_clock=False``,
:meth:`ClockGuard.forward_to`), after the window has seen it: the inputs of an instant are
judged against that instant's clock, whatever order the executor serves them in, and the
leader serves one /clock reader per node, not three (the node's clock is set from here:
:func:`~navgrasp_common.sim_clock.take_over_sim_clock`).
"""
from __future__ import annotations

from typing import Callable, Optional

from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from . import qos
from .core.clock_window import ClockWindow
from .sim_clock import take_over_sim_clock
from .stamps import ns_of


class ClockGuard:
    """``accepts(stamp_ns, topic)``: False (with a throttled warning through ``warn(key,
    text)``) for an input stamped more than ``max_offset_s`` from the latest /clock;
    ``on_back()`` is called when /clock goes back; ``on_first()`` at the first /clock."""

    def __init__(self, node: Node, max_offset_s: float, on_back: Callable[[], None],
                 warn: Callable[[str, str], None], on_first: Callable[[], None] = lambda: None) -> None:
        self.window = ClockWindow(max_offset_s)
        self._logger = node.get_logger()
        self._on_back, self._on_first, self._warn = on_back, on_first, warn
        self.participant = None  # a LockstepParticipant(subscribe_clock=False) fed every /clock
        self._set_clock = take_over_sim_clock(node)  # this reader sets the node's clock too
        node.create_subscription(Clock, "/clock", self._on_clock, qos.CLOCK,
                                 event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))

    def forward_to(self, participant):
        """Feed ``participant`` every /clock from now on (after judging it); returns it."""
        self.participant = participant
        return participant

    def _on_clock(self, msg: Clock) -> None:
        ns = ns_of(msg.clock)
        self._set_clock(ns)
        first = self.window.now_ns is None
        if self.window.on_clock(ns):
            self._on_back()
        elif first:
            self._logger.info(f"first /clock at {ns / 1e9:.3f} s: inputs stamped more than "
                              f"{self.window.max_offset_ns / 1e9:g} s from it are dropped")
            self._on_first()
        if self.participant is not None:
            self.participant.on_clock(ns)

    def accepts(self, stamp_ns: int, topic: str) -> bool:
        problem = self.window.problem(stamp_ns)
        if problem is None:
            return True
        self._warn(f"stamp {topic}", f"{topic} {problem}")
        return False

    @property
    def now_ns(self) -> Optional[int]:
        return self.window.now_ns
