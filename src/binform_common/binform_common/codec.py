"""Typed values <-> a node's ROS parameters (flat dotted names): one codec for every node.

A node's parameters are described once, as a tree of small codecs: scalars and lists of
them, matrices (:func:`~binform_common.parameters.put_matrix`), records (a dataclass's fields
under their parameter names), optional parts (present or absent as a whole), tagged unions
(a kind parameter picks the type), columns (a tuple of records as one list per field: one
entry per edge) and numbered records (``agent_1.``, ``agent_2.``, ...). :meth:`Codec.encode`
writes a value's parameters, :meth:`Codec.decode` reads them back, refusing a missing
parameter or one outside its domain by name (:class:`ParameterError`). Floats round-trip
exactly (ROS-free).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Generic, TypeVar

from binform_common.parameters import Array, Flat, ParameterError, get_matrix, put_matrix

T = TypeVar("T")
Check = Callable[[Any], "str | None"]  # why a decoded value is refused, or None


def join(prefix: str, name: str) -> str:
    """A parameter's dotted name below ``prefix``."""
    return f"{prefix}.{name}" if prefix and name else prefix or name


def need(params: Flat, name: str) -> Any:
    """The parameter ``name``; ParameterError if it is missing."""
    if name not in params:
        raise ParameterError(f"parameter {name!r} is missing")
    return params[name]


class Codec(Generic[T]):
    """How one value travels as parameters at (and below) a name."""

    def encode(self, value: T, out: Flat, name: str) -> None:
        raise NotImplementedError

    def decode(self, params: Flat, name: str) -> T:
        raise NotImplementedError

    def to_parameters(self, value: T) -> Flat:
        out: Flat = {}
        self.encode(value, out, "")
        return out

    def from_parameters(self, params: Flat) -> T:
        return self.decode(params, "")


class Scalar(Codec[Any]):
    """An int, float, str or bool parameter, with an optional domain check."""

    def __init__(self, kind: type, check: Check | None = None, default: Any = None) -> None:
        self.kind, self.check, self.default = kind, check, default

    def _value(self, name: str, raw: Any) -> Any:
        ok = isinstance(raw, self.kind) and not (self.kind is not bool and isinstance(raw, bool))
        if self.kind is float and isinstance(raw, int) and not isinstance(raw, bool):
            raw, ok = float(raw), True
        if not ok:
            raise ParameterError(f"parameter {name!r} = {raw!r}: give a {self.kind.__name__}")
        problem = self.check(raw) if self.check is not None else None
        if problem is not None:
            raise ParameterError(f"parameter {name!r} = {raw!r}: {problem}")
        return raw

    def encode(self, value: Any, out: Flat, name: str) -> None:
        out[name] = self.kind(value)

    def decode(self, params: Flat, name: str) -> Any:
        if name not in params and self.default is not None:
            return self.default
        return self._value(name, need(params, name))


def choice(options: Sequence[str]) -> Scalar:
    """A str parameter that is one of ``options``."""
    return Scalar(str, lambda v: None if v in options else f"use one of {', '.join(options)}")


def finite_float(check: Check | None = None) -> Scalar:
    """A float parameter that is finite (and passes ``check``)."""

    def finite(v: float) -> str | None:
        return "give a finite number" if not math.isfinite(v) else (check and check(v))

    return Scalar(float, finite)


class List(Codec[tuple[Any, ...]]):
    """A list parameter of scalars, decoded as a tuple."""

    def __init__(self, item: Scalar) -> None:
        self.item = item

    def encode(self, value: Sequence[Any], out: Flat, name: str) -> None:
        out[name] = [self.item.kind(v) for v in value]

    def decode(self, params: Flat, name: str) -> tuple[Any, ...]:
        raw = need(params, name)
        if isinstance(raw, (str, bytes)) or not isinstance(raw, Sequence):  # rclpy: array.array
            raise ParameterError(f"parameter {name!r} = {raw!r}: give a list")
        return tuple(self.item._value(f"{name}[{i}]", v) for i, v in enumerate(raw))


class Matrix(Codec[Array]):
    """A vector or matrix: row-major doubles at ``name`` and its shape at ``name_shape``."""

    def encode(self, value: Array, out: Flat, name: str) -> None:
        put_matrix(out, name, value)

    def decode(self, params: Flat, name: str) -> Array:
        need(params, name), need(params, f"{name}_shape")
        try:
            return get_matrix(params, name)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"parameter {name!r} and its shape disagree: {exc}") from exc


class Record(Codec[T]):
    """A dataclass (or any type made from keywords): each field under its parameter name,
    ``fields`` = {attribute: (parameter name, codec)}; ``written`` adds parameters computed
    from the value that decoding does not read (e.g. a count), ``check`` refuses a decoded
    value (why, or None)."""

    def __init__(
        self,
        make: Callable[..., T],
        fields: Mapping[str, tuple[str, Codec[Any]]],
        written: Mapping[str, tuple[Callable[[T], Any], Codec[Any]]] | None = None,
        check: Callable[[T], str | None] | None = None,
    ) -> None:
        self.make, self.fields, self.written, self.check = make, fields, written or {}, check

    def encode(self, value: T, out: Flat, name: str) -> None:
        for param, (get, codec) in self.written.items():
            codec.encode(get(value), out, join(name, param))
        for attribute, (param, codec) in self.fields.items():
            codec.encode(getattr(value, attribute), out, join(name, param))

    def decode(self, params: Flat, name: str) -> T:
        value = self.make(
            **{
                attribute: codec.decode(params, join(name, param))
                for attribute, (param, codec) in self.fields.items()
            }
        )
        problem = self.check(value) if self.check is not None else None
        if problem is not None:
            raise ParameterError(f"{name}: {problem}" if name else problem)
        return value


