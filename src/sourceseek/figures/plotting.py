"""Figures. Headless (Agg); each function returns the matplotlib Figure so callers can adjust it."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
# long paths are drawn in chunks (Agg's own fix for "Exceeded cell block limit")
matplotlib.rcParams["agg.path.chunksize"] = 10000
MAX_POINTS = 50_000  # a line is drawn from at most this many of its samples
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..sim.results import RunResult  # noqa: E402
from ..world.fields import Field  # noqa: E402
from ..world.obstacles import Obstacles  # noqa: E402

# The paper's colours: proposed design red, literature baseline blue.
COLOURS = {"gekf": "tab:red", "durr": "tab:blue"}
LABELS = {"gekf": "proposed (GEKF)", "durr": "baseline (Dürr et al.)"}
_CYCLE = ["tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive"]


def _shown(a: np.ndarray, limit: float = 1e6) -> np.ndarray:
    """The values a figure can draw: a diverged run's inf and 1e250 become gaps."""
    a = np.asarray(a, dtype=float)
    return np.where(np.isfinite(a) & (np.abs(a) < limit), a, np.nan)


def _stride(n: int) -> slice:
    """Every k-th of ``n`` samples, so that at most MAX_POINTS are drawn (and the last)."""
    return slice(None, None, max(1, -(-n // MAX_POINTS)))


def style(name: str, index: int = 0) -> tuple[str, str]:
    """Colour and legend label of a controller."""
    return COLOURS.get(name, _CYCLE[index % len(_CYCLE)]), LABELS.get(name, name)


def draw_obstacles(ax, obstacles: Obstacles | None) -> None:
    """Each obstacle's footprint, filled: solid to the ceiling, hatched when it is lower (a
    lamp above it lights what lies beyond).
    """
    for o in obstacles.items if obstacles is not None else ():
        xs, ys = o.shape.exterior.xy
        low = math.isfinite(o.height)
        ax.fill(
            xs,
            ys,
            facecolor="0.55" if not low else "0.8",
            edgecolor="0.3",
            lw=0.6,
            hatch="//" if low else None,
            zorder=2,
        )


def paper_figure(
    runs: Sequence[RunResult],
    field: Field | None = None,
    title: str = "",
    obstacles: Obstacles | None = None,
) -> Figure:
    """The paper's simulation figure: x(t), y(t) and the planar trajectory, one line per run
    (with the world's obstacles, if it has any).
    """
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), layout="constrained")
    ax_x, ax_y, ax_xy = axes
    src = runs[0].source
    if field is not None:
        pts = np.vstack([r.position for r in runs] + [np.atleast_2d(src)])
        _contour(ax_xy, field, pts[np.all(np.abs(_shown(pts, 1e3)) >= 0, axis=1)])
    draw_obstacles(ax_xy, obstacles)
    # draw the first run (the proposed design) last, on top of the baseline's wide oscillation
    for i, run in reversed(list(enumerate(runs))):
        colour, label = style(run.controller, i)
        z = 3 + len(runs) - i
        k = _stride(run.time.size)
        x, y = _shown(run["x"][k], 1e3), _shown(run["y"][k], 1e3)
        ax_x.plot(run.time[k], x, color=colour, lw=0.8, label=label, zorder=z)
        ax_y.plot(run.time[k], y, color=colour, lw=0.8, label=label, zorder=z)
        ax_xy.plot(x, y, color=colour, lw=0.6, label=label, zorder=z)
        stop = run.metrics.stop_time_s
        if stop is not None:
            for ax in (ax_x, ax_y):
                ax.axvline(stop, color=colour, ls=":", lw=1)
    track = np.broadcast_to(src, (runs[0].time.size, 2)) if src.ndim == 1 else src
    k0 = _stride(runs[0].time.size)
    for ax, col, name in ((ax_x, 0, "x"), (ax_y, 1, "y")):
        ax.plot(runs[0].time[k0], track[k0, col], color="k", ls="--", lw=0.8)  # the source
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"{name} (m)")
        ax.grid(alpha=0.3)
    stops = np.unique(np.round(track, 9), axis=0)  # every position the source took
    ax_xy.plot(
        stops[:, 0],
        stops[:, 1],
        marker="*",
        color="gold",
        mec="k",
        ms=14,
        ls="",
        label="source" if len(stops) == 1 else "source positions",
    )
    start = runs[0].position[0]
    ax_xy.plot(*start, marker="o", color="k", ls="", label="start")
    ax_xy.set_xlabel("x (m)")
    ax_xy.set_ylabel("y (m)")
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.grid(alpha=0.3)
    handles, labels = ax_x.get_legend_handles_labels()
    ax_x.legend(handles[::-1], labels[::-1], loc="upper right", fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def _contour(ax, field: Field, pts: np.ndarray) -> None:
    """The field's contour lines over the box around ``pts`` (n, 2)."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.15 * max(hi - lo) + 0.05
    gx, gy = np.meshgrid(
        np.linspace(lo[0] - pad, hi[0] + pad, 120), np.linspace(lo[1] - pad, hi[1] + pad, 120)
    )
    vals = np.asarray(field.value(np.column_stack([gx.ravel(), gy.ravel()]))).reshape(gx.shape)
    ax.contour(gx, gy, vals, levels=15, colors="0.75", linewidths=0.6)


def world_figure(
    field: Field,
    start: Sequence[float],
    heading: float,
    obstacles: Obstacles | None = None,
    fence: np.ndarray | None = None,
    radius: float = 0.0,
    title: str = "",
) -> Figure:
    """The world before a run: the field's contour (with the obstacles' shadows, where they
    cast any), the obstacles, the fence, the robot's footprint at its start and its heading,
    and the source.
    """
    fig, ax = plt.subplots(figsize=(6.5, 6), layout="constrained")
    src = np.asarray(field.source_position(0.0))
    pts = [np.atleast_2d(src), np.atleast_2d(start)]
    if obstacles is not None and len(obstacles):
        lo_x, lo_y, hi_x, hi_y = obstacles.union().bounds
        pts.append(np.array([[lo_x, lo_y], [hi_x, hi_y]]))
    if fence is not None:
        pts.append(fence)
    _contour(ax, field, np.vstack(pts))
    draw_obstacles(ax, obstacles)
    if fence is not None:
        loop = np.vstack([fence, fence[:1]])
        ax.plot(loop[:, 0], loop[:, 1], color="tab:red", ls="--", lw=0.8, label="fence")
    x, y = start
    if radius > 0:
        ax.add_patch(plt.Circle((x, y), radius, fill=False, color="tab:blue", lw=0.8))
    ax.annotate(
        "",
        (x + 0.2 * math.cos(heading), y + 0.2 * math.sin(heading)),
        (x, y),
        arrowprops={"arrowstyle": "->", "color": "tab:blue"},
    )
    ax.plot(x, y, "o", color="tab:blue", ms=5, label="start")
    ax.plot(*src, marker="*", color="gold", mec="k", ms=14, ls="", label="source")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def signals_figure(runs: Sequence[RunResult], limits: tuple[float, float] | None = None) -> Figure:
    """Distance to the source, dither amplitude a(t), forward speed v(t) and turn rate omega(t),
    one line per run; ``limits = (v_max, omega_max)`` draws the robot's bands.
    """
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True, layout="constrained")
    for i, run in enumerate(runs):
        colour, label = style(run.controller, i)
        axes[0].semilogy(
            run.time, np.maximum(_shown(run.distance), 1e-5), color=colour, lw=0.8, label=label
        )
        if "a" in run.signals:
            axes[1].semilogy(run.time, np.maximum(_shown(run["a"]), 1e-6), color=colour, lw=0.8)
        axes[2].plot(run.time, _shown(run["v"]), color=colour, lw=0.3, alpha=0.7)
        if "omega" in run.signals:
            axes[3].plot(run.time, _shown(run["omega"]), color=colour, lw=0.5, alpha=0.7)
    if limits is not None:
        for ax, lim in ((axes[2], limits[0]), (axes[3], limits[1])):
            ax.axhspan(-lim, lim, color="0.85", zorder=0, label="robot's limits")
            ax.axhline(lim, color="k", lw=0.6, ls=":")
            ax.axhline(-lim, color="k", lw=0.6, ls=":")
        axes[2].legend(fontsize=8, loc="upper right")
    axes[0].axhline(runs[0].metric_radius, color="k", ls="--", lw=0.8)
    axes[0].set_ylabel("distance to source (m)")
    axes[1].set_ylabel("dither amplitude a")
    axes[2].set_ylabel("v (m/s), applied")
    axes[3].set_ylabel("omega (rad/s), applied")
    axes[3].set_xlabel("t (s)")
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    return fig


def animate(
    run: RunResult,
    field: Field,
    path: str | Path,
    frames: int = 120,
    fps: int = 20,
    obstacles: Obstacles | None = None,
    rays: bool = False,
) -> Path:
    """An animated GIF of one run over the field's contour: the path so far, the robot, the
    source (moving, if it moves); with ``rays``, the lidar's latest kept scan as rays from the
    lidar to its returns (a run with scans: ``RunResult.scans``). Written whole or not at all.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from PIL import Image

    from ..output import write_with

    x, y = _shown(run["x"], 1e3), _shown(run["y"], 1e3)
    src = np.broadcast_to(run.source, (run.time.size, 2))
    fig, ax = plt.subplots(figsize=(5.5, 5.5), layout="constrained")
    pts = np.column_stack([x, y])
    _contour(ax, field, np.vstack([pts[np.isfinite(pts).all(axis=1)], src]))
    draw_obstacles(ax, obstacles)
    colour, label = style(run.controller)
    (trail,) = ax.plot([], [], color=colour, lw=0.7)
    (robot,) = ax.plot([], [], "o", color=colour, ms=7)
    (star,) = ax.plot([], [], "*", color="gold", mec="k", ms=15)
    scans = run.scans if rays else None
    beams = LineCollection([], colors="red", linewidths=0.3, alpha=0.5)
    ax.add_collection(beams)
    title = ax.set_title("")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    idx = np.linspace(0, run.time.size - 1, frames).astype(int)

    def update(k):
        i = idx[k]
        trail.set_data(x[: i + 1], y[: i + 1])
        robot.set_data([x[i]], [y[i]])
        star.set_data([src[i, 0]], [src[i, 1]])
        if scans is not None and len(scans):
            j = max(0, int(np.searchsorted(scans.t, run.time[i], side="right")) - 1)
            bx, by, bth = scans.pose[j]
            ox = bx + scans.mount[0] * np.cos(bth) - scans.mount[1] * np.sin(bth)
            oy = by + scans.mount[0] * np.sin(bth) + scans.mount[1] * np.cos(bth)
            beams.set_segments([[(ox, oy), (px, py)] for px, py in scans.points(j)])
        title.set_text(f"{label}, t = {run.time[i]:.0f} s")

    # the contour, the axes and the layout are drawn once; each frame draws only what moves
    # over a copy of them (a full redraw per frame, layout and all, took 0.5 s a frame)
    moving = (trail, robot, star, beams, title)
    for artist in moving:
        artist.set_animated(True)
    canvas = FigureCanvasAgg(fig)  # (whatever the backend: blitting needs Agg's buffer)
    try:
        update(0)  # (the layout makes room for the title's text)
        canvas.draw()
        fig.set_layout_engine("none")
        still = canvas.copy_from_bbox(fig.bbox)
        images = []
        for k in range(frames):
            update(k)
            canvas.restore_region(still)
            for artist in moving:
                fig.draw_artist(artist)
            images.append(Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy()))
    finally:
        plt.close(fig)

    def write(tmp):
        images[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=round(1000 / fps),
            loop=0,
        )

    return write_with(Path(path), write)


