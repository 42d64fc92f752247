"""Figures: the 2D threat map and the 3D view of a scenario, with paths drawn on them.

Kept apart from the algorithms; matplotlib is imported with the headless Agg backend.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402
from uavplan.planner.scenario import Scenario  # noqa: E402

# one style for every picture, the mission view's too: threats are open circles (radars blue,
# artillery red), no-fly zones a grey fill with a dark edge; paths are never blue or red
STYLE = {
    "radar": {"edgecolor": "tab:blue", "facecolor": "none", "label": "radar"},
    "artillery": {"edgecolor": "tab:red", "facecolor": "none", "label": "artillery"},
    "no_fly": {"edgecolor": "#333333", "facecolor": (0.5, 0.5, 0.5, 0.45), "label": "no-fly zone"},
}
TERRAIN_CMAP = "Greens"


def _terrain_grid(scenario: Scenario, n: int = 160):
    (x0, x1), (y0, y1) = scenario.bounds.x, scenario.bounds.y
    xs, ys = np.linspace(x0, x1, n), np.linspace(y0, y1, int(n * (y1 - y0) / (x1 - x0)) or 2)
    gx, gy = np.meshgrid(xs, ys)
    return gx, gy, scenario.terrain_map.height(gx, gy)


def _circles(scenario: Scenario):
    yield "radar", scenario.radars
    yield "artillery", scenario.artillery
    yield "no_fly", scenario.no_fly_zones


def draw_map(ax, scenario: Scenario):
    """2D map: terrain contours, radar and artillery circles, no-fly zones, start and goal.
    Returns the terrain's filled contours, for a colour bar."""
    gx, gy, h = _terrain_grid(scenario)
    terrain = ax.contourf(gx, gy, h, levels=12, cmap=TERRAIN_CMAP, alpha=0.55)
    ax.contour(gx, gy, h, levels=12, colors="darkgreen", linewidths=0.3, alpha=0.6)
    for kind, circles in _circles(scenario):
        style = STYLE[kind]
        for k, c in enumerate(circles):
            ax.add_patch(
                Circle(
                    (c.x, c.y),
                    c.radius,
                    edgecolor=style["edgecolor"],
                    facecolor=style["facecolor"],
                    lw=1.4,
                    label=style["label"] if k == 0 else None,
                )
            )
    ax.plot(scenario.start.x, scenario.start.y, "k^", ms=8, label="start")
    ax.plot(scenario.goal.x, scenario.goal.y, "k*", ms=11, label="goal")
    ax.set_xlim(*scenario.bounds.x)
    ax.set_ylim(*scenario.bounds.y)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({scenario.unit})")
    ax.set_ylabel(f"y ({scenario.unit})")
    return terrain


def terrain_colorbar(fig, ax, terrain, scenario: Scenario) -> None:
    fig.colorbar(terrain, ax=ax, shrink=0.8, pad=0.02, label=f"terrain height ({scenario.unit})")


def draw_terrain_3d(ax, scenario: Scenario) -> None:
    """3D view: the terrain surface and the threat cylinders' footprints at ground level."""
    gx, gy, h = _terrain_grid(scenario, n=80)
    ax.plot_surface(gx, gy, h, cmap="Greens", alpha=0.5, linewidth=0, antialiased=False)
    t = np.linspace(0, 2 * np.pi, 60)
    top = scenario.bounds.z[1]
    for kind, circles in _circles(scenario):
        style = STYLE[kind]
        for c in circles:
            x, y = c.x + c.radius * np.cos(t), c.y + c.radius * np.sin(t)
            for z in (0.0, top):
                ax.plot(x, y, np.full_like(t, z), color=style["edgecolor"], lw=0.8)
            if kind == "no_fly":
                discs = [list(zip(x, y, np.full_like(t, z), strict=True)) for z in (0.0, top)]
                ax.add_collection3d(Poly3DCollection(discs, facecolor=style["facecolor"]))
    ax.scatter(
        [scenario.start.x, scenario.goal.x],
        [scenario.start.y, scenario.goal.y],
        [scenario.start.z, scenario.goal.z],
        color="k",
        s=20,
    )
    ax.set_xlim(*scenario.bounds.x)
    ax.set_ylim(*scenario.bounds.y)
    ax.set_zlim(*scenario.bounds.z)
    ax.set_xlabel(f"x ({scenario.unit})")
    ax.set_ylabel(f"y ({scenario.unit})")
    ax.set_zlabel(f"z ({scenario.unit})")


def plot_plan(doc: dict, png: str) -> None:
    """The plan on the 2D map beside the 3D view."""
    scenario = Scenario.model_validate(doc["scenario"])
    path = np.asarray(doc["path"])
    ctrl = np.asarray(doc["control_points"])
    fig = plt.figure(figsize=(15, 5.8))
    ax = fig.add_subplot(1, 2, 1)
    terrain = draw_map(ax, scenario)
    terrain_colorbar(fig, ax, terrain, scenario)
    ax.plot(path[:, 0], path[:, 1], color="tab:orange", lw=2.2, label="path")
    ax.plot(
        ctrl[:, 0],
        ctrl[:, 1],
        "o--",
        color="tab:orange",
        ms=3,
        lw=0.6,
        alpha=0.7,
        label="control polygon",
    )
    state = "feasible" if doc["feasible"] else f"infeasible, violation {doc['violation']:.3g}"
    ax.set_title(f"{scenario.name}: {doc['algorithm']} cost {doc['cost']:.1f} ({state})")
    ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    draw_terrain_3d(ax3, scenario)
    ax3.plot(path[:, 0], path[:, 1], path[:, 2], color="tab:orange", lw=2.2)
    ax3.set_title("3D view")
    fig.tight_layout()
    save(fig, png)


def save(fig, png: str) -> None:
    from uavplan.planner.errors import UserError

    try:
        fig.savefig(png, dpi=110)
    except OSError as err:
        raise UserError(f"--plot: cannot write {png!r} ({err.strerror})") from None
    finally:
        plt.close(fig)