class IfPresent(Codec["T | None"]):
    """A part that is there as a whole or not at all (None): present when ``marker`` (a
    parameter below the name) is."""

    def __init__(self, codec: Codec[T], marker: str) -> None:
        self.codec, self.marker = codec, marker

    def encode(self, value: T | None, out: Flat, name: str) -> None:
        if value is not None:
            self.codec.encode(value, out, name)

    def decode(self, params: Flat, name: str) -> T | None:
        if join(name, self.marker) not in params:
            return None
        return self.codec.decode(params, name)


class Tagged(Codec[Any]):
    """A union: the parameter ``tag`` (below the name) names the type, ``kinds`` =
    {tag value: (type, codec)}; each type's parameters below the same name."""

    def __init__(self, tag: str, kinds: Mapping[str, tuple[type, Codec[Any]]]) -> None:
        self.tag, self.kinds = tag, kinds

    def encode(self, value: Any, out: Flat, name: str) -> None:
        for kind, (cls, codec) in self.kinds.items():
            if type(value) is cls:
                out[join(name, self.tag)] = kind
                codec.encode(value, out, name)
                return
        raise TypeError(f"{join(name, self.tag)}: no kind for {type(value).__name__}")

    def decode(self, params: Flat, name: str) -> Any:
        tag = join(name, self.tag)
        kind = need(params, tag)
        if kind not in self.kinds:
            raise ParameterError(f"{tag} is {kind!r}; expected one of {', '.join(self.kinds)}")
        return self.kinds[kind][1].decode(params, name)


class Columns(Codec[tuple[Any, ...]]):
    """A tuple of records as one list parameter per field (entry j: record j); a field may
    span several columns (a pair: ``(("delay_min", "delay_max"), item)``). ``empty``: the
    empty tuple writes nothing and is what no columns decode to."""

    def __init__(
        self,
        make: Callable[..., Any],
        fields: Mapping[str, tuple[str | tuple[str, ...], Scalar]],
        empty: bool = False,
    ) -> None:
        self.make, self.fields, self.empty = make, fields, empty

    def _names(self) -> list[tuple[str, str | tuple[str, ...], Scalar]]:
        return [(attribute, params, item) for attribute, (params, item) in self.fields.items()]

    def encode(self, value: Sequence[Any], out: Flat, name: str) -> None:
        if self.empty and not value:
            return
        for attribute, params, item in self._names():
            values = [getattr(v, attribute) for v in value]
            if isinstance(params, str):
                List(item).encode(values, out, join(name, params))
            else:
                for j, param in enumerate(params):
                    List(item).encode([v[j] for v in values], out, join(name, param))

    def decode(self, params: Flat, name: str) -> tuple[Any, ...]:
        first = self._names()[0][1]
        if self.empty and join(name, first if isinstance(first, str) else first[0]) not in params:
            return ()
        columns: dict[str, list[Any]] = {}
        for attribute, names, item in self._names():
            if isinstance(names, str):
                columns[attribute] = list(List(item).decode(params, join(name, names)))
            else:
                parts = [List(item).decode(params, join(name, n)) for n in names]
                _same_length(name, dict(zip(names, parts)))
                columns[attribute] = list(zip(*parts))
        _same_length(name, columns)
        count = len(next(iter(columns.values()), []))
        return tuple(self.make(**{a: c[j] for a, c in columns.items()}) for j in range(count))


def _same_length(name: str, columns: Mapping[str, Sequence[Any]]) -> None:
    lengths = {key: len(values) for key, values in columns.items()}
    if len(set(lengths.values())) > 1:
        listed = ", ".join(f"{join(name, k)} {n}" for k, n in lengths.items())
        raise ParameterError(f"the columns of {name or 'parameters'} differ in length: {listed}")


class Numbered(Codec[tuple[Any, ...]]):
    """A tuple of values, value i (1-based) below ``pattern.format(i)`` (``agent_{}``), as
    many as the parameter ``count`` says."""

    def __init__(self, pattern: str, codec: Codec[Any], count: str) -> None:
        self.pattern, self.codec, self.count = pattern, codec, count

    def encode(self, value: Sequence[Any], out: Flat, name: str) -> None:
        for i, v in enumerate(value, start=1):
            self.codec.encode(v, out, join(name, self.pattern.format(i)))

    def decode(self, params: Flat, name: str) -> tuple[Any, ...]:
        n = Scalar(int, lambda v: None if v >= 0 else "give a count >= 0").decode(
            params, self.count
        )
        return tuple(
            self.codec.decode(params, join(name, self.pattern.format(i))) for i in range(1, n + 1)
        )


INT, FLOAT, STR, BOOL = Scalar(int), Scalar(float), Scalar(str), Scalar(bool)
