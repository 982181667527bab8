"""One mission run in a figure: the robot's top-down trajectory beside the FSM's state
timeline over sim time.

    ros2 run navgrasp_eval plot_mission <run directory or bag> [-o figure.png]
    python -m navgrasp_eval.plot_mission bags/run_<stamp>_seed<N> -o run.png

Left, the room from above: walls, table and cubes (``initial_map.json``, else the bag's
``/semantic_map``), the cylinder's start (``/ground_truth/target_pose``, when recorded),
the true trajectory (``/ground_truth/odom``) coloured by the FSM's state at each instant,
the estimate (``/localization/pose``) dashed, a marker where the state changed. Right,
the state over sim time, with the referee's grasp-verified and placed times
(``summary.json``, when present). The FSM's history comes from ``fsm_history.json``, else
from the bag's last ``/fsm/state``. The default output is ``<run>/mission.png``.

Evaluation only (it reads ground truth). A missing or broken input ends it with exit code
2 and one line saying what is wrong.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

STATES = ("idle", "search", "navigate", "approach", "grasp", "lift", "place", "success", "failure")
STATE_COLORS = {"idle": "#9e9e9e", "search": "#1f77b4", "navigate": "#2ca02c", "approach": "#bcbd22",
                "grasp": "#ff7f0e", "lift": "#d62728", "place": "#9467bd", "success": "#17becf",
                "failure": "#000000"}
CUBE_COLORS = {"blue": "#1f4fd8", "pink": "#f48fb1", "orange": "#fb8c00", "yellow": "#fdd835",
               "black": "#212121", "green": "#43a047", "purple": "#8e24aa", "white": "#eeeeee"}
MAX_PNG_DPI = 110
LABEL_MERGE_M = 0.35  # m, state changes this close on the map share one label
ZOOM_PAD_M = 1.2  # m, the map shows the trajectory and the table with this margin


class PlotError(RuntimeError):
    """A missing or unreadable input (the message is the one line printed)."""


@dataclass
class Run:
    name: str
    semantic_map: object  # navgrasp_common.core.semantic_map.SemanticMap
    history: List[Tuple[str, float, str]]  # (state, entered at s, why)
    end_s: float  # the last instant the run covers
    truth: List[Tuple[float, float, float]]  # (t s, x, y) of base_link, ground truth
    estimate: List[Tuple[float, float, float]]  # (t s, x, y), the particle filter's
    target: Optional[Tuple[float, float]]  # the cylinder's first true position
    verdict: Optional[dict]  # the referee's, from summary.json


def _bag_of(path: str) -> str:
    from navgrasp_bag.core.bagfile import mcap_path
    try:
        return mcap_path(path)
    except FileNotFoundError as exc:
        raise PlotError(str(exc)) from None


def _read_json(path: str, what: str):
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except ValueError as exc:
        raise PlotError(f"{what} {path} is not valid JSON: {exc}") from None


def _messages(bag: str, topics: Sequence[str]) -> Dict[str, list]:
    """(log time s, message) per topic."""
    import rclpy.serialization
    from navgrasp_bag.recorder_node import message_class
    from navgrasp_bag.core.bagfile import read_messages
    out: Dict[str, list] = {t: [] for t in topics}
    try:
        for m in read_messages(bag, list(topics)):
            out[m.topic].append((m.log_time_ns / 1e9,
                                 rclpy.serialization.deserialize_message(m.data, message_class(m.type))))
    except Exception as exc:  # mcap raises its own errors for a torn or foreign file
        raise PlotError(f"cannot read the bag {bag}: {type(exc).__name__}: {exc}") from None
    return out


def _history(doc, where: str) -> List[Tuple[str, float, str]]:
    try:
        rows = [(str(s), float(t), str(why)) for s, t, why in doc["history"]]
    except (KeyError, TypeError, ValueError) as exc:
        raise PlotError(f"{where}: no FSM history ([state, t_s, why] rows): {exc!r}") from None
    if not rows or any(s not in STATES for s, _, _ in rows):
        raise PlotError(f"{where}: empty history or an unknown state")
    return rows


def load_run(path: str) -> Run:
    """Everything the figure needs from a run directory (or a bag directory / .mcap file)."""
    from navgrasp_common.core.semantic_map import SemanticMapError, parse_semantic_map
    from navgrasp_common.stamps import ns_of
    if not os.path.exists(path):
        raise PlotError(f"no run directory or bag at {path}")
    run_dir = path if os.path.isdir(path) else os.path.dirname(path)
    bag = _bag_of(path)
    msgs = _messages(bag, ["/ground_truth/odom", "/localization/pose", "/fsm/state", "/semantic_map",
                           "/ground_truth/target_pose"])
    map_path = os.path.join(run_dir, "initial_map.json")
    try:
        if os.path.exists(map_path):
            with open(map_path, encoding="utf-8") as fh:
                smap = parse_semantic_map(fh.read())
        elif msgs["/semantic_map"]:
            smap = parse_semantic_map(msgs["/semantic_map"][-1][1].data)
        else:
            raise PlotError(f"no initial_map.json in {run_dir} and no /semantic_map in the bag")
    except SemanticMapError as exc:
        raise PlotError(f"bad semantic map: {exc}") from None
    hist_path = os.path.join(run_dir, "fsm_history.json")
    if os.path.exists(hist_path):
        history = _history(_read_json(hist_path, "FSM history"), hist_path)
    elif msgs["/fsm/state"]:
        history = _history(json.loads(msgs["/fsm/state"][-1][1].data), "the bag's last /fsm/state")
    else:
        raise PlotError(f"no fsm_history.json in {run_dir} and no /fsm/state in the bag")
    truth = [(ns_of(m.header.stamp) / 1e9, m.pose.pose.position.x, m.pose.pose.position.y)
             for _, m in msgs["/ground_truth/odom"]]
    if not truth:
        raise PlotError(f"the bag {bag} has no /ground_truth/odom (the true trajectory)")
    estimate = [(ns_of(m.header.stamp) / 1e9, m.pose.pose.position.x, m.pose.pose.position.y)
                for _, m in msgs["/localization/pose"]]
    targets = msgs["/ground_truth/target_pose"]
    target = (targets[0][1].pose.position.x, targets[0][1].pose.position.y) if targets else None
    summary_path = os.path.join(run_dir, "summary.json")
    verdict = _read_json(summary_path, "referee summary").get("referee") if os.path.exists(summary_path) else None
    end_s = max(truth[-1][0], history[-1][1])
    name = os.path.basename(os.path.normpath(run_dir if os.path.isdir(path) else path))
    return Run(name, smap, history, end_s, truth, estimate, target, verdict)


def state_at(history: Sequence[Tuple[str, float, str]], t: float) -> str:
    """The FSM's state at sim time ``t`` (the first state before its first entry)."""
    state = history[0][0]
    for s, t0, _ in history:
        if t0 > t:
            break
        state = s
    return state