def save(fig: Figure, path: str | Path, dpi: int = 130) -> Path:
    """Write ``fig`` to ``path`` (PNG, whole or not at all) and close it."""
    from ..output import write_with

    try:
        return write_with(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format="png"))
    finally:
        plt.close(fig)


def distance_band_figure(groups: dict[str, list[dict]], radius: float) -> Figure:
    """Distance to the source over time: median line and interquartile band per controller.

    ``groups`` maps a controller name to its runs' kept signals (``t`` and ``distance``).
    """
    fig, ax = plt.subplots(figsize=(9, 4.5), layout="constrained")
    for i, (name, sigs) in enumerate(groups.items()):
        colour, label = style(name.split("[")[0], i)
        t = sigs[0]["t"]
        d = np.vstack([s["distance"] for s in sigs])
        q1, med, q3 = np.percentile(d, [25, 50, 75], axis=0)
        ax.fill_between(
            t, np.maximum(q1, 1e-5), np.maximum(q3, 1e-5), color=colour, alpha=0.25, lw=0
        )
        ax.semilogy(
            t,
            np.maximum(med, 1e-5),
            color=colour,
            lw=1.2,
            label=f"{label} (median, IQR)" if name == name.split("[")[0] else name,
        )
    ax.axhline(radius, color="k", ls="--", lw=0.8, label=f"{radius} m")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("distance to source (m), largest in each second")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return fig


