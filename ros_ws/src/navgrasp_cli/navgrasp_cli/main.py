"""The `ros2` command: the real ros2cli where it is importable, else navgrasp_cli's verbs.

    ros2 run <pkg> <exe> [args] [--ros-args ...]
    ros2 topic list | echo | hz | info | pub | type | find | bw | delay ...
    ros2 node list | info ...
    ros2 param list | get | set | dump | describe | load ...
    ros2 service list | type | call ...
    ros2 pkg list | executables | prefix ...
    ros2 interface list | package | show ...
    ros2 doctor [--report] ...
    ros2 daemon start | stop | status      (the graph daemon the listings ask)
    ros2 bag record | play | info ...      (forwarded to the navgrasp_bag executables)

Where ros2cli is importable, a command goes to it when its ros2cli package is importable
too (REAL_PACKAGES: ros2 bag needs rosbag2's ros2bag), else to ours.

Syntax and output follow ros2cli. An error is one line on stderr and exit code 1; Ctrl-C
ends echo / hz / pub with exit code 2 (ros2cli returns signal.SIGINT). Set
NAVGRASP_CLI_OWN=1 to use these verbs even where ros2cli is installed (tests do).
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import signal
import sys
from typing import Callable, List, Optional, Sequence

from .errors import INTERRUPTED_EXIT_CODE, CliError

OWN_ENV = "NAVGRASP_CLI_OWN"
SCRIPT_NAME = "ros2"
# command: (module, help); a module is imported only when its command runs, so that
# `ros2 run` never pays for importing rclpy
COMMANDS = {
    "bag": ("navgrasp_cli.verbs.bag", "Record, play and inspect bags (navgrasp_bag)"),
    "daemon": ("navgrasp_cli.verbs.daemon_verbs", "Various daemon related sub-commands"),
    "doctor": ("navgrasp_cli.verbs.doctor", "Check ROS setup and other potential issues"),
    "interface": ("navgrasp_cli.verbs.interface", "Show information about ROS interfaces"),
    "node": ("navgrasp_cli.verbs.node", "Various node related sub-commands"),
    "param": ("navgrasp_cli.verbs.param", "Various param related sub-commands"),
    "pkg": ("navgrasp_cli.verbs.pkg", "Various package related sub-commands"),
    "run": ("navgrasp_cli.verbs.run", "Run a package specific executable"),
    "service": ("navgrasp_cli.verbs.service", "Various service related sub-commands"),
    "topic": ("navgrasp_cli.verbs.topic", "Various topic related sub-commands"),
}
# the ros2cli package that provides each command; where ros2cli is importable but that
# package is not (rosbag2 has no wheel), the command is ours
REAL_PACKAGES = {"bag": "ros2bag", "daemon": "ros2cli", "doctor": "ros2doctor", "interface": "ros2interface",
                 "node": "ros2node", "param": "ros2param", "pkg": "ros2pkg", "run": "ros2run",
                 "service": "ros2service", "topic": "ros2topic"}


def _importable(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def real_ros2cli_main(argv: Optional[Sequence[str]] = None) -> Optional[Callable[[], object]]:
    """ros2cli's main when ros2cli is importable (and NAVGRASP_CLI_OWN is unset), unless
    argv's command is one of ours whose ros2cli package is missing; else None."""
    if os.environ.get(OWN_ENV):
        return None
    command = _first_positional(sys.argv[1:] if argv is None else argv)
    if command in REAL_PACKAGES and not _importable(REAL_PACKAGES[command]):
        return None
    try:
        from ros2cli.cli import main as ros2cli_main
    except ImportError:
        return None
    return ros2cli_main


def _first_positional(argv: Sequence[str]) -> Optional[str]:
    return next((a for a in argv if not a.startswith("-")), None)


COMPLETE_ENV = "_ARGCOMPLETE"   # set by the shell's argcomplete hook while completing


def _graph_names(kind: str) -> Callable[..., List[str]]:
    def names(**_kwargs) -> List[str]:
        from . import daemon
        graph = daemon.graph() or {}
        return [n if kind == "nodes" else n[0] for n in graph.get(kind, [])]
    return names


