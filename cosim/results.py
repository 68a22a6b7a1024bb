"""The result of a run: a DataFrame (``time``, then one column per ``block.variable``), the
blocks' log messages, and why the run stopped early, if it did.

    result = simulate(system, Settings(stop_time=10, step=1e-2))
    result.frame["robot.x"]; result.save("out/run.parquet"); result.stopped   # None when it finished
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from cosim.blocks.base import LogMessage


@dataclass
class Result:
    """``frame``: time and every recorded ``block.variable``; ``messages``: log messages with
    their category and block; ``stopped``: the divergence message (block, variable, time) or None;
    ``events``: each model-exchange FMU block's events as ``(time, kind)`` (kind: time, state,
    step, input, parameter)."""

    frame: pd.DataFrame
    messages: list[LogMessage] = field(default_factory=list)
    stopped: str | None = None
    statistics: dict[str, float] = field(default_factory=dict)
    events: dict[str, list[tuple[float, str]]] = field(default_factory=dict)  # per model-exchange FMU block
    failure: Exception | None = None  # the FMUError that stopped the run, if one did

    def __repr__(self) -> str:
        f = self.frame
        span = f"t = {f['time'].iloc[0]:g} .. {f['time'].iloc[-1]:g} s" if len(f) and "time" in f else "empty"
        end = f", stopped: {self.stopped}" if self.stopped else ""
        return f"Result({len(f)} rows, {span}, {len(f.columns) - 1} columns, {len(self.messages)} messages{end})"

    def plot(self, columns: str | list[str] | None = None, x: str = "time", ax: Any = None, **kwargs: Any) -> Any:
        """Plot ``columns`` (default: every column but ``x``) against ``x``; returns the matplotlib Axes.
        ``result.plot("robot.y", x="robot.x")`` draws the path."""
        import matplotlib.pyplot as plt

        cols = [columns] if isinstance(columns, str) else list(columns or [c for c in self.frame.columns if c != x])
        for c in [x, *cols]:
            self[c]  # a misspelt column is a KeyError with a suggestion
        if ax is None:
            _, ax = plt.subplots()
        for c in cols:
            ax.plot(self.frame[x], self.frame[c], label=c, **kwargs)
        ax.set_xlabel(x)
        if len(cols) > 1:
            ax.legend()
        else:
            ax.set_ylabel(cols[0])
        return ax

    @property
    def completed(self) -> bool:
        return self.stopped is None

    def __getitem__(self, column: str) -> pd.Series:
        if column not in self.frame.columns:
            from cosim.errors import suggest

            raise KeyError(f"no column {column!r} in the result{suggest(column, self.frame.columns)}")
        return self.frame[column]

    def log_frame(self) -> pd.DataFrame:
        """The messages as a DataFrame (time, block, category, text)."""
        return pd.DataFrame([vars(m) for m in self.messages], columns=["time", "block", "category", "text"])

    def save(self, path: str | os.PathLike) -> Path:
        """Write the frame as CSV or Parquet (by suffix), atomically (temporary file + rename)."""
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix not in (".csv", ".parquet"):
            raise ValueError(f"result file {str(path)!r}: expected a .csv or .parquet suffix")
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        os.close(fd)
        try:
            if suffix == ".csv":
                self.frame.to_csv(tmp, index=False)
            else:
                self.frame.to_parquet(tmp, index=False)
            mask = os.umask(0)
            os.umask(mask)
            os.chmod(tmp, 0o666 & ~mask)  # mkstemp makes the file private; give it the umask's mode
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        return path

    def save_csv(self, path: str | os.PathLike) -> Path:
        return self.save(Path(path).with_suffix(".csv"))

    def save_parquet(self, path: str | os.PathLike) -> Path:
        return self.save(Path(path).with_suffix(".parquet"))
