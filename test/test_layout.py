"""The layout rules of DESIGN.md section 2, checked over every package at once.

- Every package's ROS-free core (``<pkg>/<pkg>/core/``) imports no ROS, only the
  standard library and the third-party modules its package is allowed; it never prints
  and never uses numpy's global random state. Parameter tables are ROS-free too.
- Only the simulator's own package and the evaluation package import sim_bridge; no
  autonomy package imports navgrasp_eval; colcon agrees (``--packages-up-to``).
- Each package's config YAML equals its parameter table, and the localization tests'
  stored semantic maps equal what the world generator writes.
"""
import ast
import json
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SRC = ROOT / "ros_ws" / "src"
PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").exists())
ROS_MODULES = {"rclpy", "builtin_interfaces", "rosidl_runtime_py", "rcl_interfaces", "ament_index_python",
               "std_srvs", "cv_bridge", "tf2_ros"}
THIRD_PARTY = {  # per package, what its core may import besides the standard library
    "navgrasp_common": {"numpy", "yaml"},  # yaml: text_input.load_yaml (imported on use)
    "sim_bridge": {"numpy", "pybullet", "pybullet_utils", "navgrasp_common"},
    "localization": {"numpy", "navgrasp_common"},
    "perception": {"numpy", "cv2", "navgrasp_common"},
    "navgrasp_bag": {"mcap", "rosidl_parser", "yaml", "navgrasp_common"},
    "navgrasp_cli": {"yaml", "numpy", "rosidl_parser", "rosidl_adapter"},
    "planner": {"numpy", "navgrasp_common"},
    "arm_control": {"numpy", "navgrasp_common"},
    "fsm": {"navgrasp_common", "pyswip"},
}
SIM_USERS = {"sim_bridge", "navgrasp_eval"}  # the simulator and evaluation-only code
AUTONOMY = {"localization", "perception", "planner", "arm_control", "fsm"}
SEEDED_RANDOM = {"default_rng", "Generator", "SeedSequence"}


def _imports(path: pathlib.Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


def _is_ros(module: str) -> bool:
    top = module.split(".")[0]
    return top in ROS_MODULES or top.endswith("_msgs")


def _core_files(pkg: str):
    return sorted((SRC / pkg / pkg / "core").glob("*.py"))


def test_every_package_with_nodes_has_a_core():
    with_core = [p for p in PACKAGES if _core_files(p)]
    assert {"navgrasp_common", "sim_bridge", "localization", "perception", "navgrasp_bag",
            "navgrasp_cli"} <= set(with_core)


@pytest.mark.parametrize("pkg", [p for p in PACKAGES if _core_files(p)])
def test_core_is_ros_free_and_uses_only_allowed_modules(pkg):
    stdlib = set(sys.stdlib_module_names)
    allowed = THIRD_PARTY.get(pkg, set())
    offenders = []
    for path in _core_files(pkg):
        for name in _imports(path):
            top = name.split(".")[0]
            if _is_ros(name):
                offenders.append(f"{path.name}: imports ROS module {name}")
            elif top == "navgrasp_common" and not name.startswith("navgrasp_common.core"):
                offenders.append(f"{path.name}: imports {name} (only navgrasp_common.core is ROS-free)")
            elif top not in stdlib | allowed | {pkg}:
                offenders.append(f"{path.name}: imports {name}, not allowed in {pkg}'s core")
    assert not offenders, offenders


@pytest.mark.parametrize("pkg", [p for p in PACKAGES if _core_files(p)])
def test_core_never_prints_nor_uses_the_global_numpy_random(pkg):
    offenders = []
    for path in _core_files(pkg):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print":
                offenders.append(f"{path.name}:{node.lineno} print")
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Attribute)
                    and node.value.attr == "random" and node.attr not in SEEDED_RANDOM):
                offenders.append(f"{path.name}:{node.lineno} np.random.{node.attr}")
    assert not offenders, offenders


def test_parameter_tables_are_ros_free():
    tables = sorted(SRC.glob("*/*/parameters.py"))
    assert len(tables) >= 4
    offenders = [f"{p.relative_to(SRC)}: {n}" for p in tables for n in _imports(p) if _is_ros(n)]
    assert not offenders, offenders


def test_only_the_simulator_and_evaluation_import_sim_bridge():
    offenders = []
    for pkg in sorted(set(PACKAGES) - SIM_USERS):
        for path in sorted((SRC / pkg).rglob("*.py")):
            for name in _imports(path):
                top = name.split(".")[0]
                if top == "sim_bridge" or (pkg in AUTONOMY and top == "navgrasp_eval"):
                    offenders.append(f"{path.relative_to(SRC)}: {name}")
    assert not offenders, offenders


@pytest.mark.parametrize("pkg", ["perception", "localization", "navgrasp_bag", "navgrasp_common"])
def test_colcon_dependencies_exclude_the_simulator(pkg):
    out = subprocess.run([sys.executable, "-m", "colcon", "--log-base", os.devnull, "list", "--names-only", "--base-paths", str(SRC),
                          "--packages-up-to", pkg], capture_output=True, text=True, check=True).stdout.split()
    assert pkg in out and "sim_bridge" not in out, out


def test_config_yaml_equals_the_parameter_tables():
    from navgrasp_common.param_yaml import tables, text_of
    checked = 0
    for pkg, table, path in tables(str(SRC)):
        assert pathlib.Path(path).read_text() == text_of(pkg, table), (
            f"{path} differs from {pkg}/parameters.py: run python -m navgrasp_common.param_yaml ros_ws/src")
        checked += 1
    assert checked >= 4


def test_stored_semantic_maps_equal_the_world_generator():
    from navgrasp_common.core.world_gen import generate_world
    stored = json.loads((SRC / "localization" / "test" / "data" / "semantic_maps.json").read_text())
    assert len(stored) == 40
    for seed, doc in stored.items():
        assert doc == json.loads(generate_world(int(seed)).semantic_map().to_json()), seed
