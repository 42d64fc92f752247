"""The scenario document (docs/design.md section 2): one pydantic model validates the JSON file,
the CLI and the HTTP service alike.

Every length is in ``unit`` (``"m"`` or ``"km"``) and every curvature in 1/unit.  Validation is
strict: unknown keys, NaN and infinity are refused, and every error names its field.
"""

from __future__ import annotations

import math
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)
from uavplan.planner.documents import read_json
from uavplan.planner.errors import UserError

MAX_CONTROL_POINTS = 200
MAX_SAMPLES = 5000
MAX_THREATS = 200
MAX_TERRAIN_CELLS = 4_000_000

MAX_MAGNITUDE = 1e9  # no length, height or weight in any unit needs more; keeps sums finite

Finite = Annotated[float, Field(allow_inf_nan=False, ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False, le=MAX_MAGNITUDE)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False, le=MAX_MAGNITUDE)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


def _interval(v: tuple[float, float]) -> tuple[float, float]:
    if not v[0] < v[1]:
        raise ValueError(f"lower bound {v[0]} must be below upper bound {v[1]}")
    return v


class Bounds(_Model):
    x: tuple[Finite, Finite]
    y: tuple[Finite, Finite]
    z: tuple[Finite, Finite]

    _check = field_validator("x", "y", "z")(_interval)


class Point(_Model):
    x: Finite
    y: Finite
    z: Finite


class Peak(_Model):
    x: Finite
    y: Finite
    height: Finite
    sx: Positive
    sy: Positive


class PeaksTerrain(_Model):
    """Sum of Gaussian hills, rasterised to square cells of side ``cell`` over the bounds."""

    type: Literal["peaks"]
    cell: Positive
    peaks: list[Peak] = Field(default_factory=list, max_length=1000)


class GridTerrain(_Model):
    """The map matrix given directly: ``heights[j][i]`` covers the cell whose lower-left corner is
    ``(origin[0] + i*cell, origin[1] + j*cell)``.  Points beyond the grid take the nearest edge
    cell."""

    type: Literal["grid"]
    origin: tuple[Finite, Finite]
    cell: Positive
    heights: list[list[Finite]] = Field(min_length=1)

    @field_validator("heights")
    @classmethod
    def _rectangular(cls, rows: list[list[float]]) -> list[list[float]]:
        width = len(rows[0])
        if width == 0:
            raise ValueError("grid rows must not be empty")
        for j, row in enumerate(rows):
            if len(row) != width:
                raise ValueError(f"ragged grid: row {j} has {len(row)} cells, row 0 has {width}")
        if width * len(rows) > MAX_TERRAIN_CELLS:
            raise ValueError(f"grid has more than {MAX_TERRAIN_CELLS} cells")
        return rows


class Circle(_Model):
    x: Finite
    y: Finite
    radius: Positive


class Threat(Circle):
    weight: NonNegative = 1.0


class UAV(_Model):
    max_curvature: Positive
    max_climb_deg: Annotated[float, Field(gt=0, lt=90, allow_inf_nan=False)]
    min_clearance: NonNegative


class PathSpec(_Model):
    control_points: Annotated[int, Field(ge=1, le=MAX_CONTROL_POINTS)] = 13
    samples: Annotated[int, Field(ge=4, le=MAX_SAMPLES)] = 100
    threat_distance: Literal["segment", "sample"] = "segment"
    spacing: Literal["arc", "parameter"] = "arc"  # where the samples sit: planner.path


