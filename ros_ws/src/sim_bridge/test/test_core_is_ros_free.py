"""Core modules never import rclpy (DESIGN.md section 2)."""
import ast
import pathlib

CORE = pathlib.Path(__file__).resolve().parents[1] / "sim_bridge" / "core"
FORBIDDEN = ("rclpy", "std_msgs", "sensor_msgs", "geometry_msgs", "nav_msgs", "rosgraph_msgs")


def test_core_modules_do_not_import_ros():
    files = sorted(CORE.glob("*.py"))
    assert len(files) >= 6
    offenders = []
    for path in files:
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            offenders += [f"{path.name}: {n}" for n in names if n.split(".")[0] in FORBIDDEN]
    assert not offenders, offenders
