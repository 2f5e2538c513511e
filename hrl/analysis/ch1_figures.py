"""Chapter 1's figures: the renders, the robot's joints, the calibration and a stand-up.

Figs. 1.1, 1.3, 1.A, 1.C and 2.2 (the task field, drawn on chapter 1's page) and the
calibration's turn plot. Every function takes what it draws (the renders' arrays or the rows
of a measurement, as :mod:`hrl.analysis.ch1` and ``store.load_seed`` give them) and returns the
figure.
"""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from hrl.analysis.ch1 import VARIANTS
from hrl.envs.field3d import walker


# ------------------------------------------------------------------------- the calibration
def lateral_turn_plot(stage2: pd.DataFrame):
    """Stage 2's mean turn of the left gait against its scale, one line per sideways hip pitch."""
    fig, ax = plt.subplots(figsize=(6.0, 3.4))
    for h, d in stage2.groupby("lateral_hip_pitch_offset"):
        d0 = d[d.turn_overlay == 0].sort_values("lateral_scale")
        ax.plot(d0.lateral_scale, d0.left_turn_mean, "o-", label=f"hip pitch C = {h:.0f}°")
    ax.axhspan(-20, 20, color="0.9", label="|turn| < 20°")
    ax.set_xlabel("sideways overlay scale")
    ax.set_ylabel("mean turn per 'left' option (deg)")
    # below the axes, so that it covers no line
    ax.legend(fontsize=9, ncols=3, loc="upper center", bbox_to_anchor=(0.5, -0.18),
              frameon=False)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------- the gait
