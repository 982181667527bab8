"""The verbs of the ros2 command (run, topic, node, bag); rclpy is imported only by those
that talk to the graph, so `ros2 run` and `ros2 bag` start fast."""