def _rect(ax, cx, cy, yaw, length, depth, **style):
    from matplotlib.patches import Polygon
    c, s = math.cos(yaw), math.sin(yaw)
    corners = [(cx + c * dx - s * dy, cy + s * dx + c * dy)
               for dx, dy in ((length / 2, depth / 2), (-length / 2, depth / 2),
                              (-length / 2, -depth / 2), (length / 2, -depth / 2))]
    ax.add_patch(Polygon(corners, closed=True, **style))


def _draw_map(ax, run: Run) -> None:
    m = run.semantic_map
    w = m.room.walls
    t = m.room.wall_thickness
    from matplotlib.patches import Rectangle
    ax.add_patch(Rectangle((w.x_min - t / 2, w.y_min - t / 2), w.x_max - w.x_min + t, w.y_max - w.y_min + t,
                           fill=False, lw=3, ec="#555555"))
    tb = m.table
    _rect(ax, tb.pose.x, tb.pose.y, tb.pose.yaw, tb.size[0], tb.size[1], fc="#c8a27a", ec="#7b5a3a",
          label="table")
    for o in m.obstacles:
        _rect(ax, o.pose.x, o.pose.y, o.pose.yaw, o.size[0], o.size[1], fc=CUBE_COLORS.get(o.color, "#777777"),
              ec="#333333", lw=0.8)
    if run.target is not None:
        ax.plot(*run.target, "o", ms=7, mfc="#e53935", mec="white", label="cylinder (start)")
    # the true trajectory, one colour per state
    segments, colors = [], []
    for (t0, x0, y0), (t1, x1, y1) in zip(run.truth, run.truth[1:]):
        segments.append([(x0, y0), (x1, y1)])
        colors.append(STATE_COLORS[state_at(run.history, t0)])
    from matplotlib.collections import LineCollection
    ax.add_collection(LineCollection(segments, colors=colors, linewidths=4, zorder=2,
                                     label="true trajectory (/ground_truth/odom)"))
    if run.estimate:
        ax.plot([p[1] for p in run.estimate], [p[2] for p in run.estimate], "--", color="black", lw=0.7,
                zorder=3, label="estimate (/localization/pose)")
    # a marker where the state changed, on the true trajectory at that instant; changes
    # where the robot stood still share one label
    groups: List[Tuple[float, float, List[str]]] = []
    for state, t_s, _ in run.history[1:]:
        x, y = _position_at(run.truth, t_s)
        ax.plot(x, y, "o", ms=6, mfc=STATE_COLORS[state], mec="black", mew=0.8, zorder=4)
        if groups and math.hypot(x - groups[-1][0], y - groups[-1][1]) < LABEL_MERGE_M:
            groups[-1][2].append(f"{state} {t_s:.1f} s")
        else:
            groups.append((x, y, [f"{state} {t_s:.1f} s"]))
    for k, (x, y, lines) in enumerate(groups):  # labels alternately above and below the path
        ax.annotate("\n".join(lines), (x, y), textcoords="offset points", xytext=(6, 8 if k % 2 == 0 else -10),
                    va="bottom" if k % 2 == 0 else "top", fontsize=7,
                    bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="#999999", alpha=0.85), zorder=5)
    x0, y0 = run.truth[0][1], run.truth[0][2]
    ax.plot(x0, y0, "^", ms=8, color="black", label="start", zorder=4)
    xs = [p[1] for p in run.truth] + [tb.pose.x - tb.size[0], tb.pose.x + tb.size[0]]
    ys = [p[2] for p in run.truth] + [tb.pose.y - tb.size[0], tb.pose.y + tb.size[0]]
    pad = ZOOM_PAD_M
    ax.set_xlim(max(w.x_min - 0.3, min(xs) - pad), min(w.x_max + 0.3, max(xs) + pad))
    ax.set_ylim(max(w.y_min - 0.3, min(ys) - pad), min(w.y_max + 0.3, max(ys) + pad))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, map)")
    ax.set_ylabel("y (m, map)")
    ax.grid(True, lw=0.3)
    ax.legend(loc="lower right", fontsize=7)
    ax.set_title(f"{run.name}: top-down, coloured by FSM state (as on the right)", fontsize=9)


