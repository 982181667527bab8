"""The lockstep's topics per node, over real DDS in one process: which ack topics a
participant publishes and reads, and its one /clock reader setting the node's clock."""
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from navgrasp_common import qos
from navgrasp_common.lockstep import ACK_TOPIC, LockstepParticipant, ack_topic_of
from navgrasp_common.node_support import use_fastdds_profile
from navgrasp_common.stamps import time_of
from navgrasp_eval.harness import spin_until, wait_matched

MS = 1_000_000


def _topics(node, kind):
    return sorted(t for t, _ in (node.get_publisher_names_and_types_by_node(node.get_name(), "/")
                                 if kind == "pub" else
                                 node.get_subscriber_names_and_types_by_node(node.get_name(), "/"))
                  if t.startswith(ACK_TOPIC) or t == "/clock")


def test_a_participant_reads_only_its_upstream_nodes_ack_topics_and_sets_its_clock():
    use_fastdds_profile()
    context = rclpy.Context()
    rclpy.init(context=context)
    sim = [Parameter("use_sim_time", value=True)]
    down = Node("down", context=context, parameter_overrides=sim)
    sink = Node("sink", context=context, parameter_overrides=sim)
    driver = Node("driver", context=context)
    executor = SingleThreadedExecutor(context=context)
    for n in (down, sink, driver):
        executor.add_node(n)
    try:
        handled, clock_seen = [], []

        def on_instant(ns):
            handled.append(ns)
            clock_seen.append(down.get_clock().now().nanoseconds)

        assert [s.topic_name for s in down.subscriptions] == ["/clock"]  # rclpy's TimeSource reader
        LockstepParticipant(down, on_instant, name="down", upstream={"up": 20 * MS})
        LockstepParticipant(sink, name="sink", subscribe_clock=False, ack_ahead_ns=300 * MS)
        # one /clock reader (the participant's: the TimeSource's is gone); the upstream node's
        # ack topic, not every participant's
        assert _topics(down, "sub") == ["/clock", ack_topic_of("up")]
        assert _topics(down, "pub") == [ACK_TOPIC, ack_topic_of("down")]
        assert _topics(sink, "pub") == [ACK_TOPIC]  # acking ahead: nobody waits for it

        clock = driver.create_publisher(Clock, "/clock", qos.CLOCK)
        shared = driver.create_publisher(Header, ACK_TOPIC, qos.ACK)
        own = driver.create_publisher(Header, ack_topic_of("up"), qos.ACK)
        acks = []
        driver.create_subscription(Header, ACK_TOPIC, lambda m: acks.append((m.frame_id, m.stamp.nanosec)),
                                   qos.ACK)
        wait_matched(executor, publishers=[clock, shared, own])
        clock.publish(Clock(clock=time_of(40 * MS)))
        spin_until(executor, lambda: down.get_clock().now().nanoseconds == 40 * MS, 10.0, what="the clock")
        assert handled == []  # waits for 'up' to ack 20 ms
        shared.publish(Header(stamp=time_of(30 * MS), frame_id="up"))  # on the shared topic: not read
        executor.spin_once(timeout_sec=0.5)
        assert handled == []
        own.publish(Header(stamp=time_of(30 * MS), frame_id="up"))
        spin_until(executor, lambda: handled == [40 * MS], 10.0, what="the instant handled")
        assert clock_seen == [40 * MS]  # the node's clock read the instant it handled
        spin_until(executor, lambda: ("down", 40 * MS) in acks, 10.0, what="the ack")
    finally:
        executor.shutdown()
        for n in (down, sink, driver):
            n.destroy_node()
        rclpy.try_shutdown(context=context)


def test_a_participant_done_through_a_later_stamp_acks_once_per_step():
    """A node stepping every 50 ms (its on_instant returns the stamp before its next step:
    nothing it publishes is stamped earlier) acks that at its step, and not the instants
    up to it, which it still handles."""
    use_fastdds_profile()
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Node("stepper", context=context)
    driver = Node("driver", context=context)
    executor = SingleThreadedExecutor(context=context)
    for n in (node, driver):
        executor.add_node(n)
    try:
        handled, last_step = [], [None]

        def on_instant(ns):
            handled.append(ns)
            if last_step[0] is None or ns - last_step[0] >= 50 * MS:
                last_step[0] = ns
            return last_step[0] + 50 * MS - 1

        LockstepParticipant(node, on_instant, name="stepper")
        clock = driver.create_publisher(Clock, "/clock", qos.CLOCK)
        acks = []
        driver.create_subscription(Header, ack_topic_of("stepper"),
                                   lambda m: acks.append(m.stamp.sec * 10 ** 9 + m.stamp.nanosec), qos.ACK)
        wait_matched(executor, publishers=[clock])
        stamps = [k * 10 * MS for k in range(1, 13)]  # 10 .. 120 ms
        for ns in stamps:
            clock.publish(Clock(clock=time_of(ns)))
        spin_until(executor, lambda: handled == stamps and len(acks) == 3, 10.0, what="the instants and acks")
        executor.spin_once(timeout_sec=0.3)
        assert acks == [60 * MS - 1, 110 * MS - 1, 160 * MS - 1]  # steps at 10, 60 and 110 ms
    finally:
        executor.shutdown()
        for n in (node, driver):
            n.destroy_node()
        rclpy.try_shutdown(context=context)
