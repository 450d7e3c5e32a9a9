"""The loop's products as batched kernels: the same bits for one agent and for the whole team.

numpy's matrix products call BLAS, which picks its kernel (and so the order and fusion of its
floating-point operations: blocks, FMA) by the shapes, so agent i's A x computed alone (a
node) and as row i of the team's (the reference run) may differ in the last bit. Here a batch
of rows is multiplied by a fixed sequence of IEEE double multiplies and adds, row i of A x
being

    (A x)_i = ((A[i, j_1] x[j_1] + A[i, j_2] x[j_2]) + A[i, j_3] x[j_3]) + ...

over the entries j_1 < j_2 < ... of row i that are not zero in every matrix of the batch,
left to right (a row with none: -0.0). Each element of the result is computed by the same
operations on the same operands whatever the batch size and whichever way the kernel goes
(numpy for a batch, Python floats for one small vector), so row b equals the product of A_b
and x_b alone, bit for bit. Rows with fewer entries than others are padded with the term
-0.0 x 1.0 = -0.0, which changes no sum (x + -0.0 = x for every double x, +0.0 and NaN
included). The reference run batches agents whose matrices have the same zero entries
(:func:`pattern`), so a batch of one (an agent's node) skips exactly what its batch skips.

Sums over an agent's edges (the formation input, eq. b1) start at +0.0 and add in edge order
(:func:`sums_by_owner`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Index = NDArray[np.intp]
SMALL_BATCH = 8  # up to this many rows: all terms at once (fewer numpy calls), else by slot
SCALAR_TERMS = 160  # one vector and at most this many terms: Python floats (no numpy call)


def pattern(matrix: Array) -> bytes:
    """The zero entries of ``matrix`` (part of an agent's group key: agents batched together
    skip the same entries)."""
    used = np.asarray(matrix) != 0.0
    return bytes(np.packbits(used)) + np.array(used.shape, dtype=np.int64).tobytes()


@dataclass(frozen=True)
class Product:
    """A batch of matrices A_b (n, m), one shared or one per row, ready to multiply a batch."""

    coefficients: Array  # (1 or B, n, L): each row's used entries in column order, then -0.0
    picks: Index  # (n, L): their columns; a pad's is m (the constant 1.0 after x)
    rows: int  # n
    width: int  # m
    _scalar: list[list[tuple[float, int]]] | None = field(default=None, compare=False)
    padded: bool = field(default=False, compare=False)  # some row has fewer terms than L
    _compiled: Callable[[list[float]], list[float]] | None = field(default=None, compare=False)

    @classmethod
    def of(cls, matrices: Sequence[Array]) -> Product:
        """From one matrix per row of the batch (stored once if they are all the same)."""
        first = np.asarray(matrices[0], dtype=float)
        n, m = first.shape
        raw = first.tobytes()
        same = all(np.asarray(a).shape == (n, m) and a.tobytes() == raw for a in matrices[1:])
        stack = first[None] if same else np.array(matrices, dtype=float).reshape(-1, n, m)
        used = np.any(stack != 0.0, axis=0)
        width = int(used.sum(axis=1).max(initial=0))
        picks = np.full((n, width), m, dtype=np.intp)
        coefficients = np.full((stack.shape[0], n, width), -0.0)
        for i in range(n):
            columns = np.flatnonzero(used[i])
            picks[i, : columns.shape[0]] = columns
            coefficients[:, i, : columns.shape[0]] = stack[:, i, columns]
        scalar = None
        if stack.shape[0] == 1 and int(used.sum()) <= SCALAR_TERMS:
            scalar = [
                [(float(first[i, j]), int(j)) for j in np.flatnonzero(used[i])] for i in range(n)
            ]
        compiled = _compiled(scalar) if scalar is not None else None
        return cls(coefficients, picks, n, m, scalar, bool((picks == m).any()), compiled)

    def __getstate__(self) -> dict[str, Any]:
        """Pickled without the compiled expression (made again when read back)."""
        state = dict(self.__dict__)
        state["_compiled"] = None
        state.pop("_slots", None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        if self._scalar is not None:
            object.__setattr__(self, "_compiled", _compiled(self._scalar))

    @property
    def _by_slot(self) -> Array:
        """The coefficients (L, n, 1 or B): slot by slot, each (n, B) as x^T's rows."""
        cached: Array | None = self.__dict__.get("_slots")
        if cached is None:
            cached = np.ascontiguousarray(np.moveaxis(self.coefficients, (0, 1, 2), (2, 1, 0)))
            object.__setattr__(self, "_slots", cached)
        return cached

    @property
    def shared(self) -> bool:
        return bool(self.coefficients.shape[0] == 1)

    def take(self, rows: Index) -> Product:
        """The product of some rows of the batch."""
        if self.shared:
            return self
        return Product(
            self.coefficients[:, rows], self.picks, self.rows, self.width, None, self.padded
        )

    def times(self, x: Array) -> Array:
        """Row b: A_b x_b, (B, n) from x (B, m), term by term (module docstring)."""
        b, slots = x.shape[0], self.picks.shape[1]
        if slots == 0:
            return np.full((b, self.rows), -0.0)
        if b == 1 and self._scalar is not None:  # one small product: Python floats
            return np.array([self.times_one(x[0].tolist())])
        if self.padded:
            x = np.concatenate([x, np.ones((b, 1))], axis=1)
        if b <= SMALL_BATCH:  # every term, then the running sum over each row's slots
            terms = self.coefficients * x[:, self.picks]
            total: Array = np.add.accumulate(terms, axis=2)[:, :, -1]
            return total
        # by slot, on the transposed batch: each term a gather of whole rows of x^T
        c, picks = self._by_slot, self.picks
        xt = np.ascontiguousarray(x.T)
        acc: Array = c[0] * xt[picks[:, 0]]
        for slot in range(1, slots):
            acc += c[slot] * xt[picks[:, slot]]
        return acc.T

    def times_one(self, x: list[float]) -> list[float]:
        """One vector of Python floats: A x, the same terms in the same order as
        :meth:`times` (a pad, which changes nothing, left out), without a numpy call for a
        small matrix."""
        if self._compiled is not None:
            return self._compiled(x)
        rows = self._scalar
        if rows is None:
            return self.times(np.array([x], dtype=float))[0].tolist()  # type: ignore[no-any-return]
        out = []
        for row in rows:
            if not row:
                out.append(-0.0)
                continue
            a, j = row[0]
            acc = a * x[j]
            for a, j in row[1:]:
                acc = acc + a * x[j]
            out.append(acc)
        return out


