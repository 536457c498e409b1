"""Port declarations: the single source of truth for a node type's parameters.

A :class:`Port` is declared once per node type and drives XML validation, the
``TreeNodesModel`` written to files, ``phast check``, the palette shown to authors, and docs.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Literal

PortKind = Literal["object", "objects", "keypoint", "path", "blackboard", "enum", "float", "int",
                   "string"]


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()
"""Marker default: the port must be given."""


class PortValueError(ValueError):
    """A port value that does not parse or is out of range. The message says what is allowed."""


def blackboard_key(value: object) -> str | None:
    """``"goal"`` for a blackboard reference ``"{goal}"`` (BT.CPP's syntax), else ``None``."""
    if isinstance(value, str) and len(value) > 2 and value[0] == "{" and value[-1] == "}":
        return value[1:-1]
    return None


_DOUBLE = re.compile(r"-?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
                     r"|-?(?:inf|infinity|nan)", re.IGNORECASE | re.ASCII)
"""What ``std::from_chars`` reads as a double (BT.CPP 4's ``convertFromString<double>``): an
optional minus, digits with an optional point, an optional exponent; or inf, nan. No plus
sign, no digit separators (``1_0``), no hexadecimal, no spaces."""
_INT = re.compile(r"-?\d+", re.ASCII)
"""What ``std::from_chars`` reads as an integer (``convertFromString<int>``)."""
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
"""BT.CPP's ``int`` ports are 32-bit: values outside are its out-of-bound error."""


def parse_number(text: str, integer: bool = False) -> float | None:
    """``text`` read as BT.CPP 4 reads a ``double`` (or, with ``integer``, an ``int``) port
    value, the whole text; ``None`` if BT.CPP would not read all of it as a number (or an
    integer is outside 32 bits)."""
    if integer:
        if len(text) > 12 or _INT.fullmatch(text) is None:
            return None
        value = int(text)
        return value if INT32_MIN <= value <= INT32_MAX else None
    if len(text) > 1000 or _DOUBLE.fullmatch(text) is None:
        return None
    return float(text)


def _check_key(name: str, text: str) -> str:
    key = blackboard_key(text)
    if key is None or not key.isidentifier():
        raise PortValueError(f"port {name!r} is {text!r}; a blackboard entry is written "
                             "{key}, with a key that is an identifier, e.g. {goal}")
    return text


@dataclass(frozen=True, slots=True)
class Port:
    """One input port of a node type.

    ``kind`` says how a text value is read: ``object`` (the name of a world object, or a
    blackboard entry ``{key}`` holding one, read at tick time), ``objects`` (comma-separated
    object names, read as a tuple), ``keypoint`` (a keypoint of the object named by the port
    ``keypoint_of``), ``path`` (a path of the scene), ``blackboard`` (an entry ``{key}`` the
    node writes: BT.CPP's output port), ``enum`` (one of ``choices``), ``float``/``int`` (a
    number within ``[low, high]``, with ``unit``), or ``string``. ``low_open``/``high_open``
    make a bound exclusive.
    """

    name: str
    kind: PortKind
    description: str
    unit: str = ""
    default: Any = REQUIRED
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] = ()
    keypoint_of: str = ""

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    @property
    def output(self) -> bool:
        """Whether the node writes this port (a BT.CPP output port)."""
        return self.kind == "blackboard"

    @property
    def accepts_reference(self) -> bool:
        """Whether a value may be a blackboard entry ``{key}``."""
        return self.kind in ("object", "blackboard")

    @property
    def btcpp_type(self) -> str:
        """The type name written in a ``TreeNodesModel`` (BT.CPP / Groot2 vocabulary)."""
        return {"float": "double", "int": "int"}.get(self.kind, "std::string")

    def range_text(self) -> str:
        if self.kind == "enum":
            return "one of " + ", ".join(self.choices)
        if self.low is None and self.high is None:
            return ""
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        left = "(" if self.low_open or self.low is None else "["
        right = ")" if self.high_open or self.high is None else "]"
        unit = f" {self.unit}" if self.unit else ""
        return f"{left}{lo}, {hi}{right}{unit}"

    def parse(self, text: str) -> Any:
        """Parse a value given as text (XML attribute). Raises :class:`PortValueError`."""
        text = text.strip()
        if self.kind in ("object", "keypoint", "string", "path"):
            if not text:
                raise PortValueError(f"port {self.name!r} must not be empty")
            if self.kind == "object" and text.startswith("{"):
                return _check_key(self.name, text)
            return text
        if self.kind == "blackboard":
            return _check_key(self.name, text)
        if self.kind == "objects":
            names = tuple(n.strip() for n in text.split(","))
            if not text or not all(names):
                raise PortValueError(f"port {self.name!r} is {text!r}; expected object names "
                                     "separated by commas, e.g. cup_a,cup_b")
            if len(set(names)) != len(names):
                raise PortValueError(f"port {self.name!r} names an object twice: {text!r}")
            return names
        if self.kind == "enum":
            if text not in self.choices:
                raise PortValueError(
                    f"port {self.name!r} is {text!r}; expected one of {', '.join(self.choices)}"
                )
            return text
        value = parse_number(text, self.kind == "int")
        if value is None:
            unit = f" in {self.unit}" if self.unit else ""
            shown = text if len(text) <= 40 else text[:37] + "..."
            raise PortValueError(
                f"port {self.name!r} is {shown!r}, which is not a number; expected a "
                f"{self.kind}{unit}, written as BT.CPP reads it (e.g. "
                f"{'30' if self.kind == 'int' else '0.25 or 1e-3'})"
            )
        return self.check_range(value)

    def check_range(self, value: float) -> float:
        if not math.isfinite(value):
            raise PortValueError(f"port {self.name!r} must be finite, got {value}")
        too_low = self.low is not None and (
            value <= self.low if self.low_open else value < self.low
        )
        too_high = self.high is not None and (
            value >= self.high if self.high_open else value > self.high
        )
        if too_low or too_high:
            raise PortValueError(
                f"port {self.name!r} is {value:g}, outside the allowed range {self.range_text()}"
            )
        return value

    def default_text(self) -> str:
        if self.required:
            return ""
        return value_text(self.default)


def value_text(value: Any) -> str:
    """A port value as it is written in a file: numbers short, name lists comma-separated."""
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple):
        return ",".join(map(str, value))
    return str(value)
