"""The error type of the ros2 command (no rclpy here: `ros2 run` must start fast)."""

INTERRUPTED_EXIT_CODE = 2  # Ctrl-C: ros2cli returns signal.SIGINT as the exit code


class CliError(RuntimeError):
    """A user-facing error: main prints str(error) as one line on stderr and exits 1."""