def _compiled(rows: list[list[tuple[float, int]]]) -> Callable[[list[float]], list[float]] | None:
    """The rows as one Python expression each, ``a1 * x[j1] + a2 * x[j2] + ...`` with the
    coefficients as literals (repr gives back the very double): Python evaluates it left
    to right, one IEEE multiply and add at a time, as :meth:`Product.times` does, at a
    fraction of the cost of a loop. None if a coefficient is not finite."""
    if not all(math.isfinite(a) for row in rows for a, _ in row):
        return None
    terms = [" + ".join(f"({a!r}) * x[{j}]" for a, j in row) or "-0.0" for row in rows]
    space: dict[str, Any] = {}
    exec(f"def product(x):\n    return [{', '.join(terms)}]\n", space)
    made: Callable[[list[float]], list[float]] = space["product"]
    return made


def times(product: Product, x: Array) -> Array:
    """One vector: A x (n,) from x (m,), as row 0 of a batch of one."""
    return np.array(product.times_one(x.tolist()))


def sums_by_owner(owner: Index, values: Array, owners: int) -> Array:
    """(owners, p): the values (p, P), axis by axis, summed per ``owner`` (P,), each sum
    starting at +0.0 and adding in the order of P."""
    p = values.shape[0]
    out = np.empty((owners, p))
    for axis in range(p):
        out[:, axis] = np.bincount(owner, weights=values[axis], minlength=owners)
    return out
