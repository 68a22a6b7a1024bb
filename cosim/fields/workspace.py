"""The workspace: a rectangle, its grid, obstacle shapes or maps, start, target.

YAML (all lengths in workspace units; a map file path is relative to the YAML file)::

    extent: [0, 50, 0, 50]        # xmin, xmax, ymin, ymax
    resolution: 0.25              # cell size
    start: [10, 10]
    target: [40, 40]
    target_direction: [1, 0]      # optional h (eq 3)
    obstacles:
      - {type: rectangle, min: [5, 5], max: [8, 20]}
      - {type: circle, center: [25, 25], radius: 3}
      - {type: polygon, points: [[30, 5], [35, 5], [32, 9]]}
      - {type: segment, start: [5, 25], end: [45, 25], width: 0.5}
    map: {file: maze.png, extent: [0, 50, 0, 50], kind: occupancy}   # or kind: gamma

Map images use the image convention (row 0 is the top edge, ``origin: upper``)
unless ``origin: lower``.  PNG occupancy is darkness (black = obstacle), PNG gamma
is brightness (bright = good support for motion, paper 7.4); arrays (.npy, .csv)
are taken as they are (occupancy 1 = obstacle).
"""

from __future__ import annotations

import pathlib
from typing import Annotated, Literal, Union

import numpy as np
from matplotlib.path import Path as MplPath
from pydantic import BaseModel, ConfigDict, Field as PydField, field_validator, model_validator

from .errors import FieldError

Point = tuple[float, float]
NARROW = 3  # passages narrower than this many cells can stall the guidance spline's gradient paths (measured)
NARROW_REGION = 9  # ... counted in regions of at least this many cells (not a notch of a cell or two)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Rectangle(_Strict):
    type: Literal["rectangle"]
    min: Point
    max: Point

    @model_validator(mode="after")
    def _ordered(self):
        if not (self.max[0] > self.min[0] and self.max[1] > self.min[1]):
            raise ValueError(f"rectangle max {self.max} must exceed min {self.min} in x and y")
        return self

    def bounds(self) -> tuple[float, float, float, float]:
        return self.min[0], self.max[0], self.min[1], self.max[1]

    def contains(self, p: np.ndarray) -> np.ndarray:
        return (p[:, 0] >= self.min[0]) & (p[:, 0] <= self.max[0]) & (p[:, 1] >= self.min[1]) & (p[:, 1] <= self.max[1])


class Circle(_Strict):
    type: Literal["circle"]
    center: Point
    radius: float = PydField(gt=0)

    def bounds(self) -> tuple[float, float, float, float]:
        (x, y), r = self.center, self.radius
        return x - r, x + r, y - r, y + r

    def contains(self, p: np.ndarray) -> np.ndarray:
        return np.hypot(p[:, 0] - self.center[0], p[:, 1] - self.center[1]) <= self.radius


class Polygon(_Strict):
    type: Literal["polygon"]
    points: list[Point] = PydField(min_length=3)

    def bounds(self) -> tuple[float, float, float, float]:
        q = np.asarray(self.points)
        return q[:, 0].min(), q[:, 0].max(), q[:, 1].min(), q[:, 1].max()

    def contains(self, p: np.ndarray) -> np.ndarray:
        return MplPath(np.asarray(self.points)).contains_points(p)


class Segment(_Strict):
    """A line obstacle (paper figure 5) of a given width."""

    type: Literal["segment"]
    start: Point
    end: Point
    width: float = PydField(gt=0)

    def bounds(self) -> tuple[float, float, float, float]:
        w = 0.5 * self.width
        return (min(self.start[0], self.end[0]) - w, max(self.start[0], self.end[0]) + w,
                min(self.start[1], self.end[1]) - w, max(self.start[1], self.end[1]) + w)

    def contains(self, p: np.ndarray) -> np.ndarray:
        a, b = np.asarray(self.start), np.asarray(self.end)
        d = b - a
        t = np.clip(((p - a) @ d) / max(float(d @ d), 1e-300), 0.0, 1.0)
        return np.linalg.norm(p - (a + t[:, None] * d), axis=1) <= 0.5 * self.width


Shape = Annotated[Union[Rectangle, Circle, Polygon, Segment], PydField(discriminator="type")]