def time_to_source_boxplot(values: dict[str, list[float]], n_runs: dict[str, int]) -> Figure:
    """Box plots of time to source per controller (runs that reached; the count is labelled)."""
    fig, ax = plt.subplots(figsize=(max(5, 1.6 * len(values)), 4.5), layout="constrained")
    names = list(values)
    data = [values[n] if values[n] else [np.nan] for n in names]
    bp = ax.boxplot(
        data,
        tick_labels=[f"{n}\n{len(values[n])}/{n_runs[n]} reached" for n in names],
        patch_artist=True,
    )
    for i, (patch, n) in enumerate(zip(bp["boxes"], names, strict=True)):
        patch.set_facecolor(style(n.split("[")[0], i)[0])
        patch.set_alpha(0.5)
    ax.set_ylabel("time to source (s)")
    ax.grid(alpha=0.3, axis="y")
    return fig


def trajectories_figure(
    trajs: dict[str, dict], field: Field, source: np.ndarray, obstacles: Obstacles | None = None
) -> Figure:
    """One trajectory per controller over the field's contour (and the world's obstacles)."""
    fig, ax = plt.subplots(figsize=(6.5, 6), layout="constrained")
    _contour(
        ax,
        field,
        np.vstack([np.column_stack([s["x"], s["y"]]) for s in trajs.values()] + [source[None]]),
    )
    draw_obstacles(ax, obstacles)
    for i, (name, s) in enumerate(trajs.items()):
        colour, label = style(name.split("[")[0], i)
        ax.plot(s["x"], s["y"], color=colour, lw=0.6, label=name)
    ax.plot(*source, marker="*", color="gold", mec="k", ms=14, ls="", label="source")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig
