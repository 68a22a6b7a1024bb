"""The study as Python objects:

    import cosim
    study = cosim.load_study("studies/paper/7_2_guidance_tracking.yaml")
    study.system, study.field          # the base variant's System and its guidance field
    result = study.run(variant="base") # a cosim.results.Result
    ax = result.plot(["robot.y"])      # matplotlib Axes
    study.checks()                     # the study's checks as a pandas DataFrame
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from cosim.results import Result


class Study:
    """A validated study file; its variants are built on first use (``prepare``)."""

    def __init__(self, path: str | Path) -> None:
        from cosim.examples import find
        from cosim.study.schema import load_study as _load

        self.loaded = _load(find(path))  # a path that does not exist may name a shipped study
        self._prepared: tuple[dict[str, Any], dict[str, Any]] | None = None

    @property
    def name(self) -> str:
        return self.loaded.config.name

    @property
    def variants(self) -> list[str]:
        return self.loaded.config.variant_names()

    def _built(self) -> tuple[dict[str, Any], dict[str, Any]]:
        if self._prepared is None:
            from cosim.study.run import prepare

            self._prepared = prepare(self.loaded)
        return self._prepared

    def system_of(self, variant: str = "base") -> Any:
        """``variant``'s closed loop as a :class:`cosim.system.System`."""
        return self._built()[0][self._variant(variant)].system

    @property
    def system(self) -> Any:
        return self.system_of("base")

    @property
    def fields(self) -> dict[str, Any]:
        """The base variant's fields by name."""
        return self._built()[1]["base"]

    @property
    def field(self) -> Any:
        """The base variant's field (the first, if the study has several; None without one)."""
        return next(iter(self.fields.values()), None)

    def _variant(self, variant: str) -> str:
        if variant not in self.variants:
            from cosim.study.build import effective_config

            effective_config(self.loaded, variant)  # raises the StudyError with a suggestion
        return variant

    def run(self, variant: str = "base", quick: bool = False) -> Result:
        """Simulate one variant as the study's ``simulation:`` says (relative saturations resolved, eq 58)."""
        from cosim.simulate import simulate
        from cosim.study.run import _settings, with_relative_limits

        built, fields = self._built()
        b = built[self._variant(variant)]
        if b.relative:
            b, _ = with_relative_limits(self.loaded, variant, fields[variant], b, quick)
        return simulate(b.system, _settings(b.config, quick))

    def checks(self, quick: bool = False) -> pd.DataFrame:
        """Run every variant and evaluate the study's checks: one row per check."""
        from cosim.study.run import run_study

        outcome = run_study(self.loaded, None, quick=quick)
        return pd.DataFrame([c.as_dict() for c in outcome.checks],
                            columns=["name", "variant", "measured", "bound", "passed", "claim"])

    def __repr__(self) -> str:
        cfg = self.loaded.config
        return f"Study({self.name!r}, blocks={list(cfg.blocks)}, variants={self.variants}, source={self.loaded.source!r})"


def load_study(path: str | Path) -> Study:
    """Load and validate a study file (raises :class:`cosim.study.loader.StudyError` with every mistake).
    A relative path that does not exist may name a shipped study, as for ``cosim run``:
    ``studies/paper/7_2_guidance_tracking.yaml``, ``paper/7_2_guidance_tracking`` or ``7_2_guidance_tracking``."""
    return Study(path)


__all__ = ["Study", "load_study"]