class MapSpec(_Strict):
    file: str
    extent: tuple[float, float, float, float]
    kind: Literal["occupancy", "gamma"] = "occupancy"
    origin: Literal["upper", "lower"] = "upper"
    threshold: float = 0.5


class WorkspaceSpec(_Strict):
    extent: tuple[float, float, float, float]
    resolution: float = PydField(gt=0)
    start: Point | None = None
    target: Point
    target_direction: Point | None = None
    obstacles: list[Shape] = []
    map: MapSpec | None = None

    @field_validator("extent")
    @classmethod
    def _extent(cls, v):
        if not (v[1] > v[0] and v[3] > v[2]):
            raise ValueError(f"extent {list(v)} must be [xmin, xmax, ymin, ymax] with xmax > xmin and ymax > ymin")
        return v


def _read_map(path: pathlib.Path, kind: str) -> np.ndarray:
    if not path.exists():
        raise FieldError(f"map file {path} does not exist")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        data = np.load(path, allow_pickle=False).astype(float)
    elif suffix == ".csv":
        data = np.loadtxt(path, delimiter=",", ndmin=2)
    elif suffix == ".png":
        from PIL import Image

        gray = np.asarray(Image.open(path).convert("L"), dtype=float) / 255.0
        data = 1.0 - gray if kind == "occupancy" else gray
    else:
        raise FieldError(f"map file {path}: expected .png, .csv or .npy, got {suffix!r}")
    if data.ndim != 2 or min(data.shape) < 2:
        raise FieldError(f"map file {path}: expected a 2-D image of at least 2x2, got shape {data.shape}")
    bad = ~np.isfinite(data) | (data < 0)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise FieldError(f"map file {path}: {bad.sum()} NaN or negative values, first at row {r}, column {c}: {data[r, c]}")
    return data


def _check_grid(nx: int, ny: int, source: str) -> None:
    """A grid too large for the machine is a FieldError with the estimate (cosim.limits)."""
    from cosim.limits import LimitError, check_grid

    try:
        check_grid(nx, ny, source)
    except LimitError as exc:
        raise FieldError(str(exc), ("workspace", "resolution")) from None