def gait_cycle_plot(cycle: pd.DataFrame):
    """One 0.5-s cycle of the left hip, knee and ankle pitch: commanded and achieved angles."""
    fig, axes = plt.subplots(1, 3, figsize=(6.0, 2.9), sharex=True)
    for ax, (joint, what) in zip(axes, (("LLEG2", "hip pitch"), ("LLEG4", "knee"),
                                        ("LLEG5", "ankle pitch")), strict=True):
        for variant, colour in (("literal", "tab:blue"), ("calibrated", "tab:red")):
            d = cycle[(cycle.joint == joint) & (cycle.variant == variant)]
            ax.plot(d.t, d.commanded_deg, "--", color=colour,
                    label=f"{VARIANTS[variant]}, commanded")
            ax.plot(d.t, d.achieved_deg, "-", color=colour,
                    label=f"{VARIANTS[variant]}, achieved")
        ax.set_title(f"{joint} ({what})", fontsize=10)
        ax.set_xlabel("time (s)")
    axes[0].set_ylabel("angle (deg)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncols=2, fontsize=9, frameon=False)
    fig.tight_layout(rect=(0, 0.17, 1, 1))
    return fig


# ------------------------------------------------------------------------- the renders
def football_figure(image: np.ndarray, width_in: float = 5.8):
    """Fig. 1.1: the football field's render with the server's score bar drawn on top.

    Drawn ``width_in`` inches wide, the book's column, so that the score bar's text is shown at
    the size it is set in.
    """
    height, width = image.shape[:2]
    fig = plt.figure(figsize=(width_in, width_in * height / width))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(image)
    ax.axis("off")
    ax.text(0.5, 0.975, "Red 0 : 0 Blue      BeforeKickOff      t = 0.00", transform=ax.transAxes,
            ha="center", va="top", fontsize=10, family="monospace", color="white",
            bbox=dict(fc="black", alpha=0.55, lw=0, pad=4))
    return fig


def field_figure(perspective: np.ndarray, top: np.ndarray, gap_px: int = 24):
    """Fig. 2.2: the task field in perspective (left) and from above (right).

    A picture without text (the caption names the views), drawn at the renders' own resolution,
    one image pixel per figure pixel at the figure's dpi; the book shows it as a render, scaled
    to the column.
    """
    height = max(perspective.shape[0], top.shape[0])
    widths = (perspective.shape[1], top.shape[1])
    dpi = 100
    total = sum(widths) + gap_px
    fig = plt.figure(figsize=(total / dpi, height / dpi), dpi=dpi)
    x0 = 0
    for image, width in zip((perspective, top), widths, strict=True):
        ax = fig.add_axes((x0 / total, 0, width / total, image.shape[0] / height))
        ax.imshow(image, interpolation="none")
        ax.axis("off")
        x0 += width + gap_px
    return fig


#: Fig. 1.3's labels: the joints that share an anchor, and what they turn.
ROBOT_LABELS: tuple[tuple[tuple[str, ...], str], ...] = (
    (("HEAD1",), "neck yaw"), (("HEAD2",), "head pitch"),
    (("ARM1", "ARM2"), "shoulder pitch, roll"), (("ARM3", "ARM4"), "upper-arm yaw, elbow"),
    (("LEG1", "LEG2", "LEG3"), "hip yaw-pitch, pitch, roll"), (("LEG4",), "knee"),
    (("LEG5", "LEG6"), "ankle pitch, roll"),
)


def robot_label_groups(sides: str) -> list[tuple[list[str], str]]:
    """Fig. 1.3's labels for the robot's ``sides`` ('L', 'R' or 'LR'): (joints, what they turn).

    Every one of the 22 joints is in exactly one label when ``sides`` is 'LR'.
    """
    groups = []
    for joints, what in ROBOT_LABELS:
        if joints[0].startswith("HEAD"):
            groups.append((list(joints), what))
            continue
        for side in sides:
            groups.append(([side + j for j in joints], what))
    return groups


def spread(wanted: list[float], gap: float, low: float, high: float) -> list[float]:
    """Positions near ``wanted`` (sorted ascending) at least ``gap`` apart inside [low, high]."""
    out = list(wanted)
    for i in range(1, len(out)):
        out[i] = max(out[i], out[i - 1] + gap)
    if out and out[-1] > high:
        out[-1] = high
        for i in range(len(out) - 2, -1, -1):
            out[i] = min(out[i], out[i + 1] - gap)
    if out and out[0] < low:
        out[0] = low
        for i in range(1, len(out)):
            out[i] = max(out[i], out[i - 1] + gap)
    return out


def short_names(joints: list[str]) -> str:
    """``["RLEG1", "RLEG2", "RLEG3"]`` as ``"RLEG1, 2, 3"``."""
    return ", ".join([joints[0]] + [j[-1] for j in joints[1:]])


def robot_figure(views: Mapping[str, np.ndarray], ppi: float = 230.0):
    """Fig. 1.3: the robot from the front (a) and the right (b), every joint labelled.

    ``views``: field3d-renders' 'robot' arrays (``front``, ``side`` and their ``*_anchors``,
    the pixel of each joint's anchor in Table 1.1's order). Each label names the joints at one
    anchor (RLEG1, 2, 3 for RLEG1, RLEG2 and RLEG3); labels stand in columns beside the render
    with a leader line to the anchor. From the front the robot's right side is on the left of
    the picture and every joint is labelled; from the right side the left side's joints hide
    behind the right's.
    """
    height = views["front"].shape[0]
    columns_in = {"a": (0.95, 0.95), "b": (0.1, 0.95)}  # label columns' widths (in)
    widths = {"a": views["front"].shape[1], "b": views["side"].shape[1]}
    gap_in, top_in = 0.15, 0.3
    fig_w = sum(a + widths[k] / ppi + b for k, (a, b) in columns_in.items()) + gap_in
    fig_h = height / ppi + top_in
    fig = plt.figure(figsize=(fig_w, fig_h))
    # (letter, title, view, robot sides labelled on the picture's left and right)
    x0 = 0.0
    for letter, title, view, left, right in (("a", "front", "front", "R", "L"),
                                             ("b", "right side", "side", "", "R")):
        a, b = columns_in[letter]
        width = widths[letter]
        image_in = (width / ppi, height / ppi)
        ax = fig.add_axes(((x0 + a) / fig_w, 0, image_in[0] / fig_w, image_in[1] / fig_h))
        x0 += a + image_in[0] + b + gap_in
        ax.imshow(views[view], extent=(0, width, height, 0))
        pixels = dict(zip(walker.JOINT_NAMES, map(tuple, views[f"{view}_anchors"]),
                          strict=True))
        columns = {"left": robot_label_groups(left) if left else [],
                   "right": robot_label_groups(right)}
        if letter == "a":  # the head's two labels go one to each side
            columns["left"] = [g for g in columns["left"] if g[0][0] != "HEAD1"]
            columns["right"] = [g for g in columns["right"] if g[0][0] != "HEAD2"]
        gap = 0.23 * ppi
        for where, groups in columns.items():
            anchors = [pixels[joints[0]] for joints, _ in groups]
            order = np.argsort([v for _, v in anchors])
            ys = spread([anchors[i][1] for i in order], gap=gap, low=gap / 2,
                        high=height - gap / 2)
            x_text = -0.08 * ppi if where == "left" else width + 0.08 * ppi
            for i, y in zip(order, ys, strict=True):
                u, v = anchors[i]
                ax.annotate(short_names(groups[i][0]), (u, v), xytext=(x_text, y),
                            textcoords="data", ha="right" if where == "left" else "left",
                            va="center", fontsize=10,
                            arrowprops=dict(arrowstyle="-", color="crimson", lw=0.8,
                                            shrinkA=1, shrinkB=2),
                            annotation_clip=False)
                ax.plot(u, v, "o", ms=4.5, color="crimson", mec="white", mew=0.6)
        ax.set_xlim(0, width)
        ax.set_ylim(height, 0)
        ax.text(0.5, 1.0 + 0.05 / image_in[1], f"({letter}) {title}", transform=ax.transAxes,
                ha="center", va="bottom", fontsize=10)
        ax.axis("off")
    return fig


#: Frames per row of the stand-up grid.
GRID_COLUMNS = 4


def standup_grid(frames: Mapping[str, np.ndarray], seconds: Mapping[str, float],
                 every: float):
    """Fig. 1.C: a stand-up attempt from the back (upper block) and from the front (lower).

    ``frames``: per side, the attempt's frames every ``every`` seconds from its start (as
    field3d-renders' 'standup' unit holds them); ``seconds``: each attempt's length. Frames
    read left to right and row by row, each block headed by where the robot starts; the frame
    at 0 s is left out (the robot lies still for the first second, as at ``every``).
    """
    shown = {side: images[1:] for side, images in frames.items()}
    rows = {side: -(-len(images) // GRID_COLUMNS) for side, images in shown.items()}
    n_rows = sum(rows.values())
    fig = plt.figure(figsize=(6.0, 1.45 * n_rows + 0.4 * len(rows)))
    grid = fig.add_gridspec(n_rows + len(rows), GRID_COLUMNS,
                            height_ratios=sum(([0.22] + [1.0] * rows[s] for s in shown), []),
                            hspace=0.25, wspace=0.04)
    row = 0
    for side, images in shown.items():
        head = fig.add_subplot(grid[row, :])
        head.axis("off")
        head.text(0.0, 0.0, f"From the {side}: the attempt takes {seconds[side]:.2f} s",
                  fontsize=10, fontweight="bold", va="bottom")
        row += 1
        for k, image in enumerate(images):
            ax = fig.add_subplot(grid[row + k // GRID_COLUMNS, k % GRID_COLUMNS])
            ax.imshow(image)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.text(0.03, 0.95, f"{(k + 1) * every:.2f} s", transform=ax.transAxes,
                    fontsize=9, va="top", color="white",
                    bbox=dict(fc="black", alpha=0.5, lw=0, pad=1.5))
        row += rows[side]
    return fig
