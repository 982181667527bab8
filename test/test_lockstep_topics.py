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
