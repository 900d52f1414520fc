"""Shared plotting style. Every results object's ``.plot()`` returns a matplotlib Figure.

matplotlib is imported lazily (``import tubdrum`` never draws and stays fast). Speeds on axes are
in rpm, frequencies in Hz, displacements in mm, forces in N; titles say the machine and the case.
"""

from __future__ import annotations

COLORS = ["#1f4e79", "#c0392b", "#27ae60", "#8e44ad", "#d68910", "#148f77", "#7f8c8d", "#2e86c1"]
COORD_COLORS = dict(zip(("x", "y", "z", "alpha", "beta", "gamma"), COLORS))


def pyplot():
    """matplotlib.pyplot with a non-interactive backend when no display is set."""
    import os

    import matplotlib

    if not os.environ.get("DISPLAY") and matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def new_figure(nrows=1, ncols=1, *, width=7.5, height=4.2, sharex=False, **kw):
    """A Figure and axes in the house style (constrained layout, light grid)."""
    plt = pyplot()
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height), sharex=sharex, layout="constrained", **kw)
    for ax in (axes.flat if hasattr(axes, "flat") else [axes]):
        style_axes(ax)
    return fig, axes


def style_axes(ax):
    """Grid, spines and tick style shared by every plot."""
    ax.grid(True, which="major", color="#d0d3d4", linewidth=0.6)
    ax.grid(True, which="minor", color="#eaecee", linewidth=0.4)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    ax.tick_params(labelsize=9)


def title(fig_or_ax, machine_name: str, case: str):
    """Sets a two-part title: the case, then the machine in smaller type."""
    target = fig_or_ax
    text = f"{case}\n{machine_name}"
    if hasattr(target, "suptitle"):
        target.suptitle(text, fontsize=11)
    else:
        target.set_title(text, fontsize=10)


def save(fig, path, svg: bool = False, dpi: int = 130):
    """Saves a figure as PNG (and SVG beside it when asked); returns the PNG path."""
    from pathlib import Path

    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p.with_suffix(".png"), dpi=dpi)
    if svg:
        fig.savefig(p.with_suffix(".svg"))
    return p.with_suffix(".png")