class Scenario(_Model):
    name: Annotated[str, Field(min_length=1, max_length=200)]
    unit: Literal["m", "km"]
    bounds: Bounds
    start: Point
    goal: Point
    terrain: Annotated[PeaksTerrain | GridTerrain, Field(discriminator="type")]
    radars: list[Threat] = Field(default_factory=list, max_length=MAX_THREATS)
    artillery: list[Threat] = Field(default_factory=list, max_length=MAX_THREATS)
    no_fly_zones: list[Circle] = Field(default_factory=list, max_length=MAX_THREATS)
    uav: UAV
    path: PathSpec = PathSpec()

    @property
    def metres_per_unit(self) -> float:
        return 1000.0 if self.unit == "km" else 1.0

    @cached_property
    def terrain_map(self):
        from uavplan.planner.terrain import TerrainMap

        return TerrainMap.from_scenario(self)

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        if isinstance(self.terrain, PeaksTerrain):
            b = self.bounds
            cells = ((b.x[1] - b.x[0]) / self.terrain.cell) * (
                (b.y[1] - b.y[0]) / self.terrain.cell
            )
            if cells > MAX_TERRAIN_CELLS:
                raise ValueError(
                    f"terrain.cell: {self.terrain.cell} gives {cells:.0f} cells over the bounds, "
                    f"more than {MAX_TERRAIN_CELLS}"
                )
        else:
            self._check_grid_overlaps_bounds()
        for end in ("start", "goal"):
            self._check_endpoint(end, getattr(self, end))
        self._check_distinct_ends()
        return self

    def _check_grid_overlaps_bounds(self) -> None:
        """A grid wholly outside the bounds would give every point of the map its nearest edge
        cell: terrain nobody gave."""
        t, b = self.terrain, self.bounds
        x1 = t.origin[0] + len(t.heights[0]) * t.cell
        y1 = t.origin[1] + len(t.heights) * t.cell
        if x1 <= b.x[0] or t.origin[0] >= b.x[1] or y1 <= b.y[0] or t.origin[1] >= b.y[1]:
            raise ValueError(
                f"terrain.origin: the grid covers x [{t.origin[0]:g}, {x1:g}], y "
                f"[{t.origin[1]:g}, {y1:g}], nothing of the bounds x {list(b.x)}, y {list(b.y)}"
            )

    def _check_distinct_ends(self) -> None:
        """A mission needs two ends at least one terrain cell apart horizontally: closer, the
        map matrix cannot tell them apart, and the planner would fly a loop to nowhere."""
        s, g = self.start, self.goal
        if (s.x, s.y, s.z) == (g.x, g.y, g.z):
            raise ValueError(
                f"goal: ({g.x}, {g.y}, {g.z}) is the start; start and goal must differ"
            )
        gap = math.hypot(g.x - s.x, g.y - s.y)
        if gap < self.terrain.cell:
            raise ValueError(
                f"goal: ({g.x}, {g.y}) is {gap:.6g} {self.unit} from start, closer than one "
                f"terrain cell (terrain.cell {self.terrain.cell:.6g})"
            )

    def _check_endpoint(self, name: str, p: Point) -> None:
        b = self.bounds
        for axis in "xyz":
            lo, hi = getattr(b, axis)
            value = getattr(p, axis)
            if not lo <= value <= hi:
                raise ValueError(f"{name}.{axis}: {value} is outside bounds.{axis} [{lo}, {hi}]")
        floor = float(self.terrain_map.height(p.x, p.y)) + self.uav.min_clearance
        if p.z < floor:
            raise ValueError(
                f"{name}.z: {p.z} is below terrain + uav.min_clearance ({floor:.6g}) at "
                f"({p.x}, {p.y})"
            )
        for k, zone in enumerate(self.no_fly_zones):
            if math.hypot(p.x - zone.x, p.y - zone.y) < zone.radius:
                raise ValueError(f"{name}: ({p.x}, {p.y}) lies inside no_fly_zones[{k}]")


MAX_ERRORS_SHOWN = 5


def format_validation_error(err: ValidationError) -> str:
    """One clause per problem, each naming its field, e.g. ``radars.0.radius: ...``; after
    ``MAX_ERRORS_SHOWN`` of them, how many more (a grid of strings gave one per cell: a line of
    328 KB)."""
    parts = []
    errors = err.errors()
    for e in errors[:MAX_ERRORS_SHOWN]:
        loc = list(e["loc"])
        if loc[:1] == ["terrain"] and len(loc) > 1 and loc[1] in ("peaks", "grid"):
            del loc[1]  # the discriminator tag, not a field
        where = ".".join(str(p) for p in loc)
        msg = e["msg"].removeprefix("Value error, ")
        parts.append(f"{where}: {msg}" if where else msg)
    if len(errors) > MAX_ERRORS_SHOWN:
        parts.append(f"and {len(errors) - MAX_ERRORS_SHOWN} more errors")
    return "; ".join(parts)


def parse_scenario(data: dict | str | bytes) -> Scenario:
    """Validate a scenario given as a dict or JSON text; raise UserError naming the field."""
    try:
        if isinstance(data, dict):
            return Scenario.model_validate(data)
        return Scenario.model_validate_json(data, strict=True)  # no strings for numbers
    except ValidationError as err:
        raise UserError(f"invalid scenario: {format_validation_error(err)}") from None


def shipped_scenarios() -> dict[str, Path]:
    """Names and paths of the scenarios packaged with uavplan."""
    folder = resources.files("uavplan.scenarios")
    return {
        p.name.removesuffix(".json"): Path(str(p))
        for p in folder.iterdir()
        if p.name.endswith(".json")
    }


def load_scenario(ref: str | Path | None = None) -> Scenario:
    """Load a scenario from a path, or by shipped name; ``None`` gives ``paper-table3``."""
    ref = "paper-table3" if ref is None else str(ref)
    shipped = shipped_scenarios()
    path = shipped[ref] if ref in shipped else Path(ref)
    if not path.exists():
        known = ", ".join(sorted(shipped))
        raise UserError(f"scenario: cannot read {ref!r} (no such file); shipped: {known}")
    text = read_json(path, "scenario")
    return parse_scenario(text)
