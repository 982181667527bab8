"""`ros2 daemon start|stop|status`: the graph daemon (navgrasp_cli.daemon), with ros2cli's
messages."""
from __future__ import annotations

import argparse
from typing import Callable, Dict, Tuple

from .. import daemon


def _no_arguments(parser: argparse.ArgumentParser) -> None:
    del parser


def start_main(args: argparse.Namespace) -> int:
    if daemon.request("ping", timeout_s=1.0) is not None:
        print("The daemon is already running")
        return 0
    print("The daemon has been started" if daemon.start() else "The daemon did not start")
    return 0


def stop_main(args: argparse.Namespace) -> int:
    answer = daemon.request(daemon.STOP, timeout_s=5.0)
    print("The daemon has been stopped" if answer else "The daemon is not running")
    return 0


def status_main(args: argparse.Namespace) -> int:
    running = daemon.request("ping", timeout_s=1.0) is not None
    print("The daemon is running" if running else "The daemon is not running")
    return 0


VERBS: Dict[str, Tuple[str, Callable, Callable]] = {
    "start": ("Start the daemon if it isn't running", _no_arguments, start_main),
    "status": ("Output the status of the daemon", _no_arguments, status_main),
    "stop": ("Stop the daemon if it is running", _no_arguments, stop_main),
}