class Workspace:
    """A rasterized workspace: cell-centred grid, obstacle mask, optional gamma map, start/target."""

    def __init__(self, spec: WorkspaceSpec, base: pathlib.Path | None = None, source: str = "workspace"):
        self.spec = spec
        self.source = source
        x0, x1, y0, y1 = spec.extent
        self.extent = spec.extent
        self.nx = max(2, int(round((x1 - x0) / spec.resolution)))
        self.ny = max(2, int(round((y1 - y0) / spec.resolution)))
        _check_grid(self.nx, self.ny, source)
        self.hx, self.hy = (x1 - x0) / self.nx, (y1 - y0) / self.ny
        self.x = x0 + (np.arange(self.nx) + 0.5) * self.hx
        self.y = y0 + (np.arange(self.ny) + 0.5) * self.hy
        self.obstacles = list(spec.obstacles)
        self.map_data: np.ndarray | None = None
        if spec.map is not None:
            self.map_data = _read_map((base or pathlib.Path.cwd()) / spec.map.file, spec.map.kind)
            self._check_map_extent()
        self.blocked = np.zeros((self.ny, self.nx), bool)
        for shape in self.obstacles:
            self._rasterize(shape, self.blocked)
        self.gamma: np.ndarray | None = None
        if self.map_data is not None:
            sampled = self._sample_map(self.centers()).reshape(self.ny, self.nx)
            if spec.map.kind == "occupancy":
                self.blocked |= sampled >= spec.map.threshold
            else:
                self.gamma = np.where(self.blocked, 0.0, sampled)
                self.blocked |= sampled <= 0.0  # gamma = 0 is forbidden (eq 6)
        self.start = None if spec.start is None else np.asarray(spec.start, float)
        self.target = np.asarray(spec.target, float)
        self._check_points()

    # geometry -------------------------------------------------------------
    def centers(self) -> np.ndarray:
        xx, yy = np.meshgrid(self.x, self.y)
        return np.column_stack([xx.ravel(), yy.ravel()])

    def cell_of(self, point: np.ndarray) -> tuple[int, int]:
        """(row, column) of the cell containing ``point``."""
        j = int(np.clip(np.floor((point[0] - self.extent[0]) / self.hx), 0, self.nx - 1))
        i = int(np.clip(np.floor((point[1] - self.extent[2]) / self.hy), 0, self.ny - 1))
        return i, j

    def in_domain(self, points: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(points)
        x0, x1, y0, y1 = self.extent
        return (p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)

    def _rasterize(self, shape: Shape, mask: np.ndarray) -> None:
        """Set the cells of ``mask`` whose centre lies in ``shape`` (tested only inside its bounding box)."""
        x0, x1, y0, y1 = shape.bounds()
        j0 = max(int(np.searchsorted(self.x, x0)), 0)
        j1 = int(np.searchsorted(self.x, x1, side="right"))
        i0 = max(int(np.searchsorted(self.y, y0)), 0)
        i1 = int(np.searchsorted(self.y, y1, side="right"))
        if j1 <= j0 or i1 <= i0:
            return
        p = np.empty(((i1 - i0) * (j1 - j0), 2))
        p[:, 0] = np.tile(self.x[j0:j1], i1 - i0)
        p[:, 1] = np.repeat(self.y[i0:i1], j1 - j0)
        mask[i0:i1, j0:j1] |= shape.contains(p).reshape(i1 - i0, j1 - j0)

    def _sample_map(self, p: np.ndarray) -> np.ndarray:
        x0, x1, y0, y1 = self.spec.map.extent
        rows, cols = self.map_data.shape
        c = np.clip(((p[:, 0] - x0) / (x1 - x0) * cols).astype(int), 0, cols - 1)
        r = np.clip(((p[:, 1] - y0) / (y1 - y0) * rows).astype(int), 0, rows - 1)
        if self.spec.map.origin == "upper":
            r = rows - 1 - r
        return self.map_data[r, c]

    def inside_obstacle(self, points: np.ndarray) -> np.ndarray:
        """True where a point is inside an obstacle shape, an occupied/forbidden map cell, or outside the extent."""
        p = np.atleast_2d(np.asarray(points, float))
        hit = ~self.in_domain(p)
        for shape in self.obstacles:
            hit |= shape.contains(p)
        if self.map_data is not None:
            v = self._sample_map(p)
            hit |= (v >= self.spec.map.threshold) if self.spec.map.kind == "occupancy" else (v <= 0.0)
        return hit

    # validation -------------------------------------------------------------
    def _check_map_extent(self) -> None:
        mx0, mx1, my0, my1 = self.spec.map.extent
        x0, x1, y0, y1 = self.extent
        name = f"{self.source}: map {self.spec.map.file}"
        if not (mx1 > mx0 and my1 > my0):
            raise FieldError.at(self.source, ("workspace", "map", "extent"),
                                f"{list(self.spec.map.extent)} must have xmax > xmin and ymax > ymin")
        if mx0 > x0 or mx1 < x1 or my0 > y0 or my1 < y1:
            raise FieldError.at(self.source, ("workspace", "map", "extent"), f"map extent {list(self.spec.map.extent)} "
                                f"does not cover the workspace extent {list(self.extent)}")
        rows, cols = self.map_data.shape
        dx, dy = (mx1 - mx0) / cols, (my1 - my0) / rows
        if abs(dx / dy - 1.0) > 0.01:
            raise FieldError.at(self.source, ("workspace", "map", "extent"), f"{list(self.spec.map.extent)} with the "
                                f"{cols}x{rows} image {self.spec.map.file} gives non-square "
                             f"pixels ({dx:g} x {dy:g}); the extent does not match the image")

    def _check_points(self) -> None:
        if self.blocked.all():
            raise FieldError.at(self.source, ("workspace",),
                                f"no free space: every cell of the {self.nx}x{self.ny} grid is an obstacle")
        for name, p in (("target", self.target), ("start", self.start)):
            if p is None:
                continue
            if not self.in_domain(p)[0]:
                raise FieldError.at(self.source, ("workspace", name),
                                    f"{name} {p.tolist()} is outside the domain extent {list(self.extent)}")
            if self.inside_obstacle(p)[0] or self.blocked[self.cell_of(p)]:
                raise FieldError.at(self.source, ("workspace", name), f"{name} {p.tolist()} is inside an obstacle"
                                    + self._which_obstacle(p))
        labels = self.components()
        if (labels == labels[self.cell_of(self.target)]).sum() == 1:
            raise FieldError.at(self.source, ("workspace", "target"), f"target {self.target.tolist()} is enclosed: "
                                "its grid cell has no free 4-neighbour, so no field can lead to it")
        if self.start is not None:
            ls, lt = labels[self.cell_of(self.start)], labels[self.cell_of(self.target)]
            if ls != lt:
                raise FieldError.at(self.source, ("workspace", "start"), f"start {self.start.tolist()} and target {self.target.tolist()} "
                                 "are in disconnected free regions")

    def _which_obstacle(self, p: np.ndarray) -> str:
        """`` (workspace.obstacles[i])`` naming the first obstacle shape containing ``p``, or the map."""
        for i, shape in enumerate(self.obstacles):
            if shape.contains(np.atleast_2d(p))[0]:
                return f" (workspace.obstacles[{i}])"
        return " (workspace.map)" if self.map_data is not None else ""

    def components(self) -> np.ndarray:
        """Labels of the 4-connected free regions (0 on obstacles)."""
        from scipy import ndimage

        labels, _ = ndimage.label(~self.blocked)
        return labels

    def reachable(self) -> np.ndarray:
        """Free cells connected to the target."""
        labels = self.components()
        return labels == labels[self.cell_of(self.target)]

    def narrow_cells(self) -> np.ndarray:
        """Free cells connected to the target only through passages narrower than ``NARROW`` cells
        (in regions of at least ``NARROW_REGION`` cells): where the guidance spline, a convex
        combination of 4 x 4 cells with the walls filled below, can stall its gradient paths.

        The free space is eroded by one cell (4-neighbours; the domain edge is a wall); the
        eroded part nearest the target, grown back by one cell, is what wide passages reach."""
        from scipy import ndimage

        free = self.reachable()  # free cells of the target's region
        cross = ndimage.generate_binary_structure(2, 1)
        core = ndimage.binary_erosion(free, structure=cross, border_value=0)
        if not core.any():
            narrow = free
        else:
            labels, _ = ndimage.label(core, structure=cross)
            ti, tj = self.cell_of(self.target)
            r = 2
            while True:  # the core cell nearest the target, searched in growing boxes around it
                box = (slice(max(ti - r, 0), ti + r + 1), slice(max(tj - r, 0), tj + r + 1))
                cells = np.argwhere(core[box])
                if cells.size:
                    break
                r *= 2
            cells += (box[0].start, box[1].start)
            nearest = cells[np.argmin((cells[:, 0] - ti) ** 2 + (cells[:, 1] - tj) ** 2)]
            wide = ndimage.binary_dilation(labels == labels[tuple(nearest)], structure=cross) & free
            narrow = free & ~wide
        labels, n = ndimage.label(narrow, structure=cross)
        if n == 0:
            return narrow
        sizes = np.bincount(labels.ravel())
        sizes[0] = 0
        return sizes[labels] >= NARROW_REGION

    def with_target(self, target) -> "Workspace":
        """A copy with the target at ``target`` (checked to be in free space)."""
        new = Workspace.__new__(Workspace)
        new.__dict__.update(self.__dict__)
        new.target = np.asarray(target, float)
        new.spec = self.spec.model_copy(update={"target": tuple(float(v) for v in target)})
        new._check_points()
        return new

    def with_obstacle(self, shape: Shape) -> "Workspace":
        """A copy with one more obstacle shape (used by the incremental re-solve)."""
        new = Workspace.__new__(Workspace)
        new.__dict__.update(self.__dict__)
        new.spec = self.spec.model_copy(update={"obstacles": [*self.spec.obstacles, shape]})
        new.obstacles = [*self.obstacles, shape]
        new.blocked = self.blocked.copy()
        new._rasterize(shape, new.blocked)
        if self.gamma is not None:
            new.gamma = np.where(new.blocked, 0.0, self.gamma)
        new._check_points()
        return new
