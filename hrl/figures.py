"""What the chapters call to draw; every function takes the data it draws and returns the figure.

No function here reads files or trains: the chapters load ``data/`` and hand the results over.
"""

from __future__ import annotations

import itertools

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Circle, Patch, Rectangle

from hrl.envs.two_room import ACTION_NAMES, TwoRoomConfig

#: One colour per action (up, down, left, right) and grey for 'no preference' (all values tie).
ACTION_COLOURS = ("#4477aa", "#ee6677", "#ccbb44", "#228833")
NO_PREFERENCE = "#dddddd"
#: Colours of the options beyond the primitive moves (to-door first), and of 'not defined'.
OPTION_COLOURS = ("#aa3377", "#66ccee", "#bbbbbb", "#994455")
UNDEFINED_COLOUR = "#000000"
START_COLOUR, GOAL_COLOUR, OBSTACLE_COLOUR = "#b8e6b8", "#d62728", "#444444"
#: The markers of the reference points on learning curves (the thesis's values), in turn.
REF_MARKERS = ("x", "+", "^", "v", "D")


def draw_world(ax, config: TwoRoomConfig, start: bool = True) -> None:
    """Draws the 2D field: walls, obstacles, start area (light green) and goal (red)."""
    ax.add_patch(Rectangle((0, 0), config.width, config.height, fill=False, lw=2, ec="black"))
    if start:
        x0, x1, y0, y1 = config.start_area
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color=START_COLOUR, zorder=0))
    for bx0, bx1, by0, by1 in config.obstacles:
        ax.add_patch(Rectangle((bx0, by0), bx1 - bx0, by1 - by0, color=OBSTACLE_COLOUR))
    ax.add_patch(Circle(config.goal, config.goal_radius, fill=False, ec=GOAL_COLOUR, lw=2))
    ax.text(*config.goal, "G", ha="center", va="center", color=GOAL_COLOUR, weight="bold")
    ax.set_xlim(-2, config.width + 2)
    ax.set_ylim(-2, config.height + 2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def world_figure(config: TwoRoomConfig):
    """Fig. 2.1: the 2D world with its start area and goal."""
    fig, ax = plt.subplots(figsize=(8, 4.2))
    draw_world(ax, config)
    ax.set_title("The 2D world (105 × 50 m): start area green, goal red")
    return fig


def learning_curves(curves: dict, ylabel: str, floor: float | None = None,
                    floor_label: str = "floor", refs: dict | None = None, ax=None,
                    logy: bool = False, bands: bool = True, smooth: int = 1):
    """Mean-per-run curves with their 95% bands (Figs. 2.3–2.5).

    Args:
        curves: label → frame from :func:`hrl.stats.curve` (columns mean, lo, hi).
        ylabel: the vertical axis's label.
        floor: a horizontal line drawn at this value (e.g. the best ε-greedy policy's steps).
        floor_label: its legend entry.
        refs: label → (run, value) points to mark, e.g. the thesis's reported values; each
            has its own black marker, named in the legend.
        ax: where to draw (a new figure by default).
        logy: a logarithmic vertical axis.
        bands: whether to draw the 95% bands.
        smooth: draw the centred rolling mean over this many runs (1: the curves as they are).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 4.5))
    for label, c in curves.items():
        if smooth > 1:
            c = c.rolling(smooth, center=True, min_periods=1).mean()
        line, = ax.plot(c.index, c["mean"], label=label, lw=1.6)
        if bands:
            ax.fill_between(c.index, c["lo"], c["hi"], color=line.get_color(), alpha=0.2, lw=0)
    if floor is not None:
        ax.axhline(floor, color="black", ls="--", lw=1, label=floor_label)
    # the marks are named in the legend, not beside them, so that no label can cover a curve,
    # another label or the title
    for (label, (x, y)), marker in zip((refs or {}).items(), itertools.cycle(REF_MARKERS)):
        ax.plot(x, y, marker, color="black", ms=8, mew=2, ls="none", label=label)
    if logy:
        ax.set_yscale("log")
    else:
        ax.set_ylim(bottom=0)
    ax.set_xlabel("run")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax.figure


def policy_map(policy: np.ndarray, xs: np.ndarray, ys: np.ndarray, config: TwoRoomConfig,
               trajectory: np.ndarray | None = None, title: str = "", ax=None,
               names: tuple[str, ...] = ACTION_NAMES):
    """A greedy-choice map (Figs. 2.6, 2.8 and 3.1-3.6), optionally with a trajectory overlaid.

    Args:
        policy: (len(ys), len(xs)) greedy choice per cell: an index into ``names``, -1 where
            all values tie ('no preference'), -2 where nothing is defined (outside an option's
            initiation set, black as in the thesis's Fig. 3.1).
        xs: cell centres along x.
        ys: cell centres along y.
        config: the world, drawn on top.
        trajectory: (n, 2) states to overlay as a black line, its start an open square.
        title: the axes' title.
        ax: where to draw (a new figure by default).
        names: the choices' names: the four moves, then any options (coloured by
            ``OPTION_COLOURS``).
    """
    colours = (*ACTION_COLOURS, *OPTION_COLOURS)[:len(names)]
    if len(colours) < len(names):
        raise ValueError(f"{len(names)} choices but only {len(colours)} colours; extend "
                         "OPTION_COLOURS")
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 4.2))
    cmap = ListedColormap((UNDEFINED_COLOUR, NO_PREFERENCE, *colours))
    dx, dy = xs[1] - xs[0], ys[1] - ys[0]
    extent = (xs[0] - dx / 2, xs[-1] + dx / 2, ys[0] - dy / 2, ys[-1] + dy / 2)
    ax.imshow(policy + 2, origin="lower", extent=extent, cmap=cmap, vmin=0,
              vmax=len(colours) + 1, interpolation="nearest")
    draw_world(ax, config, start=False)
    if trajectory is not None:
        ax.plot(trajectory[:, 0], trajectory[:, 1], color="black", lw=1)
        ax.plot(*trajectory[0], marker="s", mfc="none", mec="black", ms=9, mew=1.5)
    handles = [Patch(color=c, label=n) for c, n in zip(colours, names, strict=True)]
    handles.append(Patch(color=NO_PREFERENCE, label="no preference"))
    if (policy == -2).any():
        handles.append(Patch(color=UNDEFINED_COLOUR, label="not defined"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=8)
    ax.set_title(title)
    return ax.figure
