"""Core modules never import ROS, never print, never use numpy's global random state."""
import ast
import pathlib

CORE = pathlib.Path(__file__).resolve().parents[1] / "perception" / "core"
FORBIDDEN = ("rclpy", "std_msgs", "sensor_msgs", "geometry_msgs", "nav_msgs", "rosgraph_msgs",
             "visualization_msgs", "diagnostic_msgs", "trajectory_msgs", "std_srvs",
             "builtin_interfaces", "rosidl_runtime_py", "cv_bridge", "tf2_ros")
ALLOWED_THIRD_PARTY = {"numpy", "cv2", "filterpy"}
SEEDED_RANDOM = {"default_rng", "Generator", "SeedSequence"}


def _core_files():
    files = sorted(CORE.glob("*.py"))
    assert len(files) >= 8, files
    return files


def _imports(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


def test_core_modules_do_not_import_ros():
    offenders = [f"{p.name}: {n}" for p in _core_files()
                 for n in _imports(ast.parse(p.read_text())) if n.split(".")[0] in FORBIDDEN]
    assert not offenders, offenders


def test_core_uses_only_numpy_cv2_filterpy_and_stdlib():
    import sys
    stdlib = set(sys.stdlib_module_names)
    offenders = [f"{p.name}: {n}" for p in _core_files()
                 for n in _imports(ast.parse(p.read_text()))
                 if n.split(".")[0] not in ALLOWED_THIRD_PARTY | stdlib]
    assert not offenders, offenders


def test_core_has_no_print_and_no_global_numpy_random():
    offenders = []
    for path in _core_files():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print":
                offenders.append(f"{path.name}:{node.lineno} print")
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Attribute)
                    and node.value.attr == "random" and node.attr not in SEEDED_RANDOM):
                offenders.append(f"{path.name}:{node.lineno} np.random.{node.attr}")
    assert not offenders, offenders
