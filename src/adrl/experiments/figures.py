"""Figures: learning curves with 95% bands (paper figures 4-9, 11, 12) and maps with greedy paths (3, 10)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..headroom import HEADROOM_MAX_TILES, Headroom, headroom
from ..maps import TileMap, resolve_map
from ..worlds.greedy import FAILED, REACHED
from .summary import Z95, band, metric_matrix, moving_window

if TYPE_CHECKING:
    from ..continuous.plane import Plane
    from .config import ExperimentConfig
    from .jobs import JobResult

PANELS = (
    ("path_length", "solution quality: path length"),
    ("sample_complexity", "sample complexity: sum of |A_t(s)| over decisions"),
    ("new_actions", "new actions: sum of |A_t(s) - A_0(s)|"),
    ("greedy_path_length", "learned policy: greedy path length"),
)
INPUTS = (*tuple(metric for metric, _ in PANELS), "greedy_reached")
"""The per-episode metrics plot_curves reads (the greedy panel also needs each rollout's outcome)."""
MAX_POINTS = 400


def greedy_points(lengths: np.ndarray, reached: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The greedy panel's points: at each episode followed by a rollout (1-based), the mean length over the
    runs whose rollout reached the goal, and its 95% half-width (adrl/worlds/greedy.py)."""
    columns = np.flatnonzero((reached >= FAILED).any(axis=0))
    values = np.where(reached[:, columns] == REACHED, lengths[:, columns], np.nan)
    counts = (~np.isnan(values)).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.nansum(np.nan_to_num(values), axis=0) / counts
        spread = np.sqrt(np.nansum((values - mean) ** 2, axis=0) / np.maximum(counts - 1, 1))
    return columns + 1, mean, np.where(counts > 1, Z95 * spread / np.sqrt(np.maximum(counts, 1)), 0.0)


def plot_curves(
    curves: dict[str, dict[str, np.ndarray]], window: int, title: str, path: Path, room: Headroom | None = None,
    shortest: float | None = None,
) -> Path:
    """One row of panels; ``curves[variant][metric]`` is a runs x episodes array (of every metric in INPUTS).
    With the map's ``room`` the path panels show its two shortest paths (adrl.headroom) as dashed lines; with
    ``shortest`` (a continuous map's exact optimum, adrl/continuous/optimum.py) that one."""
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4.8 * len(PANELS), 4.0))
    for ax, (metric, label) in zip(axes, PANELS, strict=False):
        for variant, matrices in curves.items():
            if metric == "greedy_path_length":
                x, mean, half = greedy_points(matrices[metric], matrices["greedy_reached"])
                (line,) = ax.plot(x, mean, label=variant, linewidth=1.2, marker="." if len(x) < 60 else None)
                ax.fill_between(x, mean - half, mean + half, color=line.get_color(), alpha=0.25, linewidth=0)
                ax.set_xlabel("episode (rollout after it; runs reaching the goal)")
                continue
            smooth = moving_window(matrices[metric], window)
            mean, half = band(smooth)
            x = np.arange(smooth.shape[-1]) + min(window, matrices[metric].shape[-1])
            step = max(1, len(x) // MAX_POINTS)
            x, mean, half = x[::step], mean[::step], half[::step]
            (line,) = ax.plot(x, mean, label=variant, linewidth=1.4)
            ax.fill_between(x, mean - half, mean + half, color=line.get_color(), alpha=0.25, linewidth=0)
        if metric != "greedy_path_length":
            ax.set_xlabel(f"episode (end of {window}-episode window)")
        lines: tuple[tuple[float, str, str], ...] = (
            ((room.atomic, "--", "8 atomic moves"), (room.any_segment, ":", "any segment")) if room else ())
        if shortest is not None:
            lines = ((shortest, ":", "exact optimum"),)
        for length, style, name in lines if metric in ("path_length", "greedy_path_length") else ():
            ax.axhline(length, color="black", linestyle=style, linewidth=0.9, label=f"shortest: {name}")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    n_runs = next(iter(next(iter(curves.values())).values())).shape[0]
    fig.suptitle(f"{title} (mean and 95% band over {n_runs} runs)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_map(tile_map: TileMap, paths: Mapping[str, Sequence[Sequence[float]]], path: Path,
             plane: Plane | None = None) -> Path:
    """The tiles, start and goal, and one greedy path per variant; on a continuous ``plane`` in metres, with the
    goal disc and the paths' points as they are (tiles: corners)."""
    fig, ax = plt.subplots(figsize=(6, 6 * tile_map.height / tile_map.width + 0.3))
    grid = tile_map.obstacle_grid().astype(np.uint8)
    x0, y0, x1, y1 = plane.bounds if plane is not None else (0, 0, tile_map.width, tile_map.height)
    ax.imshow(grid, cmap="Greys", origin="lower", extent=(x0, x1, y0, y1), vmin=0, vmax=1.4)
    styles = ["-", "--", ":", "-."]
    for i, (name, states) in enumerate(paths.items()):
        xs, ys = zip(*states, strict=False) if states else ((), ())
        ax.plot(xs, ys, styles[i % len(styles)], marker="o", markersize=2 if plane else 3, linewidth=1.6 if plane
                else 2, label=name)
    start, goal = (plane.start, plane.goal) if plane is not None else (tile_map.start, tile_map.goal)
    ax.plot(*start, "s", color="tab:green", markersize=10, label="start")
    ax.plot(*goal, "*", color="tab:red", markersize=14, label="goal")
    if plane is not None:
        ax.add_patch(plt.Circle(goal, plane.goal_radius, color="tab:red", fill=False, linewidth=1))
    else:
        step = max(1, max(tile_map.width, tile_map.height) // 40)  # at most ~40 labelled ticks an axis
        ax.set_xticks(range(0, tile_map.width + 1, step))
        ax.set_yticks(range(0, tile_map.height + 1, step))
    ax.tick_params(labelsize=6)
    ax.grid(alpha=0.3)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_title(f"{tile_map.name}: greedy paths after learning" if paths else f"{tile_map.name}: "
                 f"{tile_map.width} x {tile_map.height} tiles")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_figures(config: ExperimentConfig, results: list[JobResult], out_dir: Path) -> list[Path]:
    """Per map: the learning curves and the map with the greedy paths of run 0 (a continuous map's with its
    exact optimum, in the curves and on the map)."""
    written = []
    for map_spec in config.maps:
        tile_map = resolve_map(map_spec)
        curves = {
            variant: {m: metric_matrix(results, map_spec, variant, m) for m in INPUTS}
            for variant in config.variants
        }
        paths: dict[str, Sequence[Sequence[float]]] = {
            r.job.variant: r.greedy_path for r in results if r.job.map_spec == map_spec and r.job.run == 0}
        plane, room, shortest = None, None, None
        if config.continuous:
            from ..continuous.optimum import shortest_path

            plane = config.world.plane(tile_map)
            optimum = shortest_path(plane)
            shortest = optimum.length
            paths = {"exact optimum": optimum.points, **paths}
        elif tile_map.width * tile_map.height <= HEADROOM_MAX_TILES:
            room = headroom(tile_map)
        written.append(plot_curves(curves, config.window, f"{tile_map.name}: {config.task}",
                                   out_dir / f"{tile_map.name}_curves.png", room, shortest))
        written.append(plot_map(tile_map, paths, out_dir / f"{tile_map.name}_paths.png", plane))
    return written
