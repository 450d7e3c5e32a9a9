"""The loop's products as batched kernels: the same bits for one agent and for the whole team.

numpy's matrix products call BLAS, which picks its kernel (and so the order and fusion of its
floating-point operations: blocks, FMA) by the shapes, so agent i's A x computed alone (a
node) and as row i of the team's (the reference run) may differ in the last bit. Here a batch
of rows is multiplied by a fixed sequence of elementwise IEEE multiplies and adds:

    (A x)_b = ((A_b[:, c_1] x_b[c_1] + A_b[:, c_2] x_b[c_2]) + A_b[:, c_3] x_b[c_3]) + ...

over the columns c_1 < c_2 < ... that are not zero in every matrix of the batch, left to
right. Each element of the result is computed by the same operations on the same operands
whatever the batch size, so row b equals the product of A_b and x_b alone, bit for bit. The
reference run groups agents whose matrices have the same zero columns (:func:`pattern`), so a
batch of one agent (its node) skips exactly the columns its group skips.

Sums over an agent's edges (the formation input, eq. b1) start at +0.0 and add in edge order
(:func:`sums_by_owner`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Index = NDArray[np.intp]
SMALL_BATCH = 8  # up to this many rows: all terms at once (fewer numpy calls), else by column


def pattern(matrix: Array) -> bytes:
    """The zero columns of ``matrix`` (part of an agent's group key: agents batched together
    skip the same columns)."""
    used = np.any(np.asarray(matrix) != 0.0, axis=0)
    return bytes(np.packbits(used)) + matrix.shape[1].to_bytes(4, "little")


@dataclass(frozen=True)
class Product:
    """A batch of matrices A_b (n, m), one shared or one per row, ready to multiply a batch."""

    columns: Array  # (c, 1 or B, n): the used columns of every matrix, in column order
    used: Index  # the c columns not zero in every matrix, ascending
    rows: int  # n
    width: int  # m

    @classmethod
    def of(cls, matrices: Sequence[Array]) -> Product:
        """From one matrix per row of the batch (stored once if they are all the same)."""
        first = np.asarray(matrices[0], dtype=float)
        n, m = first.shape
        raw = first.tobytes()
        same = all(np.asarray(a).shape == (n, m) and a.tobytes() == raw for a in matrices[1:])
        stack = first[None] if same else np.array(matrices, dtype=float).reshape(-1, n, m)
        used = np.flatnonzero(np.any(stack != 0.0, axis=(0, 1))).astype(np.intp)
        columns = np.ascontiguousarray(np.moveaxis(stack[:, :, used], 2, 0))
        return cls(columns=columns, used=used, rows=n, width=m)

    @property
    def shared(self) -> bool:
        return self.columns.shape[1] == 1

    def take(self, rows: Index) -> Product:
        """The product of some rows of the batch."""
        if self.shared:
            return self
        return Product(self.columns[:, rows], self.used, self.rows, self.width)

    def times(self, x: Array) -> Array:
        """Row b: A_b x_b, (B, n) from x (B, m), term by term in column order."""
        b = x.shape[0]
        if self.used.shape[0] == 0:
            return np.zeros((b, self.rows))
        xs = x if self.used.shape[0] == self.width else x[:, self.used]
        if b <= SMALL_BATCH:  # every term, then the running sum over the columns
            terms = self.columns * xs.T[:, :, None]
            total: Array = np.add.accumulate(terms, axis=0)[-1]
            return total
        columns = self.columns
        acc: Array = columns[0] * xs[:, 0, None]
        for j in range(1, self.used.shape[0]):
            acc += columns[j] * xs[:, j, None]
        return acc


def times(product: Product, x: Array) -> Array:
    """One vector: A x (n,) from x (m,), as row 0 of a batch of one."""
    return product.times(x[None])[0]


def sums_by_owner(owner: Index, values: Array, owners: int) -> Array:
    """(owners, p): the values (p, P), axis by axis, summed per ``owner`` (P,), each sum
    starting at +0.0 and adding in the order of P."""
    p = values.shape[0]
    out = np.empty((owners, p))
    for axis in range(p):
        out[:, axis] = np.bincount(owner, weights=values[axis], minlength=owners)
    return out
