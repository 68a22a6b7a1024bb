"""Numeric calls of a casadi.Function through its zero-copy buffer interface: about 1 us per
call instead of ~100 us for ``Function.__call__`` with numpy arguments."""

from __future__ import annotations

from typing import Sequence

import casadi as ca
import numpy as np


class FastCall:
    """``FastCall(f)(a, b, ...) -> [out0, out1, ...]`` (dense float arrays, copies)."""

    def __init__(self, function: ca.Function) -> None:
        self.function = function
        self._buf, self._trigger = function.buffer()
        self._args = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self._res = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        for i, a in enumerate(self._args):
            self._buf.set_arg(i, memoryview(a))
        for i, r in enumerate(self._res):
            self._buf.set_res(i, memoryview(r))
        dense = all(function.sparsity_in(i).is_dense() for i in range(function.n_in()))
        if not dense or not all(function.sparsity_out(i).is_dense() for i in range(function.n_out())):
            raise ValueError(f"FastCall({function.name()}): needs dense inputs and outputs")

    def __call__(self, *args: float | Sequence[float] | np.ndarray) -> list[np.ndarray]:
        for slot, value in zip(self._args, args):
            slot[:] = value
        self._trigger()
        return [r.copy() for r in self._res]
