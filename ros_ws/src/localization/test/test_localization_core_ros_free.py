"""Core modules never import ROS (DESIGN.md section 2), nor use the global numpy RNG."""
import ast
import pathlib

CORE = pathlib.Path(__file__).resolve().parents[1] / "localization" / "core"
FORBIDDEN = ("rclpy", "std_msgs", "sensor_msgs", "geometry_msgs", "nav_msgs", "rosgraph_msgs",
             "visualization_msgs", "builtin_interfaces", "diagnostic_msgs")
CORE_MODULES = ("world_map.py", "motion.py", "beam_model.py", "particle_filter.py")


def _imports(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield node.module


def test_core_modules_do_not_import_ros():
    files = sorted(CORE.glob("*.py"))
    assert {f.name for f in files} >= set(CORE_MODULES)
    offenders = [f"{p.name}: {n}" for p in files for n in _imports(p)
                 if n.split(".")[0] in FORBIDDEN]
    assert not offenders, offenders


def test_core_modules_use_no_global_rng_and_no_print():
    offenders = []
    for name in CORE_MODULES:
        tree = ast.parse((CORE / name).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                    and node.func.id == "print":
                offenders.append(f"{name}: print")
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Attribute) \
                    and node.value.attr == "random" and node.attr != "Generator" \
                    and node.attr != "default_rng":
                offenders.append(f"{name}: np.random.{node.attr}")
    assert not offenders, offenders
