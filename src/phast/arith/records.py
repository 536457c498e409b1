"""Named records: the state a component's arithmetic reads and writes, in two representations.

A :class:`RecordType` is a list of fields (name, kind, shape, default). It gives

* a numpy structured dtype (:attr:`RecordType.dtype`): the batch engine keeps one row per
  trial, and its compiled kernels see a row as a numba record, fields by attribute;
* a Python class with the same attributes (:attr:`RecordType.py`, made by
  :meth:`RecordType.new`): the reference engine's components own one each, and plain Python
  reads and writes it. Scalars are Python floats and ints, array fields are Python lists
  (element access costs tens of nanoseconds, a numpy element ten times that).

The arithmetic (:mod:`phast.arith`) is written once against the field names, so the same
function runs on either: the field names are the state contract (docs/design.md §17), and
nothing outside a component reads any other attribute of its owner. A batch row that holds
several components' fields is a :func:`merged` type; :meth:`RecordType.put` and
:meth:`RecordType.take` copy a component's fields between its Python record and a row.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

F8 = "f8"
I8 = "i8"


class RecordError(ValueError):
    """A record type that is not well formed (a field twice with different kinds)."""


@dataclass(frozen=True)
class Field:
    """One field: ``kind`` ``"f8"`` (float) or ``"i8"`` (integer, also flags), ``shape`` ``()``
    for a scalar or ``(n,)`` / ``(n, m)`` for an array, and the value it starts with."""

    name: str
    kind: str = F8
    shape: tuple[int, ...] = ()
    default: float | int = 0

    def start(self) -> Any:
        """The field's start value for a Python record."""
        value: float | int = float(self.default) if self.kind == F8 else int(self.default)
        if not self.shape:
            return value
        if len(self.shape) == 1:
            return [value] * self.shape[0]
        return [[value] * self.shape[1] for _ in range(self.shape[0])]


def field(name: str, kind: str = F8, shape: int | tuple[int, ...] = (),
          default: float | int = 0) -> Field:
    """A :class:`Field` (``shape`` an int for a vector)."""
    return Field(name, kind, (shape,) if isinstance(shape, int) else tuple(shape), default)


def fields(*specs: tuple[Any, ...]) -> list[Field]:
    """Fields from ``(name, kind)`` or ``(name, kind, shape)`` tuples (numpy's own form)."""
    return [field(*spec) for spec in specs]


class PyRecord:
    """Base of the Python record classes (one per :class:`RecordType`)."""

    __slots__ = ()
    TYPE: RecordType

    def __repr__(self) -> str:
        values = ", ".join(f"{f.name}={getattr(self, f.name)!r}" for f in self.TYPE.fields)
        return f"{self.TYPE.name}({values})"

    def as_dict(self) -> dict[str, Any]:
        return {f.name: _copy(getattr(self, f.name)) for f in self.TYPE.fields}

    def copy(self) -> PyRecord:
        out = self.TYPE.new()
        for f in self.TYPE.fields:
            setattr(out, f.name, _copy(getattr(self, f.name)))
        return out


def _get(rec: Any, name: str) -> Any:
    return getattr(rec, name) if isinstance(rec, PyRecord) else rec[name]


def _copy(value: Any) -> Any:
    if isinstance(value, list):
        return [_copy(v) for v in value]
    return value


class RecordType:
    """A named record's fields, its numpy dtype and its Python class (module docstring)."""

    def __init__(self, name: str, fields: Iterable[Field], doc: str = "") -> None:
        self.name = name
        self.fields: tuple[Field, ...] = tuple(fields)
        self.doc = doc
        names = [f.name for f in self.fields]
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise RecordError(f"record {name}: field {', '.join(dup)} given twice")
        self.dtype = np.dtype([(f.name, f.kind, f.shape) if f.shape else (f.name, f.kind)
                               for f in self.fields], align=True)
        self.py: type[PyRecord] = type(name, (PyRecord,), {
            "__slots__": tuple(names), "__doc__": doc or f"A {name} record.",
            "TYPE": self})
        self._names = tuple(names)
        self.hooks: Any = None
        """What a task's state type's hooks are (:func:`phast.arith.tasks.implement_hooks`)."""

    @property
    def names(self) -> tuple[str, ...]:
        return self._names

    def has(self, name: str) -> bool:
        return name in self._names

    def new(self, **values: Any) -> Any:
        """A Python record with every field at its start value, ``values`` set."""
        rec = self.py()
        for f in self.fields:
            setattr(rec, f.name, f.start())
        for key, value in values.items():
            if key not in self._names:
                raise RecordError(f"record {self.name} has no field {key!r}")
            setattr(rec, key, _copy(value))
        return rec

    def zeros(self, n: int | tuple[int, ...]) -> np.ndarray:
        """``n`` rows (or an array of that shape), every field at its start value."""
        rows = np.zeros(n, self.dtype)
        for f in self.fields:
            if f.default:
                rows[f.name] = f.default
        return rows

    def put(self, rec: Any, row: Any) -> None:
        """Copy this type's fields from the record ``rec`` into ``row``: a row of any dtype
        holding them (e.g. a :func:`merged` one), or a Python record of any type holding
        them."""
        if isinstance(row, PyRecord):
            for name in self._names:
                setattr(row, name, _copy(_get(rec, name)))
            return
        for name in self._names:
            row[name] = _get(rec, name)

    def take(self, row: Any, rec: Any) -> None:
        """Copy this type's fields from ``row`` (a numpy row or a Python record) into the
        Python record ``rec``."""
        if isinstance(row, PyRecord):
            self.put(row, rec)
            return
        for f in self.fields:
            value = row[f.name]
            if f.shape:
                setattr(rec, f.name, np.asarray(value).tolist())
            elif f.kind == F8:
                setattr(rec, f.name, float(value))
            else:
                setattr(rec, f.name, int(value))

    def __repr__(self) -> str:
        return f"RecordType({self.name!r}, {len(self.fields)} fields)"


def merged(name: str, *types: RecordType | Sequence[Field], doc: str = "") -> RecordType:
    """A record holding the fields of every one of ``types`` (record types or field lists),
    each once: a field that two of them declare must be the same field."""
    out: dict[str, Field] = {}
    for t in types:
        for f in (t.fields if isinstance(t, RecordType) else t):
            seen = out.get(f.name)
            if seen is not None and (seen.kind, seen.shape) != (f.kind, f.shape):
                raise RecordError(f"record {name}: field {f.name!r} is {seen.kind}{seen.shape} "
                                  f"in one part and {f.kind}{f.shape} in another")
            out.setdefault(f.name, f)
    return RecordType(name, out.values(), doc)


def record_from(rtype: RecordType, values: Mapping[str, Any]) -> Any:
    """A Python record of ``rtype`` with the fields ``values`` names (others at their start)."""
    return rtype.new(**{k: v for k, v in values.items() if rtype.has(k)})


INF = math.inf
"""For fields that start at infinity (smallest-so-far values)."""
