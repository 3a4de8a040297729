"""Depth and coverage maps (PNG, matplotlib's Agg backend; no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .grid import Grid


def _axes(title: str, label: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 5), dpi=110)
    ax.set_title(title + (f"\n{label}" if label else ""), fontsize=10)
    ax.set_xlabel("easting, m (UTM)")
    ax.set_ylabel("northing, m (UTM)")
    ax.set_aspect("equal")
    ax.ticklabel_format(useOffset=False, style="plain")
    return fig, ax, plt


def _extent(g: Grid):
    sp = g.spec
    return (sp.x0, sp.x0 + sp.ncols * sp.resolution, sp.y1 - sp.nrows * sp.resolution, sp.y1)


def depth_map(g: Grid, track_x, track_y, path, label: str = "", datum: str = "") -> Path:
    """Node depths in colour (deeper darker), contours, and the soundings' track."""
    fig, ax, plt = _axes(f"Depth, m below: {datum or 'the datum'}", f"{label}; {g.method} grid")
    d = np.ma.masked_invalid(g.depth)
    im = ax.imshow(d, extent=_extent(g), origin="upper", cmap="viridis_r", interpolation="nearest")
    fig.colorbar(im, ax=ax, shrink=0.8, label="depth, m (positive down)")
    xs, ys = g.spec.node_centres()
    if np.count_nonzero(~d.mask) >= 4 and float(d.max() - d.min()) >= 0.05:
        levels = np.linspace(float(d.min()), float(d.max()), 8)
        cs = ax.contour(xs, ys, d, levels=levels, colors="k", linewidths=0.5)
        ax.clabel(cs, fmt="%.1f", fontsize=6)
    ax.plot(track_x, track_y, ",", color="r", alpha=0.4, label="soundings")
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def coverage_map(g: Grid, track_x, track_y, path, label: str = "", share: float = np.nan) -> Path:
    """Soundings per node and the track; the insonified share in the title."""
    title = "Soundings per node"
    if np.isfinite(share):
        title += f" (insonified {100 * share:.1f} % of the surveyed area)"
    fig, ax, plt = _axes(title, label)
    c = np.ma.masked_equal(g.count, 0)
    im = ax.imshow(c, extent=_extent(g), origin="upper", cmap="magma_r", interpolation="nearest")
    fig.colorbar(im, ax=ax, shrink=0.8, label="soundings per node")
    ax.plot(track_x, track_y, ",", color="b", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)
