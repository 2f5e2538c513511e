"""Appendix A's figures: sines, distances and kernels (Figs. A.1–A.4).

Each function takes the curves it draws (from :mod:`hrl.analysis.functions`) and returns the
figure; :func:`hrl.analysis.figures.show` hands it to the page.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np


def sine_figure(t: np.ndarray, y: np.ndarray, amplitude: float, period: float, phase: float,
                offset: float):
    """Fig. A.1: one wave of eq. A.4, with its amplitude, period and offset marked.

    Args:
        t: times.
        y: the wave ``A sin(2πt/T + φ) + C`` at ``t``.
        amplitude: A, marked from the offset line to the first crest.
        period: T, marked between the first two crests.
        phase: φ, shown in the legend.
        offset: C, drawn as a dashed line.
    """
    fig, ax = plt.subplots(figsize=(6.0, 3.0))
    label = f"y(t), A = {amplitude:g}, T = {period:g}, φ = {phase / np.pi:g}π, C = {offset:g}"
    ax.plot(t, y, lw=1.8, color="#4477aa", label=label)
    ax.axhline(offset, color="black", ls="--", lw=1, label=f"offset C = {offset:g}")
    # the first crest: 2πt/T + φ = π/2 (mod 2π), at t >= 0
    crest = ((np.pi / 2 - phase) % (2 * np.pi)) * period / (2 * np.pi)
    top = offset + abs(amplitude)
    ax.annotate("", xy=(crest, top), xytext=(crest, offset),
                arrowprops={"arrowstyle": "<->", "color": "#cc3311", "lw": 1.4})
    ax.text(crest + 0.08, offset + abs(amplitude) / 2, "A", color="#cc3311", va="center",
            fontsize=11)
    ax.annotate("", xy=(crest + period, top + 0.35), xytext=(crest, top + 0.35),
                arrowprops={"arrowstyle": "<->", "color": "#228833", "lw": 1.4})
    ax.text(crest + period / 2, top + 0.45, "T", color="#228833", ha="center", va="bottom",
            fontsize=11)
    ax.set_ylim(offset - abs(amplitude) - 0.6, top + 1.4)
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("t")
    ax.set_ylabel("y(t)")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", ncol=2)
    return fig


def sine_sum_figure(t: np.ndarray, waves: dict, total: np.ndarray,
                    printed: np.ndarray | None = None):
    """Fig. A.2: two waves of one period and their sum (eq. A.5).

    Args:
        t: times.
        waves: label → values of each summand at ``t``.
        total: their sum at ``t``.
        printed: the sum as eq. A.6 as printed predicts it (drawn dotted), if given.
    """
    fig, ax = plt.subplots(figsize=(6.0, 3.4))
    for (label, y), colour in zip(waves.items(), ("#4477aa", "#ee6677"), strict=False):
        ax.plot(t, y, lw=1.4, color=colour, label=label)
    ax.plot(t, total, lw=2.2, color="black", label="y₁(t) + y₂(t)")
    if printed is not None:
        ax.plot(t, printed, lw=1.6, ls=":", color="#aa7700",
                label="the sum by eq. A.6 as printed (+ C₁ + C₂)")
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("t")
    ax.set_ylabel("y(t)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2)
    return fig


def metrics_figure(a, b, distances: dict, unit_balls: dict):
    """Fig. A.3: the Manhattan, Euclidean and Chebyshev distances between two grid points.

    Left: two Manhattan paths (red and yellow, each as long as eq. A.7), the straight line
    (green, eq. A.8) and a king's path (blue, as many moves as eq. A.10). Right: the points at
    distance 1 from the origin under each metric.

    Args:
        a: the start point, on integer grid coordinates.
        b: the end point, up and to the right of ``a``.
        distances: metric name ('Manhattan', 'Euclidean', 'Chebyshev') → dist(a, b).
        unit_balls: metric label → (n, 2) points of its unit circle.
    """
    a, b = np.asarray(a, int), np.asarray(b, int)
    dx, dy = b - a
    if dx < dy or dy < 1:
        raise ValueError("b must lie up and to the right of a, with dx >= dy >= 1")
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(6.0, 3.4), width_ratios=(1.35, 1))
    lo, hi = a.min() - 1, b.max() + 1
    for v in range(lo, hi + 1):
        ax.axhline(v, color="#dddddd", lw=0.8, zorder=0)
        ax.axvline(v, color="#dddddd", lw=0.8, zorder=0)
    # a staircase (red: its surplus moves right first, then right and up in turn) and an L
    # (yellow: up, then right) take the same Manhattan length; the king (blue) moves
    # diagonally, straight, then diagonally, so that no two paths share a segment
    moves = [(1, 0)] * (dx - dy) + [(1, 0), (0, 1)] * dy
    stair = a + np.cumsum([(0, 0), *moves], axis=0)
    ell = np.array([a, (a[0], b[1]), b])
    king = np.array([a, a + (1, 1), a + (dx - dy + 1, 1), b]) if dy >= 2 else np.array(
        [a, a + (dx - dy, 0), b])
    ax.plot(*stair.T, color="#cc3311", lw=2.4, label=f"Manhattan: {distances['Manhattan']:g}")
    ax.plot(*ell.T, color="#eecc00", lw=2.4, label=f"Manhattan: {distances['Manhattan']:g}")
    ax.plot(*np.array([a, b]).T, color="#228833", lw=2.4,
            label=f"Euclidean: {distances['Euclidean']:.2f}")
    ax.plot(*king.T, color="#0077bb", lw=2.4, ls=(0, (4, 2)),
            label=f"Chebyshev: {distances['Chebyshev']:g}")
    ax.plot(*a, "ko", ms=7)
    ax.plot(*b, "ko", ms=7)
    ax.annotate("a", a, textcoords="offset points", xytext=(-12, -12))
    ax.annotate("b", b, textcoords="offset points", xytext=(6, 6))
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_aspect("equal")
    ax.set_xticks(range(lo, hi + 1))
    ax.set_yticks(range(lo, hi + 1))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.17), ncol=2, title="dist(a, b)",
              handlelength=1.5, columnspacing=1.0)
    ax.set_title("Between two points")
    colours = {"Manhattan": "#cc3311", "Euclidean": "#228833", "Chebyshev": "#0077bb"}
    for label, pts in unit_balls.items():
        colour = next((c for k, c in colours.items() if label.startswith(k)), None)
        bx.plot(pts[:, 0], pts[:, 1], lw=1.8, color=colour, label=label)
    bx.plot(0, 0, "ko", ms=4)
    bx.set_xlim(-1.25, 1.25)
    bx.set_ylim(-1.25, 1.25)
    bx.set_aspect("equal")
    bx.grid(alpha=0.3)
    bx.set_xlabel("x")
    bx.set_ylabel("y")
    bx.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=1)
    bx.set_title("At distance 1 from (0, 0)")
    fig.tight_layout()
    return fig


def kernels_figure(distance: np.ndarray, kernels: dict, xlabel: str = "dist(x, r)"):
    """Fig. A.4: kernel functions of the distance, one panel per kernel, one line per h.

    Args:
        distance: distances at which the kernels are evaluated.
        kernels: kernel name → {h: weights at ``distance``}.
        xlabel: the horizontal axis's label.
    """
    fig, axes = plt.subplots(1, len(kernels), figsize=(6.0, 3.0), sharey=True,
                             squeeze=False)
    for ax, (name, curves) in zip(axes[0], kernels.items(), strict=True):
        for h, w in curves.items():
            ax.plot(distance, w, lw=1.6, label=f"h = {h:g}")
        ax.set_title(name)
        ax.set_xlabel(xlabel)
        ax.set_xlim(distance[0], distance[-1])
        ax.set_ylim(0, 1.05)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right")
    axes[0, 0].set_ylabel("kernel(x, r, h)")
    fig.tight_layout(w_pad=1.5)
    return fig
