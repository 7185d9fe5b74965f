"""The shortest collision-free path from a start to a goal, as a lower bound on any run's time.

A robot that is a disc of radius ``r`` moves its centre through the free space: the floor minus
the obstacles grown by ``r``. Its shortest path is computed on a grid with scipy's Dijkstra
(``scipy.sparse.csgraph``) over 16 neighbours (the king's and the knight's moves), whose paths are
at most ``1 / cos(atan(1/2) / 2) = 1.0275`` times a straight segment's length. The result is a
lower bound, never more than the true length (a bound must not be beaten by a run):

- the obstacles are grown by ``r`` minus half a cell's diagonal, so every cell centre the robot
  can reach is free on the grid (the grid's free space holds the true one);
- the grid's length is divided by 1.0275 and shortened by the start's and goal's distances to
  their cell centres;
- the grid reaches 1 m past the obstacles, the start and the goal (a path that would leave it
  is longer: within a walled room none does).

It is never below the straight line. ``inf``: no path (the goal walled in).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from scipy.sparse import coo_array
from scipy.sparse.csgraph import dijkstra

from .obstacles import Obstacles

GRID_FACTOR = 1.0 / math.cos(math.atan(0.5) / 2.0)  # 16 neighbours: the worst path over a line
MARGIN = 1.0  # m of grid beyond everything
MAX_CELLS = 250_000
MOVES = [
    (di, dj)
    for di in range(-2, 3)
    for dj in range(-2, 3)
    if (di, dj) != (0, 0) and math.gcd(abs(di), abs(dj)) == 1
]


def shortest_path_length(
    obstacles: Obstacles,
    radius: float,
    start: tuple[float, float],
    goal: tuple[float, float],
    cell: float = 0.02,
) -> float:
    """A lower bound on the length (m) of the shortest path of a disc of ``radius`` from
    ``start`` to ``goal`` among ``obstacles`` (module docstring); ``inf`` if there is none.
    """
    straight = math.dist(start, goal)
    if not len(obstacles) or straight == 0.0:
        return straight
    grown = obstacles.union()
    lo_x, lo_y, hi_x, hi_y = grown.bounds
    lo_x, lo_y = min(lo_x, start[0], goal[0]) - MARGIN, min(lo_y, start[1], goal[1]) - MARGIN
    hi_x, hi_y = max(hi_x, start[0], goal[0]) + MARGIN, max(hi_y, start[1], goal[1]) + MARGIN
    cell = max(cell, math.sqrt((hi_x - lo_x) * (hi_y - lo_y) / MAX_CELLS))
    nx, ny = int(math.ceil((hi_x - lo_x) / cell)) + 1, int(math.ceil((hi_y - lo_y) / cell)) + 1
    xs, ys = lo_x + cell * np.arange(nx), lo_y + cell * np.arange(ny)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    blocked = grown.buffer(max(0.0, radius - cell * math.sqrt(0.5)), quad_segs=8)
    free = ~shapely.contains_xy(blocked, gx, gy)
    index = -np.ones((nx, ny), dtype=np.int64)
    index[free] = np.arange(int(free.sum()))
    rows, cols, lengths = [], [], []
    for di, dj in MOVES:

        def at(oi: int, oj: int, di: int = di, dj: int = dj) -> np.ndarray:
            # the cells (i + oi, j + oj) for every (i, j) whose move by (di, dj) stays inside
            return index[
                max(0, -di) + oi : nx - max(0, di) + oi, max(0, -dj) + oj : ny - max(0, dj) + oj
            ]

        a, b = at(0, 0), at(di, dj)
        both = (a >= 0) & (b >= 0)
        if abs(di) == 2 or abs(dj) == 2:  # a knight's move: the cell it passes must be free
            both &= at(di // 2 if abs(di) == 2 else 0, dj // 2 if abs(dj) == 2 else 0) >= 0
        rows.append(a[both])
        cols.append(b[both])
        lengths.append(np.full(int(both.sum()), cell * math.hypot(di, dj)))
    n = int(free.sum())
    graph = coo_array(
        (np.concatenate(lengths), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    ).tocsr()
    s_node, s_gap = _nearest_free(index, xs, ys, start)
    g_node, g_gap = _nearest_free(index, xs, ys, goal)
    if s_node < 0 or g_node < 0:
        return math.inf
    d = float(dijkstra(graph, indices=s_node, min_only=True)[g_node])
    if not math.isfinite(d):
        return math.inf
    return max(straight, d / GRID_FACTOR - s_gap - g_gap)


def _nearest_free(
    index: np.ndarray, xs: np.ndarray, ys: np.ndarray, p: tuple[float, float]
) -> tuple[int, float]:
    """The free cell nearest ``p`` within a cell's diagonal, and its distance (-1: none)."""
    cell = xs[1] - xs[0]
    i0, j0 = int(np.floor((p[0] - xs[0]) / cell)), int(np.floor((p[1] - ys[0]) / cell))
    best, gap = -1, math.inf
    for i in (i0, i0 + 1):
        for j in (j0, j0 + 1):
            if 0 <= i < index.shape[0] and 0 <= j < index.shape[1] and index[i, j] >= 0:
                d = math.hypot(xs[i] - p[0], ys[j] - p[1])
                if d < gap:
                    best, gap = int(index[i, j]), d
    return best, gap
