"""Numbers, vectors and matrices as scenario files write them.

- a number, or a string with a small arithmetic expression: ``"-2 - sqrt(3)"``, ``"pi/4"``;
- a vector: a list of numbers; a matrix: a list of rows;
- a scalar where a square matrix is expected means that scalar times the identity;
- the constructors ``{eye: n}``, ``{zeros: [rows, cols]}``, ``{diag: [..]}``,
  ``{kron: [A, B]}``, ``{block_diag: [A, B, ...]}``, ``{scale: [s, A]}``, ``{transpose: A}``.

Errors are :class:`ValueError` with a message fit for the user; the caller adds the field.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from binform_sim.scenario.numbers import MAX_MAGNITUDE, number

Array = NDArray[np.float64]
MAX_ELEMENTS = 10_000_000  # entries of any one matrix (80 MB); N = 1000 needs ~10^6 at most


def scalar(value: Any) -> float:
    """A float from a number or an arithmetic string: :func:`binform_sim.scenario.numbers.number`
    (finite, at most MAX_MAGNITUDE in magnitude)."""
    return number(value)


def array(value: Any) -> Array:
    """A vector or matrix from a scenario value (see the module docstring)."""
    if isinstance(value, dict):
        return _constructor(value)
    if isinstance(value, (list, tuple)):
        if not value:
            return np.zeros(0)
        if all(isinstance(row, (list, tuple, dict)) for row in value):
            rows = [array(row) for row in value]
            if any(r.ndim != 1 for r in rows) or len({r.shape for r in rows}) != 1:
                raise ValueError("every row of a matrix must be a list of the same length")
            return np.vstack(rows)
        return np.array([scalar(v) for v in value], dtype=float)
    return np.array(scalar(value), dtype=float)


def _constructor(value: dict[str, Any]) -> Array:
    if len(value) != 1:
        raise ValueError(f"a matrix constructor has exactly one key, got {sorted(value)}")
    ((name, arg),) = value.items()
    if name == "eye":
        n = _count(arg)
        _allocation(n, n)
        return np.eye(n)
    if name == "zeros":
        return np.zeros(_allocation(*_zeros_shape(arg)))
    if name == "diag":
        entries = array(arg)
        _allocation(entries.size, entries.size)
        return np.diag(entries)
    if name == "transpose":
        return array(arg).T
    if name in ("kron", "block_diag", "scale") and not isinstance(arg, list):
        raise ValueError(f"{name} takes a list")
    if name == "kron":
        pair = _pair(arg, name)
        planned = [_planned_2d(a) for a in pair]
        if planned[0] is not None and planned[1] is not None:  # refused before building
            _allocation(planned[0][0] * planned[1][0], planned[0][1] * planned[1][1])
        first, second = (np.atleast_2d(array(a)) for a in pair)
        _allocation(first.shape[0] * second.shape[0], first.shape[1] * second.shape[1])
        return _bounded(np.asarray(np.kron(first, second), dtype=float), "kron")
    if name == "block_diag":
        blocks = [np.atleast_2d(array(a)) for a in arg]
        out = np.zeros(
            _allocation(sum(b.shape[0] for b in blocks), sum(b.shape[1] for b in blocks))
        )
        r = c = 0
        for block in blocks:
            out[r : r + block.shape[0], c : c + block.shape[1]] = block
            r, c = r + block.shape[0], c + block.shape[1]
        return out
    if name == "scale":
        factor, matrix = _pair(arg, name)
        return _bounded(scalar(factor) * array(matrix), "scale")
    raise ValueError(
        f"unknown matrix constructor {name!r}; use one of "
        "eye, zeros, diag, kron, block_diag, scale, transpose"
    )


def _bounded(result: Array, name: str) -> Array:
    """``result`` of a constructor, unless an entry passes MAX_MAGNITUDE (a scale of large
    numbers)."""
    with np.errstate(over="ignore", invalid="ignore"):
        worst = float(np.max(np.abs(result), initial=0.0))
    if not worst <= MAX_MAGNITUDE:
        raise ValueError(f"{name} gives an entry beyond the limit of {MAX_MAGNITUDE:.0e}")
    return result


def _planned_2d(value: Any) -> tuple[int, int] | None:
    """The shape ``np.atleast_2d(array(value))`` will have, from a constructor's arguments
    alone (nothing built: a kron of two large ones is refused at once); None where only
    building it tells."""
    if not isinstance(value, dict) or len(value) != 1:
        return None
    ((name, arg),) = value.items()
    if name == "eye":
        n = _count(arg)
        return n, n
    if name == "zeros":
        shape = _zeros_shape(arg)
        if len(shape) == 1:
            return 1, shape[0]
        if len(shape) == 2:
            return shape[0], shape[1]
    if name == "scale" and isinstance(arg, list) and len(arg) == 2:
        return _planned_2d(arg[1])
    if name == "kron" and isinstance(arg, list) and len(arg) == 2:
        first, second = _planned_2d(arg[0]), _planned_2d(arg[1])
        if first is not None and second is not None:
            return first[0] * second[0], first[1] * second[1]
    return None


def _zeros_shape(arg: Any) -> list[int]:
    """The shape ``{zeros: arg}`` gives: ``[rows, cols, ...]``, or ``n`` for n x n."""
    return [_count(a) for a in arg] if isinstance(arg, list) else [_count(arg)] * 2


def _pair(arg: list[Any], name: str) -> tuple[Any, Any]:
    if len(arg) != 2:
        raise ValueError(f"{name} takes exactly two entries")
    return arg[0], arg[1]


def _count(value: Any) -> int:
    number = scalar(value)
    if number != int(number) or number < 0:
        raise ValueError(f"expected a non-negative whole number, got {value!r}")
    return int(number)


def _allocation(*shape: int) -> tuple[int, ...]:
    """``shape``, unless an array of it would hold more than MAX_ELEMENTS numbers (checked
    before anything is allocated)."""
    if math.prod(shape) > MAX_ELEMENTS:
        raise ValueError(
            f"a {'x'.join(map(str, shape))} matrix has more than the limit of "
            f"{MAX_ELEMENTS} entries"
        )
    return shape


def matrix(value: Any, rows: int, cols: int) -> Array:
    """A (rows, cols) matrix; a scalar stands for scalar * I when the matrix is square."""
    result = array(value)
    if result.ndim == 0 and rows == cols:
        return float(result) * np.eye(rows)
    result = np.atleast_2d(result) if result.ndim == 1 and rows == 1 else result
    if result.shape != (rows, cols):
        raise ValueError(f"expected a {rows}x{cols} matrix, got shape {_shape(result)}")
    return result


def vector(value: Any, size: int) -> Array:
    """A vector of the given size; a scalar is repeated (0 gives zeros)."""
    result = array(value)
    if result.ndim == 0:
        return np.full(size, float(result))
    if result.shape != (size,):
        raise ValueError(f"expected a vector of {size} numbers, got shape {_shape(result)}")
    return result


def _shape(a: Array) -> str:
    return "x".join(str(s) for s in a.shape) if a.ndim else "scalar"
