"""A study's figures from its results table: the mean error of each flight per controller per grid
value (box plots, one figure per grid key), and for a two-key grid a heat map per controller of the
mean over seeds.

Drawn on ``matplotlib.figure.Figure`` with the Agg canvas, as ``annpd_cli.report.figures``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from annpd_cli.plugin.registry import controller_color, controller_label
from annpd_cli.study.results import ERROR_METRIC

FIGURES_DIR = "figures"
HEATMAP_FILE = "heatmap_mean_error.png"
OTHER_COLORS = ("tab:green", "tab:red", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
"""The colours of controllers that declare none (the built-in three declare theirs), in turn."""
_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]+")


def box_file(key: str | None) -> str:
    """The box plot's file name for grid ``key`` (None: a study without a grid)."""
    return "error.png" if key is None else f"error_by_{_UNSAFE.sub('_', key)}.png"


def _errors(rows: Sequence[Mapping[str, str]]) -> list[float]:
    values = []
    for row in rows:
        text = row.get(ERROR_METRIC, "")
        if text:
            values.append(float(text))
    return values


def write_study_figures(
    rows: Sequence[Mapping[str, str]], grid_keys: Sequence[str], controllers: Sequence[str], out_dir: Path
) -> list[Path]:
    """Draw the figures of ``rows`` (results.csv rows) into ``out_dir/figures``; returns their paths."""
    folder = out_dir / FIGURES_DIR
    folder.mkdir(parents=True, exist_ok=True)
    keys: list[str | None] = [*grid_keys] if grid_keys else [None]
    paths = [_box_plot(rows, key, controllers, folder) for key in keys]
    if len(grid_keys) == 2:
        paths.append(_heat_map(rows, grid_keys, controllers, folder))
    return paths


def _box_plot(rows: Sequence[Mapping[str, str]], key: str | None, controllers: Sequence[str], folder: Path) -> Path:
    values = list(dict.fromkeys(row[key] for row in rows)) if key is not None else [""]
    figure = Figure(figsize=(max(6.0, 1.2 * len(values) * len(controllers) / 2 + 2), 4.5), layout="constrained")
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    width = 0.8 / max(1, len(controllers))
    for number, controller in enumerate(controllers):
        data, positions = [], []
        for index, value in enumerate(values):
            errors = _errors([r for r in rows if r["controller"] == controller and (key is None or r[key] == value)])
            if errors:
                data.append(errors)
                positions.append(index + (number - (len(controllers) - 1) / 2) * width)
        if not data:
            continue
        color = controller_color(controller) or OTHER_COLORS[number % len(OTHER_COLORS)]
        ax.boxplot(
            data,
            positions=positions,
            widths=width * 0.9,
            patch_artist=True,
            boxprops={"facecolor": color, "alpha": 0.5},
            medianprops={"color": "black"},
            manage_ticks=False,
        )
        ax.plot([], [], color=color, linewidth=6, alpha=0.5, label=controller_label(controller))
    ax.set_xticks(range(len(values)), values if key is not None else [""])
    ax.set_xlabel(key if key is not None else "all flights")
    ax.set_ylabel("mean Euclidean error per flight (m)")
    ax.set_title("tracking error per controller" + (f" by {key}" if key is not None else ""))
    ax.grid(axis="y", alpha=0.3)
    ax.legend()
    path = folder / box_file(key)
    figure.savefig(path, dpi=100)
    return path


def _heat_map(rows: Sequence[Mapping[str, str]], keys: Sequence[str], controllers: Sequence[str], folder: Path) -> Path:
    first, second = keys
    rows_values = list(dict.fromkeys(row[first] for row in rows))
    column_values = list(dict.fromkeys(row[second] for row in rows))
    figure = Figure(figsize=(4.5 * len(controllers), 4.0), layout="constrained")
    FigureCanvasAgg(figure)
    grids = []
    for controller in controllers:
        grid = np.full((len(rows_values), len(column_values)), np.nan)
        for i, a in enumerate(rows_values):
            for j, b in enumerate(column_values):
                errors = _errors(
                    [r for r in rows if r["controller"] == controller and r[first] == a and r[second] == b]
                )
                if errors:
                    grid[i, j] = float(np.mean(errors))
        grids.append(grid)
    finite = np.concatenate([g[np.isfinite(g)] for g in grids]) if grids else np.array([])
    low, high = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    axes = figure.subplots(1, len(controllers), squeeze=False)[0]
    image = None
    for ax, controller, grid in zip(axes, controllers, grids, strict=True):
        image = ax.imshow(grid, cmap="viridis", vmin=low, vmax=high, aspect="auto")
        for (i, j), value in np.ndenumerate(grid):
            if np.isfinite(value):
                ax.text(j, i, f"{value:.2f}", ha="center", va="center", color="white", fontsize=8)
        ax.set_xticks(range(len(column_values)), column_values)
        ax.set_yticks(range(len(rows_values)), rows_values)
        ax.set_xlabel(second)
        ax.set_ylabel(first)
        ax.set_title(controller_label(controller))
    if image is not None:
        figure.colorbar(image, ax=list(axes), label="mean error over seeds (m)")
    path = folder / HEATMAP_FILE
    figure.savefig(path, dpi=100)
    return path
