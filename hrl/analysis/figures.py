"""The chapters' figures and the page that shows them: each takes the data it draws, returns it.

The book's figure style and what fits its column (:data:`STYLE`, :func:`legibility`), the
chapters' figures (the worlds, learning curves, greedy-choice maps, sub-goals, the humanoid's
paths) and :func:`show`, which hands a figure to the page. No function here reads files or
trains: the chapters load ``data/`` and hand the results over. Appendix A's figures are in
:mod:`hrl.analysis.appendix_figures`.
"""

from __future__ import annotations

import itertools
import textwrap

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Circle, Patch, Rectangle
from matplotlib.text import Text
from matplotlib.transforms import offset_copy

from hrl.analysis.tables import CODE_NAME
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

# ----------------------------------------------------------------------------------------------
# The page. The book's content column (sphinx-book-theme at a 1280-px window, measured by
# tests/test_book_html.py) shows a figure at most COLUMN_PX CSS pixels wide. The chapters draw
# at DPI, so a figure COLUMN_INCHES wide (after the tight crop) is shown at its natural size and
# its text at the size it was set in; a wider one is scaled down, and its text with it.

#: The width (CSS px) of the book's content column, which a figure is shown at most.
COLUMN_PX = 672
#: The resolution the chapters draw their figures at (dots per inch).
DPI = 110
#: The widest figure (inches, after the tight crop) shown at its natural size.
COLUMN_INCHES = COLUMN_PX / DPI
#: The smallest text (pt) a figure may show once it is scaled to the column.
SMALLEST_PT = 9.0
#: What the chapters draw with (``plt.rcParams.update(figures.STYLE)``): no text below
#: SMALLEST_PT, figures that fit the column by default.
STYLE = {
    "figure.dpi": DPI,
    "savefig.bbox": "tight",
    "figure.figsize": (6.0, 3.6),
    "font.size": 10,
    "axes.titlesize": 10,
    "axes.labelsize": 10,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "legend.fontsize": 9,
    "legend.title_fontsize": 9,
    "figure.titlesize": 11,
}


def legibility(fig) -> dict:
    """How ``fig`` reads in the book's column.

    Returns ``natural_px`` (its width in pixels once cropped, at DPI), ``scale`` (the factor the
    column scales it by, at most 1), ``smallest_pt`` (its smallest visible text, as set) and
    ``shown_pt`` (that text once scaled).
    """
    fig.set_dpi(DPI)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    width = fig.get_tightbbox(renderer).width + 2 * plt.rcParams["savefig.pad_inches"]
    sizes = [t.get_fontsize() for t in fig.findobj(Text)
             if t.get_visible() and t.get_text().strip() and t.figure is not None
             and t.get_window_extent(renderer).width > 0]
    smallest = min(sizes) if sizes else float("inf")
    scale = min(1.0, COLUMN_PX / (width * DPI))
    return {"natural_px": width * DPI, "scale": scale, "smallest_pt": smallest,
            "shown_pt": smallest * scale}


def _draw_area(ax, width: float, height: float, start_area, obstacles) -> Rectangle:
    """A field's walls, start area (light green, if ``start_area`` is not None) and obstacles.

    ``start_area`` and each obstacle are boxes (x0, x1, y0, y1); returns the walls' rectangle.
    """
    walls = ax.add_patch(Rectangle((0, 0), width, height, fill=False, lw=2, ec="black"))
    if start_area is not None:
        x0, x1, y0, y1 = start_area
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color=START_COLOUR, zorder=0))
    for bx0, bx1, by0, by1 in obstacles:
        ax.add_patch(Rectangle((bx0, by0), bx1 - bx0, by1 - by0, color=OBSTACLE_COLOUR))
    return walls


