"""Signal blocks: constant, gain, sum, saturation (fixed or relative limits, eq 58), uniform
and Gaussian noise with a seed, time table from CSV, delay.

Single-channel blocks have ports ``u`` -> ``y``; with ``channels=("R", "L")`` the ports are
``u_R``/``y_R`` and ``u_L``/``y_L``. Every block here has a symbolic form, so it fuses;
noise is pre-drawn per sample period from its seed so that the block-by-block master and
the fused path see the same sequence.

    noise = UniformNoise("noise", -0.2, 0.2, seed=1, channels=("h", "phi"))   # paper 7.3
    sat = Saturation("sat", -0.5, 0.5, channels=("h", "phi"))
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import casadi as ca
import numpy as np

from cosim.blocks.base import Block, Parameter, Port, RunInfo, SymbolicBlock
from cosim.blocks.fast_call import FastCall

_NAMES = ["t", "x", "u", "p", "w", "d"]


def _ports(channels: Sequence[str] | None) -> tuple[list[str], list[str]]:
    if not channels:
        return ["u"], ["y"]
    if len(set(channels)) != len(channels):
        raise ValueError(f"channel names must be unique, got {list(channels)}")
    return [f"u_{c}" for c in channels], [f"y_{c}" for c in channels]


def _symbolic(nu: int, ny_fun, np_: int = 0, p0: Sequence[float] = (), params: Sequence[str] = (),
              nw: int = 0, draw=None, nd: int = 0, d0: Sequence[float] = (), g_fun=None) -> SymbolicBlock:
    """Assemble a stateless (no continuous states) SymbolicBlock from expression builders."""
    t, x, u = ca.SX.sym("t"), ca.SX(0, 1), ca.SX.sym("u", nu)
    p, w, d = ca.SX.sym("p", np_), ca.SX.sym("w", nw), ca.SX.sym("d", nd)
    args = [t, x, u, p, w, d]
    return SymbolicBlock(
        f=ca.Function("f", args, [ca.SX(0, 1)], _NAMES, ["xdot"]),
        h=ca.Function("h", args, [ny_fun(t, u, p, w, d)], _NAMES, ["y"]),
        g=ca.Function("g", args, [g_fun(t, u, p, w, d) if g_fun else d], _NAMES, ["d_next"]),
        states=(), x0=np.zeros(0), params=tuple(params), p0=np.asarray(p0, dtype=float),
        discrete=tuple(f"d{i}" for i in range(nd)), d0=np.asarray(d0, dtype=float), nw=nw, draw=draw)


class _Signal(Block):
    """A stateless map y = F(t, u, p, w, d) given once symbolically; numeric calls use it too."""

    kind = "signal"

    @property
    def is_native(self) -> bool:
        return True

    def _build(self) -> None:
        self._sym = self.to_casadi()
        self._hnum = FastCall(self._sym.h)

    def initialize(self, info: RunInfo) -> Any:
        return ()

    def _w(self, t: float, state: Any) -> np.ndarray:
        return np.zeros(0)

    def _d(self, state: Any) -> np.ndarray:
        return np.zeros(0)

    def outputs_at(self, t: float, state: Any, inputs: Mapping[str, Any]) -> dict[str, float]:
        u = [float(inputs[n]) for n in self.inputs]
        y = self._hnum(t, (), u, self._sym.p0, self._w(t, state), self._d(state))[0]
        return dict(zip(self.outputs, y.tolist()))


class Constant(_Signal):
    """Outputs held at the given values: ``Constant("goal", {"gx": 1.0})`` (or one value -> ``y``)."""

    def __init__(self, name: str, values: float | Mapping[str, float]) -> None:
        vals = dict(values) if isinstance(values, Mapping) else {"y": float(values)}
        super().__init__(name, [], [Port(n) for n in vals], [Parameter(n, float(v)) for n, v in vals.items()], {})
        self.values = vals
        self._build()

    def to_casadi(self) -> SymbolicBlock:
        return _symbolic(0, lambda t, u, p, w, d: p, len(self.values), list(self.values.values()),
                         tuple(self.values))


class Gain(_Signal):
    """y = k u per channel."""

    def __init__(self, name: str, k: float, channels: Sequence[str] | None = None) -> None:
        ins, outs = _ports(channels)
        super().__init__(name, [Port(n) for n in ins], [Port(n) for n in outs], [Parameter("k", float(k))],
                         {o: {i} for i, o in zip(ins, outs)})
        self.k = float(k)
        self._build()

    def to_casadi(self) -> SymbolicBlock:
        return _symbolic(len(self.inputs), lambda t, u, p, w, d: p[0] * u, 1, [self.k], ("k",))


class Sum(_Signal):
    """y = sum_i sign_i u_i, inputs ``u1..un`` with ``signs`` such as ``"+-"``."""

    def __init__(self, name: str, signs: str = "++") -> None:
        if not signs or set(signs) - {"+", "-"}:
            raise ValueError(f"block {name!r}: signs must be a string of '+' and '-', got {signs!r}")
        self.signs = np.array([1.0 if s == "+" else -1.0 for s in signs])
        ins = [f"u{i + 1}" for i in range(len(signs))]
        super().__init__(name, [Port(n) for n in ins], [Port("y")], [], {"y": set(ins)})
        self._build()

    def to_casadi(self) -> SymbolicBlock:
        return _symbolic(len(self.inputs), lambda t, u, p, w, d: ca.dot(ca.DM(self.signs), u))


class Saturation(_Signal):
    """y = min(max(u, lower), upper) per channel (paper 7.3, 7.9)."""

    def __init__(self, name: str, lower: float, upper: float, channels: Sequence[str] | None = None) -> None:
        if not lower <= upper:
            raise ValueError(f"block {name!r}: saturation needs lower <= upper, got ({lower}, {upper})")
        ins, outs = _ports(channels)
        super().__init__(name, [Port(n) for n in ins], [Port(n) for n in outs],
                         [Parameter("lower", float(lower)), Parameter("upper", float(upper))],
                         {o: {i} for i, o in zip(ins, outs)})
        self.lower, self.upper = float(lower), float(upper)
        self._build()

    @classmethod
    def relative(cls, name: str, C: float, peak: float, channels: Sequence[str] | None = None) -> "Saturation":
        """Limits +-T_m with T_m = C * peak (eq 58), ``peak`` the largest |signal| of the
        unsaturated run (see :func:`peak_magnitude`)."""
        if not 0 < C <= 1 or not peak > 0:
            raise ValueError(f"block {name!r}: relative saturation needs 0 < C <= 1 and peak > 0, got C={C}, "
                             f"peak={peak}")
        limit = C * peak  # eq 58
        return cls(name, -limit, limit, channels)

    def to_casadi(self) -> SymbolicBlock:
        return _symbolic(len(self.inputs), lambda t, u, p, w, d: ca.fmin(ca.fmax(u, p[0]), p[1]), 2,
                         [self.lower, self.upper], ("lower", "upper"))


def peak_magnitude(frame: Any, columns: Sequence[str]) -> float:
    """max over the columns and time of |value| (the max(max_t |T_R|, max_t |T_L|) of eq 58)."""
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ValueError(f"peak_magnitude: no column(s) {missing} in the result; known: {list(frame.columns)}")
    return float(np.abs(frame[list(columns)].to_numpy()).max())


class _Noise(_Signal):
    """Additive noise y = u + n; n held over each ``sample_time`` (default: the communication
    step), drawn from ``numpy.random.default_rng(seed)`` for the whole run at initialization."""

    def __init__(self, name: str, seed: int, sample_time: float | None, channels: Sequence[str] | None,
                 params: list[Parameter]) -> None:
        ins, outs = _ports(channels)
        if sample_time is not None and not sample_time > 0:
            raise ValueError(f"block {name!r}: sample_time must be > 0, got {sample_time}")
        super().__init__(name, [Port(n) for n in ins], [Port(n) for n in outs], params,
                         {o: {i} for i, o in zip(ins, outs)})
        self.seed, self.sample_time = int(seed), sample_time
        self._build()

    def _draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        raise NotImplementedError

    def table(self, n: int) -> np.ndarray:
        """The first ``n`` samples, shape (n, channels); the same for every run with this seed."""
        return self._draw(np.random.default_rng(self.seed), n).reshape(n, len(self.inputs))

    def _period(self, step: float) -> float:
        return self.sample_time if self.sample_time is not None else step

    def initialize(self, info: RunInfo) -> tuple[float, float, np.ndarray]:
        dt = self._period(info.step)
        n = math.ceil((info.stop_time - info.t0) / dt + 1e-9) + 2
        return (info.t0, dt, self.table(n))

    def _w(self, t: float, state: tuple[float, float, np.ndarray]) -> np.ndarray:
        t0, dt, table = state
        k = min(max(int(math.floor((t - t0) / dt + 1e-9)), 0), len(table) - 1)
        return table[k]

    def draw(self, t0: float, step: float, n: int) -> np.ndarray:
        """Samples seen in communication steps 0..n-1 of length ``step`` (for the fused path)."""
        dt = self._period(step)
        idx = np.floor(np.arange(n) * step / dt + 1e-9).astype(int)
        return self.table(int(idx[-1]) + 1 if n else 0)[idx]

    def to_casadi(self) -> SymbolicBlock:
        nu = len(self.inputs)
        return _symbolic(nu, lambda t, u, p, w, d: u + w, nw=nu, draw=self.draw)


class UniformNoise(_Noise):
    """Additive noise uniform in [low, high) (paper 7.3: (-0.2, 0.2); 7.9: (-0.5, 0.5))."""

    def __init__(self, name: str, low: float, high: float, seed: int = 0, sample_time: float | None = None,
                 channels: Sequence[str] | None = None) -> None:
        if not low < high:
            raise ValueError(f"block {name!r}: uniform noise needs low < high, got ({low}, {high})")
        self.low, self.high = float(low), float(high)
        super().__init__(name, seed, sample_time, channels, [Parameter("low", self.low), Parameter("high", self.high)])

    def _draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.uniform(self.low, self.high, size=(n, len(self.inputs)))


class GaussianNoise(_Noise):
    """Additive Gaussian noise with ``mean`` and standard deviation ``std``."""

    def __init__(self, name: str, std: float, mean: float = 0.0, seed: int = 0, sample_time: float | None = None,
                 channels: Sequence[str] | None = None) -> None:
        if not std >= 0:
            raise ValueError(f"block {name!r}: Gaussian noise needs std >= 0, got {std}")
        self.mean, self.std = float(mean), float(std)
        super().__init__(name, seed, sample_time, channels, [Parameter("mean", self.mean), Parameter("std", self.std)])

    def _draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.normal(self.mean, self.std, size=(n, len(self.inputs)))


class TimeTable(_Signal):
    """Outputs interpolated in time from a table: a CSV file with a ``time`` column, or a
    mapping ``{"time": [...], "a": [...]}``. ``interpolation`` is ``"linear"`` or ``"previous"``;
    values are held outside the table's range."""

    def __init__(self, name: str, table: str | Path | Mapping[str, Sequence[float]],
                 interpolation: str = "linear") -> None:
        if interpolation not in ("linear", "previous"):
            raise ValueError(f"block {name!r}: interpolation must be 'linear' or 'previous', got {interpolation!r}")
        if isinstance(table, (str, Path)):
            import pandas as pd

            data = {k: v.to_numpy(dtype=float) for k, v in pd.read_csv(table).items()}
        else:
            data = {k: np.asarray(v, dtype=float) for k, v in table.items()}
        if "time" not in data:
            raise ValueError(f"block {name!r}: the table needs a 'time' column; got {list(data)}")
        self.time = data.pop("time")
        if len(self.time) < 2 or np.any(np.diff(self.time) <= 0):
            raise ValueError(f"block {name!r}: 'time' must have >= 2 strictly increasing values")
        if not data:
            raise ValueError(f"block {name!r}: the table has no value columns besides 'time'")
        self.columns, self.interpolation = data, interpolation
        super().__init__(name, [], [Port(n) for n in data], [], {})
        self._build()

    def to_casadi(self) -> SymbolicBlock:
        tg = ca.DM(self.time)

        def values(t, u, p, w, d):
            if self.interpolation == "linear":
                return ca.vertcat(*[ca.pw_lin(t, tg, ca.DM(v)) for v in self.columns.values()])
            return ca.vertcat(*[ca.pw_const(t, tg[1:], ca.DM(v)) for v in self.columns.values()])

        return _symbolic(0, values)