def _packages(**_kwargs) -> List[str]:
    from ament_index_python.packages import get_packages_with_prefixes
    return sorted(get_packages_with_prefixes())


# tab completion of positional arguments, by their dest (where ros2cli completes them)
COMPLETERS = {"topic_name": _graph_names("topics"), "topic": _graph_names("topics"),
              "node_name": _graph_names("nodes"), "service_name": _graph_names("services"),
              "package_name": _packages}


def _add_completers(parser: argparse.ArgumentParser) -> None:
    for action in parser._actions:  # noqa: SLF001 (argparse has no public list)
        if action.dest in COMPLETERS:
            action.completer = COMPLETERS[action.dest]


def complete() -> None:
    """Tab completion with argcomplete (`eval "$(register-python-argcomplete ros2)"`):
    commands, verbs, options, and topic, node, service and package names; exits."""
    import argcomplete
    words = os.environ.get("COMP_LINE", "").split()[1:]
    argcomplete.autocomplete(build_parser(_first_positional(words)), exclude=["-h", "--help"])


def _add_verbs(parser: argparse.ArgumentParser, module, command: str) -> None:
    """Sub-parsers for a command made of verbs (topic, node)."""
    if command == "topic":
        parser.add_argument("--include-hidden-topics", dest="include_hidden_topics_global",
                            action="store_true", help="Consider hidden topics as well")
    verbs = parser.add_subparsers(metavar="Commands", title="Commands")
    for verb, (help_text, add_arguments, verb_main) in sorted(module.VERBS.items()):
        verb_parser = verbs.add_parser(verb, help=help_text, description=help_text)
        add_arguments(verb_parser)
        _add_completers(verb_parser)
        verb_parser.set_defaults(handler=verb_main)


def build_parser(selected: Optional[str]) -> argparse.ArgumentParser:
    """The top-level parser; only the selected command's arguments are loaded."""
    parser = argparse.ArgumentParser(
        prog=SCRIPT_NAME, description=f"{SCRIPT_NAME} is an extensible command-line tool for "
        "ROS 2 (navgrasp_cli: " + ", ".join(sorted(COMMANDS)) + ").")
    commands = parser.add_subparsers(metavar="Commands", title="Commands")
    for name, (module_name, help_text) in sorted(COMMANDS.items()):
        command_parser = commands.add_parser(name, help=help_text, description=help_text)
        command_parser.set_defaults(command_parser=command_parser)
        if name != selected:
            continue
        module = importlib.import_module(module_name)
        if hasattr(module, "VERBS"):
            _add_verbs(command_parser, module, name)
        else:
            module.add_arguments(command_parser)
            _add_completers(command_parser)
            command_parser.set_defaults(handler=module.main)
    return parser


def run(argv: List[str]) -> int:
    """Parse argv (without the program name), run the verb, return the exit code."""
    if os.environ.get(COMPLETE_ENV):
        complete()
    parser = build_parser(_first_positional(argv))
    args = parser.parse_args(argv)
    handler = getattr(args, "handler", None)
    if handler is None:
        getattr(args, "command_parser", parser).print_help()
        return 0
    if getattr(args, "include_hidden_topics_global", False):
        args.include_hidden_topics = True
    try:
        return handler(args)
    except CliError as exc:
        print(exc, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return INTERRUPTED_EXIT_CODE


def main() -> int:
    """Console entry point `ros2`."""
    if _first_positional(sys.argv[1:]) != "run":
        # Ctrl-C ends a verb even when started with SIGINT ignored, as a script's background
        # job is (`ros2 topic echo /imu &`): Python then installs no KeyboardInterrupt
        # handler, and rclpy none for the verbs' own context. `ros2 run` execs the node,
        # which keeps the signal as it came.
        signal.signal(signal.SIGINT, signal.default_int_handler)
    ros2cli_main = real_ros2cli_main()
    if ros2cli_main is not None:
        return ros2cli_main()
    return run(sys.argv[1:])


if __name__ == "__main__":
    sys.exit(main())
