"""`ros2 param dump /sim_bridge > p.yaml`, then a bridge started with `--ros-args
--params-file p.yaml` has the same parameters (the dump of each compared whole)."""
import yaml
from navgrasp_common.launch import NodeProcess

from cli_testing import BRIDGE_START_TIMEOUT_S, OWN_VERBS, ROS2, ros2, ros2_until

# not the defaults, so that the second bridge can only have them from the file
PARAMS = {"mode": "realtime", "seed": 7, "scan_rate_hz": 10.0, "camera_rate_hz": 5.0,
          "lockstep_participants": ["perception", "recorder"], "lockstep_followers": ["recorder"],
          "spawn_x": 0.5}


def _bridge(tmp_path, params, args=()):
    params = {"initial_map_path": str(tmp_path / "initial_map.json"), **params} if params else {}
    return NodeProcess("sim_bridge", "sim_bridge_node", params, args=args, env=OWN_VERBS,
                       launcher=[ROS2, "run", "sim_bridge", "sim_bridge_node"])


def _dump(proc) -> str:
    result = ros2_until(["param", "dump", "/sim_bridge"],
                        lambda r: r.returncode == 0 or not proc.alive(), BRIDGE_START_TIMEOUT_S)
    assert result.returncode == 0, f"{result.stderr}\n{proc.log()[-3000:]}"
    return result.stdout


def test_a_dump_is_a_params_file_that_gives_the_same_parameters(tmp_path):
    first = _bridge(tmp_path, PARAMS)
    try:
        dumped = _dump(first)
    finally:
        assert first.stop() == 0
    values = yaml.safe_load(dumped)["/sim_bridge"]["ros__parameters"]
    assert {k: values[k] for k in PARAMS} == PARAMS
    path = tmp_path / "p.yaml"
    path.write_text(dumped)
    second = _bridge(tmp_path, {}, args=["--ros-args", "--params-file", str(path)])
    try:
        assert _dump(second) == dumped
        assert ros2("param", "get", "/sim_bridge", "seed").stdout == "Integer value is: 7\n"
    finally:
        assert second.stop() == 0
