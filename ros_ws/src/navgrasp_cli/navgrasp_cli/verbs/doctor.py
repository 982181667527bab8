"""`ros2 doctor [--report | --report-failed] [--include-warnings]`: the graph checks of
ros2doctor that need no network or package metadata:

- topic: a publisher without subscriber, or a subscriber without publisher (a warning);
- middleware: each publisher/subscriber pair of a topic whose QoS is incompatible (an
  error; a pair that may not connect, a warning), by rclpy's qos_check_compatible.

Warnings are printed on stderr ('UserWarning: ...', ERROR: for errors), then 'All N checks
passed' or 'N/M check(s) failed' with the failed modules; exit 0 either way (ros2cli).
--report prints the reports: TOPIC LIST, QOS COMPATIBILITY LIST and NODE LIST (the nodes
on this domain; ros2doctor has no such report: ours).
"""
from __future__ import annotations

import argparse
import re
import sys
from typing import List, Tuple

from rclpy.qos import QoSCompatibility, qos_check_compatible

from ..core.graph_text import is_hidden, node_lines
from ..core.report import checks_summary, report_text
from .graph import CliNode, add_spin_time

SKIP_TOPICS = ("/parameter_events", "/rosout")   # as ros2doctor's topic check
Warn = List[str]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--report", "-r", action="store_true", help="Print all reports.")
    group.add_argument("--report-failed", "-rf", action="store_true",
                       help="Print reports of failed checks only.")
    parser.add_argument("--include-warnings", "-iw", action="store_true",
                        help="Include warnings as failed checks. Warnings are ignored by default.")
    add_spin_time(parser)


def _topics(cli: CliNode, skip: Tuple[str, ...] = ()) -> List[Tuple[str, List[str]]]:
    return [(n, t) for n, t in sorted(cli.topics()) if not is_hidden(n) and n not in skip]


def _strip_level(text: str) -> str:
    found = re.match(r"^(?i:warning|error): (.*)", text)
    return found.group(1) if found else text


def topic_check(cli: CliNode) -> Tuple[Warn, Warn, list]:
    """(warnings, errors, report items) of the topic check."""
    warnings, items = [], []
    for topic, _ in _topics(cli, SKIP_TOPICS):
        pubs, subs = cli.node.count_publishers(topic), cli.node.count_subscribers(topic)
        if pubs and not subs:
            warnings.append(f"Publisher without subscriber detected on {topic}.")
        elif subs and not pubs:
            warnings.append(f"Subscriber without publisher detected on {topic}.")
        items += [("topic", topic), ("publisher count", pubs), ("subscriber count", subs)]
    if not items:
        items = [("topic", "none"), ("publisher count", 0), ("subscriber count", 0)]
    return warnings, [], items


def qos_check(cli: CliNode) -> Tuple[Warn, Warn, list]:
    """(warnings, errors, report items) of the QoS compatibility check."""
    warnings, errors, items = [], [], []
    for topic, _ in _topics(cli):
        for pub in cli.node.get_publishers_info_by_topic(topic):
            for sub in cli.node.get_subscriptions_info_by_topic(topic):
                compatibility, reason = qos_check_compatible(pub.qos_profile, sub.qos_profile)
                if compatibility == QoSCompatibility.WARNING:
                    warnings.append(f"QoS compatibility warning found on topic '{topic}': "
                                    f"{_strip_level(reason)}")
                elif compatibility == QoSCompatibility.ERROR:
                    errors.append(f"QoS compatibility error found on topic '{topic}': "
                                  f"{_strip_level(reason)}")
                items += [("topic [type]", f"{topic} [{pub.topic_type}]"),
                          ("publisher node", pub.node_name), ("subscriber node", sub.node_name),
                          ("compatibility status",
                           "OK" if compatibility == QoSCompatibility.OK else reason)]
    if not items:
        items = [("compatibility status", "No publisher/subscriber pairs found")]
    return warnings, errors, items


def main(args: argparse.Namespace) -> int:
    with CliNode() as cli:
        cli.catch_up_with_daemon()   # then every endpoint's QoS is known here too
        cli.settle(lambda: (tuple((n, tuple(t)) for n, t in sorted(cli.topics())),
                            tuple(sorted(cli.node_names()))), min_s=args.spin_time)
        results = {"topic": ("TOPIC LIST", topic_check(cli)),
                   "middleware": ("QOS COMPATIBILITY LIST", qos_check(cli))}
        nodes = node_lines(cli.node_names(), include_hidden=False)
    node_report = report_text("NODE LIST", [("node", n) for n in nodes] or [("node", "none")])
    if args.report:
        sys.stdout.write("".join(report_text(name, items)
                                 for name, (_, _, items) in results.values()) + node_report)
        return 0
    failed = []
    for category, (_, (warnings, errors, _)) in results.items():
        for text in warnings:
            print(f"UserWarning: {text}", file=sys.stderr)
        for text in errors:
            print(f"UserWarning: ERROR: {text}", file=sys.stderr)
        if errors or (args.include_warnings and warnings):
            failed.append(category)
    sys.stdout.write(checks_summary(failed, len(results)))
    if args.report_failed and failed:
        sys.stdout.write("".join(report_text(results[c][0], results[c][1][2]) for c in failed))
    return 0