class Delay(_Signal):
    """y(t) = u(t - delay), with ``initial`` before the start; ``delay`` a whole number (>= 1)
    of communication steps (fixed-step masters only)."""

    def __init__(self, name: str, delay: float, initial: float = 0.0, channels: Sequence[str] | None = None) -> None:
        if not delay > 0:
            raise ValueError(f"block {name!r}: delay must be > 0, got {delay}")
        ins, outs = _ports(channels)
        super().__init__(name, [Port(n) for n in ins], [Port(n) for n in outs],
                         [Parameter("delay", float(delay)), Parameter("initial", float(initial))], {})
        self.delay, self.initial = float(delay), float(initial)
        self.requires_fixed_step = True
        self._build()

    def steps_for(self, step: float) -> int:
        """Buffer length for communication step ``step``; error when delay is not a multiple."""
        n = round(self.delay / step)
        if n < 1 or abs(n * step - self.delay) > 1e-9 * max(1.0, self.delay):
            raise ValueError(f"block {self.name!r}: delay {self.delay} must be a whole number (>= 1) of "
                             f"communication steps ({step})")
        return n

    def initialize(self, info: RunInfo) -> tuple[float, np.ndarray]:
        n = self.steps_for(info.step)
        return (info.step, np.full((n, len(self.inputs)), self.initial))

    def outputs_at(self, t: float, state: tuple[float, np.ndarray], inputs: Mapping[str, Any]) -> dict[str, float]:
        return dict(zip(self.outputs, state[1][0].tolist()))

    def advance(self, t: float, h: float, state: tuple[float, np.ndarray], inputs: Mapping[str, Any]):
        step, buf = state
        if abs(h - step) > 1e-12 * max(1.0, step):
            raise ValueError(f"block {self.name!r}: a delay needs a fixed communication step {step}, got {h}")
        u = np.array([[float(inputs[n]) for n in self.inputs]])
        return (step, np.vstack([buf[1:], u]))

    def symbolic(self, step: float) -> SymbolicBlock:
        """Symbolic form with the buffer as discrete states (oldest first) for step ``step``."""
        nu, n = len(self.inputs), self.steps_for(step)
        return _symbolic(nu, lambda t, u, p, w, d: d[:nu], nd=n * nu, d0=[self.initial] * (n * nu),
                         g_fun=lambda t, u, p, w, d: ca.vertcat(d[nu:], u))

    def to_casadi(self) -> SymbolicBlock:
        return self.symbolic(self.delay)  # a one-step buffer; runs use symbolic(step)
