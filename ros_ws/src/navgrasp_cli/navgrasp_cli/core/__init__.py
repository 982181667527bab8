"""ROS-free parts of the ros2 command: message <-> YAML, type names, rates, graph text."""
