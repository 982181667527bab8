"""Parameters the navgrasp way, through the ROS parameter services: every parameter has
a value (an empty-list default too), start-only parameters refuse a runtime set, runtime
ones are checked and take effect. A NavgraspNode of a small table, served in this process,
asked by a parameter client over DDS."""
from contextlib import contextmanager

import pytest
import rclpy
from navgrasp_common.core.params import Param, ParamTable
from navgrasp_common.node_support import NavgraspNode
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

SERVICE_TIMEOUT_S = 20.0

TABLE = ParamTable("param_demo", [
    Param("rate_hz", "Start-only rate.", "Hz", default=20.0),
    Param("names", "A list that is empty by default.", default=[]),
    Param("every_n", "A runtime parameter.", default=10, runtime=True,
          check=lambda n: "" if n >= 0 else "must be >= 0"),
], None)


@contextmanager
def demo(args=()):
    """(demo node, parameter client of it, executor) in a context of their own."""
    context = rclpy.Context()
    rclpy.init(args=["demo", "--ros-args", *args], context=context)
    node = NavgraspNode(TABLE, context=context)
    asker = rclpy.create_node("param_asker", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(asker)
    client = AsyncParameterClient(asker, "param_demo")
    try:
        assert client.wait_for_services(SERVICE_TIMEOUT_S)
        yield node, client, executor
    finally:
        executor.shutdown()
        asker.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def _answer(executor, future):
    executor.spin_until_future_complete(future, timeout_sec=SERVICE_TIMEOUT_S)
    assert future.done(), "no answer from the parameter service"
    return future.result()


def test_every_parameter_has_a_value_an_empty_list_too():
    with demo() as (node, client, executor):
        names = list(TABLE.names)
        values = _answer(executor, client.get_parameters(names)).values
        assert len(values) == len(names), "GetParameters answered without every value"
        got = dict(zip(names, values))
        assert got["names"].type == Parameter.Type.STRING_ARRAY.value
        assert list(got["names"].string_array_value) == []
        assert got["rate_hz"].double_value == 20.0
        assert node.p["names"] == []


def test_an_empty_list_default_takes_a_list_of_names_from_the_command_line():
    with demo(["-p", "names:=[a, b]"]) as (node, client, executor):
        assert node.p["names"] == ["a", "b"]


def test_start_only_parameters_refuse_a_runtime_set():
    with demo() as (node, client, executor):
        (result,) = _answer(executor, client.set_parameters(
            [Parameter("rate_hz", Parameter.Type.DOUBLE, 5.0)])).results
        assert not result.successful and "read-only" in result.reason
        assert node.p["rate_hz"] == 20.0 and node.get_parameter("rate_hz").value == 20.0


def test_runtime_parameters_are_checked_and_take_effect():
    with demo() as (node, client, executor):
        (result,) = _answer(executor, client.set_parameters(
            [Parameter("every_n", Parameter.Type.INTEGER, -1)])).results
        assert not result.successful and result.reason == "every_n: must be >= 0"
        assert node.p["every_n"] == 10
        (result,) = _answer(executor, client.set_parameters(
            [Parameter("every_n", Parameter.Type.INTEGER, 3)])).results
        assert result.successful, result.reason
        assert node.p["every_n"] == 3


def test_a_value_that_fails_its_check_at_start_is_refused():
    with pytest.raises(ValueError, match="every_n: must be >= 0"):
        with demo(["-p", "every_n:=-2"]):
            pass