def _position_at(track: Sequence[Tuple[float, float, float]], t: float) -> Tuple[float, float]:
    best = min(track, key=lambda p: abs(p[0] - t))
    return best[1], best[2]


def _draw_timeline(ax, run: Run) -> None:
    order = [s for s in STATES if any(h[0] == s for h in run.history)]
    level = {s: i for i, s in enumerate(order)}
    ends = [h[1] for h in run.history[1:]] + [run.end_s]
    for (state, t0, _), t1 in zip(run.history, ends):
        ax.broken_barh([(t0, max(t1 - t0, 1e-3))], (level[state] - 0.35, 0.7), color=STATE_COLORS[state])
    for (state, _, why), t1 in zip(run.history, ends):  # what each failure was, after its bar
        if state == "failure" and why:
            ax.annotate(why, (t1, level[state]), textcoords="offset points", xytext=(4, 0), va="center",
                        fontsize=7, bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.85))
    ts = [h[1] for h in run.history] + [run.end_s]
    ys = [level[h[0]] for h in run.history] + [level[run.history[-1][0]]]
    ax.step(ts, ys, where="post", color="black", lw=0.8)
    v = run.verdict or {}
    if v.get("grasp_verified_s") is not None:
        ax.axvline(v["grasp_verified_s"], color="#d62728", ls="--", lw=1.2,
                   label=f"referee: grasp verified ({v['grasp_verified_s']:.1f} s)")
    if v.get("hold_start_s") is not None:
        ax.axvline(v["hold_start_s"], color="#d62728", ls=":", lw=1.0,
                   label=f"referee: hold starts ({v['hold_start_s']:.1f} s)")
    if v.get("placed_s") is not None:
        ax.axvline(v["placed_s"], color="#9467bd", ls="--", lw=1.0,
                   label=f"referee: placed ({v['placed_s']:.1f} s)")
    ax.set_yticks(range(len(order)))
    ax.set_yticklabels(order)
    ax.set_xlim(0.0, run.end_s * 1.02)
    ax.set_ylim(-0.6, len(order) - 0.4)
    ax.invert_yaxis()
    ax.set_xlabel("sim time (s)")
    ax.grid(True, axis="x", lw=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="lower left", fontsize=7)
    outcome = f"referee {'SUCCESS' if v.get('success') else 'FAILURE'}" if v else "no referee verdict"
    ax.set_title(f"FSM state over sim time ({outcome})", fontsize=9)


def plot(run: Run, out_path: str, dpi: int = 100) -> str:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (left, right) = plt.subplots(1, 2, figsize=(12.5, 5.6), gridspec_kw={"width_ratios": [1.0, 1.15]})
    try:
        _draw_map(left, run)
        _draw_timeline(right, run)
        fig.tight_layout()
        fig.savefig(out_path, dpi=min(dpi, MAX_PNG_DPI))
    finally:
        plt.close(fig)
    return out_path


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="plot_mission", description="One mission run in a figure: the "
                                     "top-down trajectory beside the FSM's state timeline.")
    parser.add_argument("run", help="run directory (bags/run_<stamp>_seed<N>), bag directory or .mcap file")
    parser.add_argument("-o", "--output", help="PNG to write (default: <run>/mission.png)")
    parser.add_argument("--dpi", type=int, default=100, help=f"resolution (at most {MAX_PNG_DPI})")
    opts = parser.parse_args(argv)
    try:
        run = load_run(opts.run)
        out = opts.output or os.path.join(opts.run if os.path.isdir(opts.run) else os.path.dirname(opts.run),
                                          "mission.png")
        plot(run, out, opts.dpi)
    except PlotError as exc:
        print(f"plot_mission: {exc}", file=sys.stderr)
        return 2
    print(f"plot_mission: wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
