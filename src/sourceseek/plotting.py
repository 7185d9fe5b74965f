"""Figures. Headless (Agg); each function returns the matplotlib Figure so callers can adjust it."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .fields import Field  # noqa: E402
from .results import RunResult  # noqa: E402

# The paper's colours: proposed design red, literature baseline blue.
COLOURS = {"gekf": "tab:red", "durr": "tab:blue"}
LABELS = {"gekf": "proposed (GEKF)", "durr": "baseline (Dürr et al.)"}
_CYCLE = ["tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive"]


def style(name: str, index: int = 0) -> tuple[str, str]:
    """Colour and legend label of a controller."""
    return COLOURS.get(name, _CYCLE[index % len(_CYCLE)]), LABELS.get(name, name)


def paper_figure(runs: Sequence[RunResult], field: Field | None = None,
                 title: str = "") -> Figure:
    """The paper's simulation figure: x(t), y(t) and the planar trajectory, one line per run."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), layout="constrained")
    ax_x, ax_y, ax_xy = axes
    src = runs[0].source
    if field is not None:
        _contour(ax_xy, field, runs)
    # draw the first run (the proposed design) last, on top of the baseline's wide oscillation
    for i, run in reversed(list(enumerate(runs))):
        colour, label = style(run.controller, i)
        z = 3 + len(runs) - i
        ax_x.plot(run.time, run["x"], color=colour, lw=0.8, label=label, zorder=z)
        ax_y.plot(run.time, run["y"], color=colour, lw=0.8, label=label, zorder=z)
        ax_xy.plot(run["x"], run["y"], color=colour, lw=0.6, label=label, zorder=z)
        stop = run.metrics.stop_time_s
        if stop is not None:
            for ax in (ax_x, ax_y):
                ax.axvline(stop, color=colour, ls=":", lw=1)
    for ax, coord, name in ((ax_x, src[0], "x"), (ax_y, src[1], "y")):
        ax.axhline(coord, color="k", ls="--", lw=0.8)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"{name} (m)")
        ax.grid(alpha=0.3)
    ax_xy.plot(*src, marker="*", color="gold", mec="k", ms=14, ls="", label="source")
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


def _contour(ax, field: Field, runs: Sequence[RunResult]) -> None:
    pts = np.vstack([r.position for r in runs] + [runs[0].source[None, :]])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.15 * max(hi - lo) + 0.05
    gx, gy = np.meshgrid(np.linspace(lo[0] - pad, hi[0] + pad, 120),
                         np.linspace(lo[1] - pad, hi[1] + pad, 120))
    vals = np.asarray(field.value(np.column_stack([gx.ravel(), gy.ravel()]))).reshape(gx.shape)
    ax.contour(gx, gy, vals, levels=15, colors="0.75", linewidths=0.6)


def signals_figure(runs: Sequence[RunResult]) -> Figure:
    """Distance to the source, dither amplitude a(t) and forward speed v(t), one line per run."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True, layout="constrained")
    for i, run in enumerate(runs):
        colour, label = style(run.controller, i)
        axes[0].semilogy(run.time, np.maximum(run.distance, 1e-5), color=colour, lw=0.8,
                         label=label)
        if "a" in run.signals:
            axes[1].semilogy(run.time, np.maximum(run["a"], 1e-6), color=colour, lw=0.8)
        axes[2].plot(run.time, run["v"], color=colour, lw=0.3, alpha=0.7)
    axes[0].axhline(runs[0].metric_radius, color="k", ls="--", lw=0.8)
    axes[0].set_ylabel("distance to source (m)")
    axes[1].set_ylabel("dither amplitude a")
    axes[2].set_ylabel("v (m/s)")
    axes[2].set_xlabel("t (s)")
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    return fig


def save(fig: Figure, path: str | Path, dpi: int = 130) -> Path:
    """Write ``fig`` to ``path`` (PNG) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
