"""A* against a brute-force Dijkstra, shortcuts, smoothing, the connectivity test."""
import heapq
import math

import numpy as np
import pytest

from planner.core.search import (astar, coarse_components, polyline_costs, resample, segment_cells, segment_cost,
                                 segment_free, shortcut, smooth)

STEPS = [(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1) if (di, dj) != (0, 0)]


def dijkstra(mult: np.ndarray, start, goal) -> float:
    """Reference: plain Dijkstra over the same graph (8-connected, no corner cutting, a
    step costing its length times the mean multiplier of its two cells)."""
    nx, ny = mult.shape
    best = {start: 0.0}
    heap = [(0.0, start)]
    done = set()
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        if u == goal:
            return d
        done.add(u)
        for di, dj in STEPS:
            v = (u[0] + di, u[1] + dj)
            if not (0 <= v[0] < nx and 0 <= v[1] < ny) or not np.isfinite(mult[v]):
                continue
            if di and dj and not (np.isfinite(mult[u[0] + di, u[1]]) and np.isfinite(mult[u[0], u[1] + dj])):
                continue
            nd = d + math.hypot(di, dj) * (mult[u] + mult[v]) / 2.0
            if nd < best.get(v, math.inf):
                best[v] = nd
                heapq.heappush(heap, (nd, v))
    return math.inf


def path_cost(mult: np.ndarray, cells: np.ndarray) -> float:
    total = 0.0
    for a, b in zip(cells[:-1], cells[1:]):
        di, dj = b - a
        assert max(abs(di), abs(dj)) == 1  # 8-connected steps
        if di and dj:
            assert np.isfinite(mult[a[0] + di, a[1]]) and np.isfinite(mult[a[0], a[1] + dj])
        total += math.hypot(di, dj) * (mult[tuple(a)] + mult[tuple(b)]) / 2.0
    return total


@pytest.mark.parametrize("seed", range(40))
def test_astar_finds_the_brute_force_shortest_path(seed):
    rng = np.random.default_rng(seed)
    shape = tuple(rng.integers(5, 16, size=2))
    mult = 1.0 + 3.0 * rng.random(shape) ** 2
    mult[rng.random(shape) < rng.uniform(0.0, 0.35)] = np.inf
    free = np.argwhere(np.isfinite(mult))
    if len(free) < 2:
        pytest.skip("no free cells")
    start, goal = (tuple(int(v) for v in free[k]) for k in rng.choice(len(free), 2, replace=False))
    expected = dijkstra(mult, start, goal)
    res = astar(mult, start, goal, resolution=0.05)
    if math.isinf(expected):
        assert res.cells is None and math.isinf(res.cost)
        return
    assert res.cells is not None
    assert tuple(res.cells[0]) == start and tuple(res.cells[-1]) == goal
    assert res.cost == pytest.approx(expected * 0.05, rel=1e-9)
    assert path_cost(mult, res.cells) == pytest.approx(expected, rel=1e-9)


def test_astar_refuses_blocked_or_outside_ends():
    mult = np.ones((6, 6))
    mult[2, 2] = np.inf
    assert astar(mult, (0, 0), (2, 2)).cells is None
    assert astar(mult, (2, 2), (0, 0)).cells is None
    assert astar(mult, (0, 0), (6, 0)).cells is None
    assert astar(mult, (0, 0), (0, 0)).cells.tolist() == [[0, 0]]


def test_astar_gives_up_when_the_connectivity_test_says_so():
    mult = np.ones((60, 60))
    mult[:, 30] = np.inf  # a wall: two halves
    calls = []

    def still_possible():
        calls.append(1)
        return False

    res = astar(mult, (5, 5), (5, 50), check_after=100, still_possible=still_possible)
    assert res.cells is None and res.expansions == 100 and calls == [1]


def test_coarse_components_separate_disconnected_regions():
    blocked = np.zeros((40, 40), dtype=bool)
    blocked[:, 18:24] = True  # a thick wall: no fine path from left to right
    labels = coarse_components(blocked, 4)
    assert labels[0, 0] != labels[0, -1] and labels[0, 0] >= 0
    assert labels[0, 0] == labels[-1, 0]
    blocked[30:, 18:24] = False  # a gap: connected
    labels = coarse_components(blocked, 4)
    assert labels[0, 0] == labels[0, -1]


def test_segment_checks_and_shortcut_keep_cost():
    res, origin = 0.1, (0.0, 0.0)
    mult = np.ones((50, 50))
    mult[20:30, 20:30] = np.inf
    assert not segment_free(~np.isfinite(mult), res, origin, np.array([1.0, 2.5]), np.array([4.0, 2.5]))
    assert segment_free(~np.isfinite(mult), res, origin, np.array([1.0, 1.0]), np.array([4.0, 1.0]))
    assert math.isinf(segment_cost(mult, res, origin, np.array([1.0, 2.5]), np.array([4.0, 2.5])))
    assert segment_cost(mult, res, origin, np.array([1.0, 1.0]), np.array([4.0, 1.0])) == pytest.approx(3.0)
    # a staircase grid path around the block: the shortcut is straighter and no dearer
    cells = astar(mult, (5, 25), (45, 25), res).cells
    pts = (cells + 0.5) * res
    short = shortcut(pts, mult, res, origin)
    assert len(short) < len(pts) / 4
    assert polyline_costs(mult, res, origin, short)[-1] <= polyline_costs(mult, res, origin, pts)[-1] + res
    assert np.allclose(short[0], pts[0]) and np.allclose(short[-1], pts[-1])


def test_smooth_rounds_corners_only_where_free():
    res, origin = 0.1, (0.0, 0.0)
    blocked = np.zeros((60, 60), dtype=bool)
    corner = np.array([3.05, 0.55])  # a left turn on cell centres
    pts = np.array([[0.55, 0.55], corner, [3.05, 3.05]])
    out = smooth(pts, blocked, res, origin, iterations=4)
    assert np.allclose(out[0], pts[0]) and np.allclose(out[-1], pts[-1])
    d = np.diff(out, axis=0)
    turns = np.abs(np.diff(np.unwrap(np.arctan2(d[:, 1], d[:, 0]))))
    assert turns.max() < math.radians(15) and sum(turns) == pytest.approx(math.pi / 2)
    blocked[27:30, 8:11] = True  # inside the turn, near the corner: smaller cuts only
    tight = smooth(pts, blocked, res, origin, iterations=4)
    assert all(segment_free(blocked, res, origin, a, b) for a, b in zip(tight[:-1], tight[1:]))
    assert np.hypot(*(tight - corner).T).min() < np.hypot(*(out - corner).T).min()
    blocked[20:30, 6:16] = True  # the whole inside of the turn: the corner stays
    kept = smooth(pts, blocked, res, origin, iterations=4)
    assert any(np.allclose(p, corner) for p in kept)
    assert all(segment_free(blocked, res, origin, a, b) for a, b in zip(kept[:-1], kept[1:]))


def test_resample_spacing_and_headings():
    poses = resample(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.52]]), 0.05)
    steps = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    assert steps.max() <= 0.05 + 1e-12 and steps.min() > 0.04
    assert poses[0, 2] == pytest.approx(0.0) and poses[-1, 2] == pytest.approx(math.pi / 2)
    assert np.allclose(poses[-1, :2], [1.0, 0.52])


@pytest.mark.parametrize("seed", range(10))
def test_segment_cells_are_every_cell_the_segment_touches(seed):
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(0.0, 2.0, size=(2, 2))
    ix, iy = segment_cells(0.1, (0.0, 0.0), a, b)
    got = set(zip(ix.tolist(), iy.tolist()))
    t = np.linspace(0.0, 1.0, 200001)  # dense sampling finds the same cells (corner touches aside)
    dense = set(zip(np.floor((a[0] + t * (b[0] - a[0])) / 0.1).astype(int).tolist(),
                    np.floor((a[1] + t * (b[1] - a[1])) / 0.1).astype(int).tolist()))
    assert got == dense
