"""Features of the world that conditions compare with thresholds, and how people read them.

Every :class:`~phast.palette.base.ThresholdCondition` names one feature instance through
:meth:`~phast.palette.base.ThresholdCondition.feature_key` (``distance(bottle,cup)``,
``tilt(bottle)``) ranging over the declared ``DOMAIN``. The analysis treats distinct features
as independent coordinates of the state space; a distance is the same feature whichever
object is named first.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field

from phast.analysis.intervals import Box, Interval
from phast.palette.base import OPS, ThresholdCondition

SYMMETRIC_FEATURES = frozenset({"distance"})
"""Features whose value does not depend on the order of the objects named."""

_SYMBOLS = {"lt": "<", "le": "≤", "gt": ">", "ge": "≥"}


def feature_id(name: str, objects: Sequence[str]) -> str:
    """Identity of a feature instance: the order of objects is irrelevant for symmetric ones."""
    objs = sorted(objects) if name in SYMMETRIC_FEATURES else list(objects)
    return f"{name}({','.join(objs)})"


def is_self_distance(name: str, objects: Sequence[str]) -> bool:
    """Whether ``name(objects)`` is the distance of an object to itself: the constant 0."""
    objs = list(objects)
    return name == "distance" and len(objs) == 2 and objs[0] == objs[1]


def condition_feature_id(cond: ThresholdCondition) -> str:
    if cond.FEATURE in SYMMETRIC_FEATURES:
        return feature_id(cond.FEATURE, cond.objects())
    return cond.feature_key()


def is_threshold(cond: object) -> bool:
    """Whether the analysis reasons about ``cond`` exactly (a declared scalar feature)."""
    return isinstance(cond, ThresholdCondition) and bool(cond.FEATURE)


@dataclass
class Feature:
    """One coordinate of the state space."""

    id: str
    key: str  # as the first condition naming it spells it, e.g. distance(bottle,cup)
    name: str  # distance, tilt ...
    unit: str
    domain: Interval
    objects: tuple[str, ...]
    thresholds: list[float] = field(default_factory=list)
    conditions: int = 0  # how many conditions compare it
    source: str = "condition"  # or "scan": only a SCAN's reach refers to it

    @property
    def constant(self) -> bool:
        """Whether the feature has one value only (an object's distance to itself)."""
        return self.domain.is_point

    @property
    def scale(self) -> float:
        """Typical magnitude, for choosing witnesses beyond the last threshold."""
        finite = [abs(t) for t in self.thresholds if math.isfinite(t) and t != 0.0]
        return max(finite) if finite else 1.0

    @property
    def unit_text(self) -> str:
        return "°" if self.unit == "deg" else (f" {self.unit}" if self.unit else "")

    def domain_text(self) -> str:
        """``[0, ∞) m``, ``[0, 180]°``."""
        d = self.domain
        lo = "-∞" if not d.bounded_below else f"{d.lo:g}"
        hi = "∞" if not d.bounded_above else f"{d.hi:g}"
        return (f"{'[' if d.lo_closed else '('}{lo}, {hi}{']' if d.hi_closed else ')'}"
                f"{self.unit_text}")

    def label(self) -> str:
        """Axis label: ``distance(bottle,cup) [m]``."""
        return f"{self.key} [{self.unit}]" if self.unit else self.key

    def fmt(self, x: float) -> str:
        """A value as people read it: metres with two decimals, degrees whole where exact."""
        if math.isinf(x):
            return "∞" if x > 0 else "-∞"
        digits = 2 if self.unit == "m" else 0
        while digits < 6:
            text = f"{x:.{digits}f}"
            if float(text) == x:
                return text
            digits += 1
        return f"{x:.6g}"

    def rounded(self, x: float) -> float:
        """``x`` rounded as a person would read a measured value (cm, whole degrees)."""
        if not math.isfinite(x):
            return x
        if self.unit == "m":
            return round(x, 2)
        if self.unit == "deg":
            return float(round(x))
        return float(f"{x:.3g}")

    def value_text(self, x: float) -> str:
        return f"{self.fmt(x)}{self.unit_text}"

    def phrase(self, x: float) -> tuple[str | None, str]:
        """``(subject, words)`` for a state with this feature at ``x``.

        ``distance(bottle,cup) = 0.7`` → ``("bottle", "0.70 m from the cup")``;
        ``tilt(bottle) = 45`` → ``("bottle", "tilted 45°")``.
        """
        if self.name == "distance" and len(self.objects) == 2:
            a, b = self.objects
            if a == b:
                return a, "0 m from itself (always)"
            return a, f"{self.value_text(x)} from the {b}"
        if self.name == "tilt" and len(self.objects) == 1:
            return self.objects[0], f"tilted {self.value_text(x)}"
        if self.name == "progress" and self.objects:
            return self.objects[0], f"{100.0 * x:.0f} % along the {self._inner(1)}"
        if self.name == "clearance" and len(self.objects) == 2:
            return self.objects[0], f"{self.value_text(x)} clear of the {self.objects[1]}"
        if self.name == "confidence":
            return None, f"{self._inner(0)} inferred with probability {x:g}"
        return None, f"{self.key} {self.value_text(x)}"

    def _inner(self, k: int) -> str:
        """The ``k``-th name inside the key's parentheses (a path, a blackboard entry)."""
        inside = self.key[self.key.find("(") + 1:-1].split(",")
        return inside[k] if k < len(inside) else self.key

    def any_phrase(self) -> tuple[str | None, str]:
        if self.name == "distance" and len(self.objects) == 2:
            return self.objects[0], f"at any distance from the {self.objects[1]}"
        if self.name == "tilt" and len(self.objects) == 1:
            return self.objects[0], "at any tilt"
        if self.name == "confidence":
            return None, f"{self._inner(0)} inferred with any probability"
        return None, f"any {self.key}"

    def interval_text(self, iv: Interval) -> str:
        """``distance(bottle,cup) > 0.5 m``, ``0.2 ≤ distance(bottle,cup) ≤ 0.5 m``."""
        u = self.unit_text
        key = self.key
        if iv.empty:
            return f"{key} in no value"
        if iv.is_point:
            return f"{key} = {iv.lo:g}{u}"
        d = self.domain
        lo_free = iv.lo == d.lo and iv.lo_closed == d.lo_closed
        hi_free = iv.hi == d.hi and iv.hi_closed == d.hi_closed
        lo_op = "≤" if iv.lo_closed else "<"
        hi_op = "≤" if iv.hi_closed else "<"
        if lo_free and hi_free:
            return f"any {key}"
        if lo_free:
            return f"{key} {hi_op} {iv.hi:g}{u}"
        if hi_free:
            return f"{key} {'≥' if iv.lo_closed else '>'} {iv.lo:g}{u}"
        return f"{iv.lo:g} {lo_op} {key} {hi_op} {iv.hi:g}{u}"

    def to_json(self) -> dict[str, object]:
        return {"key": self.key, "feature": self.name, "unit": self.unit,
                "objects": list(self.objects), "domain": self.domain.to_json(),
                "source": self.source}


def condition_text(cond: ThresholdCondition) -> str:
    """``tilt(bottle) > 30°``: the condition as a comparison of its feature."""
    unit = "°" if cond.UNIT == "deg" else (f" {cond.UNIT}" if cond.UNIT else "")
    return f"{cond.feature_key()} {_SYMBOLS.get(cond.op, OPS.get(cond.op, cond.op))} " \
           f"{cond.value:g}{unit}"


class FeatureSpace:
    """The features a tree's conditions (and its SCANs' reach) refer to, in a fixed order."""

    def __init__(self, features: Iterable[Feature] = ()) -> None:
        self.features: list[Feature] = list(features)
        self._index = {f.id: i for i, f in enumerate(self.features)}

    def __len__(self) -> int:
        return len(self.features)

    def __iter__(self) -> Iterator[Feature]:
        return iter(self.features)

    def __getitem__(self, i: int) -> Feature:
        return self.features[i]

    def index(self, fid: str) -> int:
        return self._index[fid]

    def get(self, fid: str) -> Feature | None:
        i = self._index.get(fid)
        return None if i is None else self.features[i]

    def add(self, feature: Feature) -> Feature:
        if feature.id in self._index:
            return self.features[self._index[feature.id]]
        self._index[feature.id] = len(self.features)
        self.features.append(feature)
        return feature

    def add_condition(self, cond: ThresholdCondition) -> Feature:
        fid = condition_feature_id(cond)
        feature = self.get(fid)
        if feature is None:
            lo, hi = cond.DOMAIN
            domain = Interval(float(lo), float(hi), math.isfinite(lo), math.isfinite(hi))
            if is_self_distance(cond.FEATURE, cond.objects()):
                domain = Interval.point(0.0)
            feature = self.add(Feature(fid, cond.feature_key(), cond.FEATURE, cond.UNIT, domain,
                                       tuple(cond.objects())))
        feature.conditions += 1
        if cond.value not in feature.thresholds:
            feature.thresholds.append(cond.value)
            feature.thresholds.sort()
        return feature

    def domain(self) -> Box:
        return tuple(f.domain for f in self.features)

    def interval_of(self, cond: ThresholdCondition) -> tuple[int, Interval]:
        """The feature index and the set of feature values where ``cond`` holds (in domain)."""
        i = self.index(condition_feature_id(cond))
        return i, Interval.from_op(cond.op, cond.value).intersect(self.features[i].domain)

    # --- words -------------------------------------------------------------------------
    def box_text(self, box: Box) -> str:
        """The constrained features of ``box``: ``distance(bottle,cup) > 0.5 m and ...``."""
        parts = [f.interval_text(iv) for f, iv in zip(self.features, box, strict=True)
                 if iv != f.domain]
        return " and ".join(parts) if parts else "everywhere"

    def state_text(self, point: Mapping[int, float] | Sequence[float | None],
                   free: Iterable[int] = ()) -> str:
        """``bottle 0.70 m from the cup, tilted 45°``: a state as a person pictures it.

        ``point`` gives a value per feature index (``None`` for features to leave out);
        features in ``free`` are shown as "at any ...".
        """
        values = dict(point) if isinstance(point, Mapping) else dict(enumerate(point))
        free = set(free)
        pieces: list[tuple[str | None, str]] = []
        for i, f in enumerate(self.features):
            if i in free:
                pieces.append(f.any_phrase())
            elif values.get(i) is not None:
                pieces.append(f.phrase(float(values[i])))  # type: ignore[arg-type]
        # keep what is said of one object together, objects in order of first mention
        first: dict[str | None, int] = {}
        for k, (subject, _) in enumerate(pieces):
            first.setdefault(subject, k)
        pieces.sort(key=lambda piece: first[piece[0]] if piece[0] is not None else len(pieces))
        out: list[str] = []
        last: str | None = None
        for subject, words in pieces:
            if subject is not None and subject != last:
                out.append(f"{subject} {words}")
            else:
                out.append(words)
            last = subject if subject is not None else last
        return ", ".join(out)

    def point_json(self, point: Sequence[float]) -> dict[str, float]:
        return {f.key: float(x) for f, x in zip(self.features, point, strict=True)}

    def box_json(self, box: Box) -> dict[str, object]:
        return {
            "text": self.box_text(box),
            "bounds": {f.key: iv.to_json() for f, iv in zip(self.features, box, strict=True)},
        }
