"""Pydantic schemas of a field file (or the ``field:`` section of a study file).

Grid field::

    type: grid            # optional when a workspace is given
    workspace: {...}      # see cosim.fields.workspace
    solver: {method: dirichlet, tol: 1.0e-8}
    guidance: {mode: normalized, scale: 1.0, radius: 1.0}

Analytic fields: ``type: point`` (target, gain), ``type: centerline`` (speed,
gain, direction +1/-1, y0) and ``type: formula`` (V and optionally gx, gy as
expressions of x, y and the names in ``parameters``).
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field as PydField

from .solvers import SolverSpec
from .workspace import Point, WorkspaceSpec


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class GuidanceSpec(_Strict):
    """How (gx, gy) is derived from V.

    ``gradient``: (gx, gy) = -grad V, as in eq 2.  ``normalized``: the direction of
    -grad V at speed ``scale``, smoothly slowed within ``radius`` of the target by
    the factor rho / sqrt(rho^2 + radius^2) (rho: distance to the target), so
    controllers get usable speeds from exponentially flat HPFs and still stop at
    the target.  ``delta`` regularizes |grad| in the normalization.
    """

    mode: Literal["gradient", "normalized"] = "gradient"
    scale: float = PydField(1.0, gt=0)
    radius: float = PydField(1.0, gt=0)
    delta: float = PydField(1e-12, gt=0)


class GridFieldSpec(_Strict):
    type: Literal["grid"] = "grid"
    name: str = "field"
    workspace: WorkspaceSpec
    solver: SolverSpec = SolverSpec()
    guidance: GuidanceSpec = GuidanceSpec()


class PointFieldSpec(_Strict):
    """Free-space point attractor (paper 7.1): V = gain/2 |X - X_T|^2."""

    type: Literal["point"]
    name: str = "field"
    target: Point
    gain: float = PydField(1.0, gt=0)
    guidance: GuidanceSpec = GuidanceSpec()


class CenterlineFieldSpec(_Strict):
    """Paper 7.2 figure 22: V = -direction*speed*x + gain/2 (y - y0)^2, so gx = direction*speed, gy = -gain (y - y0)."""

    type: Literal["centerline"]
    name: str = "field"
    speed: float = PydField(1.0, gt=0)
    gain: float = PydField(1.0, gt=0)
    direction: Literal[1, -1] = 1
    y0: float = 0.0
    guidance: GuidanceSpec = GuidanceSpec()


class FormulaFieldSpec(_Strict):
    type: Literal["formula"]
    name: str = "field"
    V: str
    gx: str | None = None
    gy: str | None = None
    parameters: dict[str, float] = {}
    target: Point | None = None
    guidance: GuidanceSpec = GuidanceSpec()


FieldSpec = Annotated[Union[GridFieldSpec, PointFieldSpec, CenterlineFieldSpec, FormulaFieldSpec],
                      PydField(discriminator="type")]
