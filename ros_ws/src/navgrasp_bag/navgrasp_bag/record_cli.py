"""``ros2 bag record [-a | TOPIC ...] [-o DIR] [-x REGEX] [--lockstep] [--use-sim-time]``
and ``ros2 bag recover BROKEN.mcap -o DIR``: thin front ends of the recorder node and of
:func:`navgrasp_bag.core.bagfile.recover`."""
from __future__ import annotations

import argparse
import sys
from typing import List, Optional

from . import recorder_node
from .core.bagfile import recover


def record(argv: Optional[List[str]] = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(prog="ros2 bag record", description="Record topics to MCAP.")
    parser.add_argument("topics", nargs="*", help="topics to record (default with -a: all)")
    parser.add_argument("-a", "--all", action="store_true", help="record every topic")
    parser.add_argument("-o", "--output", default="", help="bag directory to create")
    parser.add_argument("-x", "--exclude-regex", default="", help="do not record matching topics")
    parser.add_argument("--lockstep", action="store_true", help="take part in the sim's lockstep")
    parser.add_argument("--use-sim-time", action="store_true", help="log_time from /clock")
    opts, ros_args = parser.parse_known_args(argv)
    if not opts.all and not opts.topics:
        parser.error("give topics to record, or -a for all")
    params = {"output": opts.output or "''", "exclude_regex": opts.exclude_regex or "''",
              "topics": "[" + ",".join(opts.topics) + "]" if opts.topics and not opts.all else "[]",
              "lockstep": str(opts.lockstep).lower(), "use_sim_time": str(opts.use_sim_time).lower()}
    args = ["recorder", "--ros-args"] + [a for k, v in params.items() for a in ("-p", f"{k}:={v}")]
    extra = ros_args[1:] if ros_args[:1] == ["--ros-args"] else ros_args
    recorder_node.main(args + extra)


def recover_main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(prog="ros2 bag recover",
                                     description="Rewrite an unfinished .mcap (e.g. after SIGKILL) "
                                                 "as a complete bag directory.")
    parser.add_argument("mcap", help="the unfinished .mcap file")
    parser.add_argument("-o", "--output", required=True, help="bag directory to create")
    opts = parser.parse_args(argv)
    messages, topics = recover(opts.mcap, opts.output)
    print(f"recovered {messages} messages on {topics} topics into {opts.output}")
