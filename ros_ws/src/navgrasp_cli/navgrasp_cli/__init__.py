"""navgrasp_cli: a ros2-compatible command for installs without ros2cli."""
