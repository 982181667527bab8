"""``ros2 bag info <bag>``: what a bag holds, in ros2bag's layout."""
from __future__ import annotations

import argparse
import os
import sys
import time
from typing import List, Optional

from mcap.reader import make_reader

from .core.bagfile import mcap_path, read_topics


def _fmt_time(ns: int) -> str:
    secs = ns / 1e9
    return f"{time.strftime('%b %e %Y %H:%M:%S', time.gmtime(ns // 1_000_000_000))}." \
           f"{ns % 1_000_000_000:09d} ({secs:.9f})"


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
        n /= 1024
    return f"{n} B"


def describe(bag: str) -> str:
    path = mcap_path(bag)
    topics = read_topics(bag)
    with open(path, "rb") as fh:
        stats = make_reader(fh).get_summary().statistics
    start, end = stats.message_start_time, stats.message_end_time
    lines = [f"Files:             {os.path.basename(path)}",
             f"Bag size:          {_size(os.path.getsize(path))}",
             "Storage id:        mcap",
             "ROS Distro:        jazzy",
             f"Duration:          {(end - start) / 1e9:.9f}s",
             f"Start:             {_fmt_time(start)}",
             f"End:               {_fmt_time(end)}",
             f"Messages:          {stats.message_count}"]
    rows = [f"Topic: {t.name} | Type: {t.type} | Count: {t.count} | Serialization Format: cdr"
            for t in sorted(topics.values(), key=lambda t: t.name)]
    lines.append("Topic information: " + ("\n" + " " * 19).join(rows))
    lines += ["Service:           0", "Service information: "]
    return "\n".join(lines)


def main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(prog="ros2 bag info", description="Describe a bag.")
    parser.add_argument("bag", help="bag directory or .mcap file")
    opts = parser.parse_args(argv)
    try:
        print(describe(opts.bag))
    except (FileNotFoundError, ValueError) as exc:
        print(f"ros2 bag info: {exc}", file=sys.stderr)
        raise SystemExit(1)