def _frame_area(ax, width: float, height: float, margin: float) -> None:
    """Axes over a ``width`` × ``height`` m field and ``margin`` m round it, to scale, in m."""
    ax.set_xlim(-margin, width + margin)
    ax.set_ylim(-margin, height + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_world(ax, config: TwoRoomConfig, start: bool = True) -> None:
    """Draws the 2D field: walls, obstacles, start area (light green) and goal (red)."""
    _draw_area(ax, config.width, config.height, config.start_area if start else None,
               config.obstacles)
    ax.add_patch(Circle(config.goal, config.goal_radius, fill=False, ec=GOAL_COLOUR, lw=2))
    ax.text(*config.goal, "G", ha="center", va="center", color=GOAL_COLOUR, weight="bold")
    _frame_area(ax, config.width, config.height, 2)


def world_figure(config: TwoRoomConfig):
    """Fig. 2.1: the 2D world with its start area and goal."""
    fig, ax = plt.subplots(figsize=(6.0, 3.2))
    draw_world(ax, config)
    ax.set_title("The 2D world (105 × 50 m): start area green, goal red")
    return fig


def learning_curves(curves: dict, ylabel: str, floor: float | None = None,
                    floor_label: str = "floor", refs: dict | None = None, ax=None,
                    logy: bool = False, bands: bool = True, smooth: int = 1,
                    first_marker: int = 0):
    """Mean-per-run curves with their 95% bands (Figs. 2.3–2.5).

    Args:
        curves: label → frame from :func:`hrl.analysis.stats.curve` (columns mean, lo, hi).
        ylabel: the vertical axis's label.
        floor: a horizontal line drawn at this value (e.g. the best ε-greedy policy's steps).
        floor_label: its legend entry.
        refs: label → (run, value) points to mark, e.g. the thesis's reported values; each
            has its own black marker, named in the legend. Marks at the same run stand a few
            points apart sideways, so that two of similar value stay told apart.
        ax: where to draw (a new figure by default).
        logy: a logarithmic vertical axis.
        bands: whether to draw the 95% bands.
        smooth: draw the centred rolling mean over this many runs (1: the curves as they are).
        first_marker: the index in :data:`REF_MARKERS` of the first mark's marker (so that the
            marks of two panels that share a legend differ).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 3.6))
    # more than two filled bands hide one another: beyond two, a band is drawn as its edges
    edges = len(curves) > 2
    for label, c in curves.items():
        if smooth > 1:
            c = c.rolling(smooth, center=True, min_periods=1).mean()
        line, = ax.plot(c.index, c["mean"], label=label, lw=1.6)
        if bands and edges:
            for bound in ("lo", "hi"):
                ax.plot(c.index, c[bound], color=line.get_color(), lw=0.7, ls=":", alpha=0.9)
        elif bands:
            ax.fill_between(c.index, c["lo"], c["hi"], color=line.get_color(), alpha=0.2, lw=0)
    if floor is not None:
        ax.axhline(floor, color="black", ls="--", lw=1, label=floor_label)
    # the marks are named in the legend, not beside them, so that no label can cover a curve,
    # another label or the title
    refs = refs or {}
    at_run = {}
    for x, _ in refs.values():
        at_run[x] = at_run.get(x, 0) + 1
    seen = {}
    markers = itertools.islice(itertools.cycle(REF_MARKERS), first_marker, None)
    for (label, (x, y)), marker in zip(refs.items(), markers, strict=False):
        k = seen[x] = seen.get(x, -1) + 1
        shift = (k - (at_run[x] - 1) / 2) * 9.0  # points sideways, the marks side by side
        where = offset_copy(ax.transData, fig=ax.figure, x=shift, y=0, units="points")
        ax.plot(x, y, marker, color="black", ms=8, mew=2, ls="none", label=label,
                transform=where, zorder=5)
    if logy:
        ax.set_yscale("log")
    else:
        ax.set_ylim(bottom=0)
    if refs:  # every mark inside the axes, above the curves if need be
        low, high = ax.get_ylim()
        top = max(y for _, y in refs.values())
        if top >= high:
            ax.set_ylim(low, top * (1.5 if logy else 1.1))
    ax.set_xlabel("run")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    # below the axes, where it can cover no curve, band or mark
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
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
        _, ax = plt.subplots(figsize=(6.0, 3.1))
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
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.2),
              ncol=5 if len(handles) <= 5 else 4, frameon=False)
    ax.set_title(title)
    return ax.figure


def dd_history(rows, subgoals, ax=None, label_first: int = 2):
    """Fig. 4.1: the smallest and largest log DD′ per run of one experiment.

    The runs at which sub-goals were made are marked; the first ``label_first`` are labelled
    with their coordinates.

    Args:
        rows: one experiment's runs (columns run, log_dd_min, log_dd_max).
        subgoals: its sub-goals (columns run, x, y).
        ax: where to draw (a new figure by default).
        label_first: how many sub-goals get their coordinates written.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 3.4))
    ax.plot(rows.run, rows.log_dd_max, label="largest log DD′", lw=1.6)
    ax.plot(rows.run, rows.log_dd_min, label="smallest log DD′", lw=1.6)
    for k, g in enumerate(subgoals.itertuples()):
        y = float(rows.loc[rows.run == g.run, "log_dd_max"].iloc[0])
        ax.plot(g.run, y, "kv", ms=6, label="a sub-goal made" if k == 0 else None)
        if k < label_first:
            ax.annotate(f"({g.x:.0f}, {g.y:.0f})", (g.run, y), textcoords="offset points",
                        xytext=(-8, 14 + 14 * k), fontsize=9, ha="right",
                        arrowprops={"arrowstyle": "-", "lw": 0.6})
    ax.set_xlabel("run")
    ax.set_ylabel("log DD′ (natural logarithm)")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left")
    return ax.figure


