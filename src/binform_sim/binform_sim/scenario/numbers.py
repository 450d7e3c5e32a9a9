"""Every number of a scenario, read one way: a finite number at most :data:`MAX_MAGNITUDE` in
magnitude, then the range of its field.

:func:`number` reads any number a scenario file writes (an int of any length, a float, an
arithmetic string such as ``"-2 - sqrt(3)"``); every entry of a vector or matrix and every
scalar field goes through it, so no field can take an infinity, a NaN, or a number whose
products overflow (a cube of 10^12 times 10^12 is 10^48: every state, rate and figure of a
run stays finite). A field with a range of its own reads through a :class:`Range` (a float)
or a :class:`Whole` (an int, bounded above: a whole number ends in a parameter, a loop count
or an array size). Every refusal is a :class:`ValueError` fit for the user; the caller adds
the field. Nothing here ever raises OverflowError, whatever the size of the value.
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

MAX_MAGNITUDE = 1e12  # of any one number of a scenario
MAX_STEPS = 10**8  # about 3 hours of the reference run of the paper's scenario
MAX_AGENTS = 10**4  # read before anything per agent is built (a team of 10^30 never ends)
MAX_EXPRESSION = 200  # characters of one arithmetic string ("-2 - sqrt(3)")

_BINARY: dict[type[ast.operator], Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNARY: dict[type[ast.unaryop], Callable[[float], float]] = {
    ast.UAdd: operator.pos,
    ast.USub: operator.neg,
}
_FUNCTIONS: dict[str, Callable[[float], float]] = {
    "sqrt": math.sqrt,
    "sin": math.sin,
    "cos": math.cos,
    "exp": math.exp,
}
_CONSTANTS = {"pi": math.pi, "e": math.e}


def shown(value: Any) -> str:
    """``value`` as a message shows it: a long integer by its number of digits."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**15:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:40]}... ({len(text)} characters)"


def _evaluate(node: ast.AST) -> float:
    if (
        isinstance(node, ast.Constant)
        and isinstance(node.value, (int, float))
        and not isinstance(node.value, bool)
    ):
        return float(node.value)  # OverflowError for a huge int: caught by number()
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        return _BINARY[type(node.op)](_evaluate(node.left), _evaluate(node.right))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_evaluate(node.operand))
    if isinstance(node, ast.Name) and node.id in _CONSTANTS:
        return _CONSTANTS[node.id]
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id in _FUNCTIONS
        and len(node.args) == 1
        and not node.keywords
    ):
        return _FUNCTIONS[node.func.id](_evaluate(node.args[0]))
    raise ValueError("only numbers, + - * / **, pi, e, sqrt, sin, cos, exp are allowed")


def _expression(value: str) -> float:
    if len(value) > MAX_EXPRESSION:
        raise ValueError(
            f"an expression of {len(value)} characters is longer than the limit of {MAX_EXPRESSION}"
        )
    try:
        result = _evaluate(ast.parse(value, mode="eval").body)
    except SyntaxError as exc:
        raise ValueError(f"cannot read {shown(value)} as a number") from exc
    except (RecursionError, MemoryError) as exc:
        raise ValueError(f"{value[:40]!r}... nests too deeply to read") from exc
    except (ValueError, ZeroDivisionError, OverflowError, TypeError) as exc:
        raise ValueError(f"cannot read {shown(value)} as a number: {exc}") from exc
    if isinstance(result, complex):  # (-1) ** 0.5
        raise ValueError(f"{shown(value)} is not a real number")
    return result


def number(value: Any) -> float:
    """A finite float of at most MAX_MAGNITUDE in magnitude, from a number or an arithmetic
    string; ValueError (never OverflowError) otherwise."""
    if isinstance(value, bool):
        raise ValueError(f"expected a number, got {value!r}")
    if isinstance(value, int):
        if abs(value) > MAX_MAGNITUDE:  # compared as ints: no conversion can overflow
            raise ValueError(_too_large(value))
        return float(value)
    if isinstance(value, float):
        result = value
    elif isinstance(value, str):
        result = _expression(value)
    else:
        raise ValueError(f"expected a number, got {type(value).__name__} {shown(value)}")
    if not math.isfinite(result):
        raise ValueError(f"{shown(value)} is not finite")
    if abs(result) > MAX_MAGNITUDE:
        raise ValueError(_too_large(value))
    return float(result)


def _too_large(value: Any) -> str:
    return (
        f"{shown(value)} is beyond the limit of {MAX_MAGNITUDE:.0e} in magnitude that every "
        "number of a scenario has"
    )


@dataclass(frozen=True)
class Range:
    """A number in [low, high] (``low_open``/``high_open``: that end excluded), read by
    :func:`number`; called on a value, the float, or ValueError saying the range."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False

    def describe(self) -> str:
        parts = []
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {self.low:g}")
        if self.high is not None:
            parts.append(f"{'<' if self.high_open else '<='} {self.high:g}")
        return " and ".join(parts) or "finite"

    def __call__(self, value: Any) -> float:
        x = number(value)
        low, high = self.low, self.high
        below = low is not None and (x <= low if self.low_open else x < low)
        above = high is not None and (x >= high if self.high_open else x > high)
        if below or above:
            raise ValueError(_out_of_range(self, x))
        return x


def _out_of_range(r: Range, x: float) -> str:
    if r == POSITIVE:
        return f"must be positive, got {x:g}"
    if r == NON_NEGATIVE:
        return f"must not be negative, got {x:g}"
    if r == PROBABILITY:
        return f"must be a probability from 0 up to (not including) 1, got {x:g}"
    return f"must be {r.describe()}, got {x:g}"


@dataclass(frozen=True)
class Whole:
    """A whole number from ``low`` to ``high`` (both included, both required: a whole
    number of a scenario sizes something); called on a value, the int, or ValueError."""

    low: int
    high: int

    def __call__(self, value: Any) -> int:
        bound = f"must be a whole number from {self.low} to {self.high}, got {shown(value)}"
        if isinstance(value, int) and not isinstance(value, bool):  # exact, whatever its size
            if not self.low <= value <= self.high:
                raise ValueError(bound)
            return value
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(bound)
        x = value if isinstance(value, float) else number(value)  # finite: int(x) is defined
        if x != int(x) or not self.low <= x <= self.high:
            raise ValueError(bound)
        return int(x)


POSITIVE = Range(low=0.0, low_open=True)
NON_NEGATIVE = Range(low=0.0)
PROBABILITY = Range(low=0.0, high=1.0, high_open=True)


def steps_problem(steps: float, dt: float) -> tuple[str, str] | None:
    """Why ``steps`` = duration / dt steps cannot run: (what is wrong, the fix), or None
    (at least 1, at most MAX_STEPS, whole)."""
    if steps > MAX_STEPS:
        return (
            f"is {steps:.3g} steps of dt={dt}, more than the limit of {MAX_STEPS:.0e} "
            "(the reference run makes about 10^4 steps/s, a distributed run 10^2-10^3).",
            "shorten the run or raise dt",
        )
    if round(steps) < 1:
        return (
            f"is {steps:.3g} steps of dt={dt}: the run would make no step.",
            "make time.duration at least time.dt",
        )
    if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        return (
            f"is not a whole number of steps of dt={dt} ({steps:.6g} steps).",
            "make duration a multiple of dt",
        )
    return None
