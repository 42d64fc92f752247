"""The experiment's figures: Fig. 3 (``convergence.png``: median and interquartile band of the
best cost against FEs over the runs) and Figs 1-2 (``paths_2d.png``, ``paths_3d.png``: each
algorithm's best path on the map), drawn with :mod:`planner.plots`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from uavplan.planner.plots import draw_map, draw_terrain_3d, plt, terrain_colorbar
from uavplan.planner.scenario import Scenario

GRID_POINTS = 200
# never blue or red, the threats' colours (planner.plots.STYLE)
COLORS = {
    "gbso-cr": "black",
    "gbso": "tab:orange",
    "ga": "tab:green",
    "de": "tab:purple",
    "shade": "tab:brown",
}


def best_cost_on_grid(history, grid: np.ndarray) -> np.ndarray:
    """The best-so-far cost of one run at each FE count of ``grid`` (a step function; nan before
    the first evaluation)."""
    h = np.asarray(history, dtype=float)
    i = np.searchsorted(h[:, 0], grid, side="right") - 1
    return np.where(i >= 0, h[np.maximum(i, 0), 1], np.nan)


def convergence_png(results: dict, path: Path) -> None:
    """Left: the whole run; right: the second half, zoomed on the best 5 % of costs."""
    max_fe = results["max_fe"]
    grid = np.linspace(0, max_fe, GRID_POINTS)
    fig, (ax, zoom) = plt.subplots(1, 2, figsize=(13, 5))
    tops, bottoms = [], []
    for a, per in results["algorithms"].items():
        curves = np.array([best_cost_on_grid(h, grid) for h in per["histories"]])
        valid = ~np.all(np.isnan(curves), axis=0)
        q25, q50, q75 = np.nanpercentile(curves[:, valid], [25, 50, 75], axis=0)
        for axis in (ax, zoom):
            axis.plot(grid[valid], q50, color=COLORS.get(a), lw=1.8, label=a.upper())
            axis.fill_between(grid[valid], q25, q75, color=COLORS.get(a), alpha=0.2, lw=0)
        tops.append(max(np.interp(0.1 * max_fe, grid[valid], q75), q75[-1]))
        bottoms.append(q25[-1])
    low, high = min(bottoms), max(tops)
    ax.set_ylim(low - 0.05 * (high - low), high)
    zoom.set_ylim(low - 0.005 * abs(low), low + 0.05 * abs(low))
    ax.set_xlim(0, max_fe)
    zoom.set_xlim(max_fe / 2, max_fe)
    for axis in (ax, zoom):
        axis.set_xlabel("function evaluations")
        axis.grid(alpha=0.3)
    ax.set_ylabel("best f_cost (median, IQR band)")
    ax.set_title(f"{results['scenario']}: convergence over {results['runs']} runs")
    zoom.set_title("second half, best 5 % of costs")
    ax.legend()
    _save(fig, path)


def paths_pngs(scenario: Scenario, paths: dict, out: Path) -> None:
    """``paths``: {algorithm: (sampled positions (samples, 3), run record)}."""
    fig, ax = plt.subplots(figsize=(11, 6.4))
    terrain_colorbar(fig, ax, draw_map(ax, scenario), scenario)
    for a, (pos, record) in paths.items():
        ax.plot(pos[:, 0], pos[:, 1], color=COLORS.get(a), lw=1.8, label=_label(a, record))
    ax.set_title(f"{scenario.name}: best path of each algorithm")
    ax.legend(loc="upper left", fontsize=7, framealpha=0.85)
    _save(fig, out / "paths_2d.png")

    fig = plt.figure(figsize=(10, 7))
    ax = fig.add_subplot(projection="3d")
    draw_terrain_3d(ax, scenario)
    for a, (pos, record) in paths.items():
        ax.plot(
            pos[:, 0], pos[:, 1], pos[:, 2], color=COLORS.get(a), lw=1.8, label=_label(a, record)
        )
    ax.set_title(f"{scenario.name}: best path of each algorithm (3D)")
    ax.legend(loc="upper left", fontsize=7)
    _save(fig, out / "paths_3d.png")


def _label(algorithm: str, record: dict) -> str:
    state = "" if record["violation"] == 0 else f", infeasible {record['violation']:.3g}"
    return f"{algorithm.upper()} seed {record['params']['seed']}: {record['cost']:.1f}{state}"


def _save(fig, path: Path) -> None:
    try:
        fig.tight_layout()
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)