def zeta_history(curves: dict, theta: float, ax=None, label_first: int = 2):
    """Fig. 4.2: ζ per run for some experiments, with the threshold θ_ζ.

    As in the thesis's figure, the runs at which sub-goals were made are marked, the first
    ``label_first`` of each experiment labelled with their coordinates.

    Args:
        curves: label → (rows with columns run and zeta, sub-goals with columns run, x, y).
        theta: θ_ζ, drawn dashed.
        ax: where to draw (a new figure by default).
        label_first: how many sub-goals of each experiment get their coordinates written.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 3.6))
    labels = []  # (experiment's row, run, ζ, text, colour)
    top = theta
    for n, (label, (rows, subgoals)) in enumerate(curves.items()):
        line, = ax.plot(rows.run, rows.zeta, label=label, lw=1.6)
        top = max(top, float(rows.zeta.max()))
        for k, g in enumerate(subgoals.itertuples()):
            y = float(rows.loc[rows.run == g.run, "zeta"].iloc[0])
            ax.plot(g.run, y, "v", color=line.get_color(), ms=6)
            if k < label_first:
                labels.append((n, g.run, y, f"({g.x:.0f}, {g.y:.0f})", line.get_color()))
    # the coordinates stand in a row per experiment above the curves, each at least a label's
    # width from the next, with a line down to its mark
    rows_n = max((n for n, *_ in labels), default=-1) + 1
    ax.set_ylim(0, top * (1.12 + 0.1 * rows_n))
    width = max(0.12 * (ax.get_xlim()[1] - ax.get_xlim()[0]), 1)
    for n in range(rows_n):
        mine = sorted((lab for lab in labels if lab[0] == n), key=lambda lab: lab[1])
        x_prev = -float("inf")
        for _, run, y, text, colour in mine:
            x_text = max(run, x_prev + width)
            x_prev = x_text
            ax.annotate(text, (run, y), xytext=(x_text, top * (1.06 + 0.1 * (rows_n - 1 - n))),
                        textcoords="data", fontsize=9, ha="left", va="bottom", color=colour,
                        arrowprops={"arrowstyle": "-", "lw": 0.6, "color": colour,
                                    "shrinkA": 0, "shrinkB": 3})
    ax.axhline(theta, color="black", ls="--", lw=1, label=f"θ_ζ = {theta:g}")
    ax.set_xlabel("run")
    ax.set_ylabel("ζ")
    ax.grid(alpha=0.3)
    ax.legend()
    return ax.figure


def subgoal_map(config: TwoRoomConfig, panels: dict, centre=None, radius: float | None = None):
    """Figs. 4.5 and 4.6: where the sub-goals lie, one panel per condition.

    Args:
        config: the world, drawn under the points.
        panels: title → sub-goals (columns x, y).
        centre: the centre of a dashed circle to draw (the doorway's), if any.
        radius: its radius (what counts as near).
    """
    fig, axes = plt.subplots(len(panels), 1, figsize=(6.0, 3.1 * len(panels)), squeeze=False)
    for ax, (title, points) in zip(axes[:, 0], panels.items(), strict=True):
        draw_world(ax, config)
        ax.plot(points.x, points.y, "o", ms=4, mfc="none", mec="#4477aa", mew=1.2)
        if centre is not None and radius is not None:
            ax.add_patch(Circle(centre, radius, fill=False, ec="black", ls="--", lw=1))
        ax.set_title(title)
    fig.tight_layout()
    return fig


def draw_field(ax, field) -> None:
    """Draws the humanoid's 5 × 5 m field (Fig. 2.2 from above): walls, obstacles, start, goal.

    ``field``: an :class:`hrl.envs.field3d.geometry.FieldConfig`.
    """
    border = _draw_area(ax, field.size, field.size, field.start_area, field.obstacles)
    goal = field.corner_f2
    # the goal is a corner of the field: only the quarter of its circle inside the field is drawn
    ring = ax.add_patch(Circle(goal, field.goal_radius, fill=False, ec=GOAL_COLOUR, lw=2))
    ring.set_clip_path(border)
    ax.text(goal[0] - 0.45, goal[1] - 0.45, "G", ha="center", va="center", color=GOAL_COLOUR,
            weight="bold")
    _frame_area(ax, field.size, field.size, 0.3)


def field_paths(field, paths: dict, arrow: float = 0.3):
    """The humanoid's paths on its field, one line per run, an arrow at the start and the end.

    Args:
        field: the field's geometry (:class:`hrl.envs.field3d.geometry.FieldConfig`).
        paths: label → poses (n, 3): x, y (m) and heading (rad, 0 facing +y, counter-clockwise)
            after each decision, the start first.
        arrow: the length (m) of the arrows showing the heading.
    """
    fig, ax = plt.subplots(figsize=(5.6, 5.6))
    draw_field(ax, field)
    for label, pose in paths.items():
        line, = ax.plot(pose[:, 0], pose[:, 1], lw=1.0, label=label)
        ends = pose[[0, -1]]
        ax.quiver(ends[:, 0], ends[:, 1], -np.sin(ends[:, 2]) * arrow, np.cos(ends[:, 2]) * arrow,
                  angles="xy", scale_units="xy", scale=1, width=0.006, color=line.get_color())
    ax.legend(loc="lower right")
    fig.tight_layout()
    return fig


def field_subgoal_map(field, panels: dict, arrow: float = 0.35):
    """Fig. 4.9: where the humanoid's sub-goals lie on the field and which way they face.

    Args:
        field: the field's geometry (:class:`hrl.envs.field3d.geometry.FieldConfig`).
        panels: title → sub-goals (columns x, y, heading_deg: 0 facing +y, counter-clockwise).
        arrow: the length (m) of the arrow drawn from each sub-goal along its heading.
    """
    # one panel above the other, each the column's width, so that neighbouring arrows stay apart
    fig, axes = plt.subplots(len(panels), 1, figsize=(COLUMN_INCHES - 0.1, 3.9 * len(panels)),
                             squeeze=False)
    for ax, (title, points) in zip(axes[:, 0], panels.items(), strict=True):
        draw_field(ax, field)
        theta = np.radians(points.heading_deg.to_numpy(float))
        ax.quiver(points.x, points.y, -np.sin(theta) * arrow, np.cos(theta) * arrow,
                  angles="xy", scale_units="xy", scale=1, width=0.004, color="#4477aa")
        ax.plot(points.x, points.y, "o", ms=3, color="#4477aa")
        ax.set_title("\n".join(textwrap.fill(line, 70) for line in title.split("\n")))
    fig.tight_layout()
    return fig


def code_names(fig) -> list[str]:
    """The texts of ``fig`` (titles, axis labels, ticks, legends, annotations) that name code."""
    return [t.get_text() for t in fig.findobj(Text) if CODE_NAME.search(t.get_text())]


def show(name: str, fig) -> None:
    """Hands ``fig`` to the page as the glued figure ``name`` and closes it.

    A figure whose text names code (an experiment's identifier in a legend, say) is refused
    with a ValueError that quotes it: the reader reads figures as prose.
    """
    from myst_nb import glue  # the book's extra; the library draws without it

    named = code_names(fig)
    if named:
        plt.close(fig)
        raise ValueError(f"figure {name} names code in its text: {named}; say it in words")
    glue(name, fig, display=False)
    plt.close(fig)
