"""Virtual participants: operator presets whose parameters are drawn from cited distributions
(docs/design.md §8, ``phast eval --participants M``).

The distributions are in a parameter file (the shipped ``phast/data/participants.toml``,
:data:`PARTICIPANTS_FILE`): for each preset (and ``all``), each parameter of
:class:`~phast.inputs.presets.OperatorPreset` that varies between people, a distribution and
its ``source``. :func:`load_distributions` reads and checks it (every entry must cite a
source); :func:`draw_participants` draws participant ``0..M-1`` of a preset. Participant ``i``
of preset ``P`` depends on the sweep's seed, ``P`` and ``i`` only (its own
:class:`numpy.random.SeedSequence`), so every controller meets the same participants, and
``M`` participants are a prefix of ``M + 1``.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from phast.inputs.presets import OperatorPreset

PARTICIPANTS_FILE = "participants.toml"
"""The shipped parameter file, in ``phast/data``."""
_STREAM = 0x9A27


class ParticipantError(ValueError):
    """A parameter file that breaks a rule (an unknown parameter, a distribution without a
    source, a malformed distribution)."""


@dataclass(frozen=True)
class ParameterDistribution:
    """One parameter's distribution (``kind``: fixed, uniform, lognormal, normal, tuple)."""

    kind: str
    args: Mapping[str, float]
    items: tuple[ParameterDistribution, ...] = ()
    source: str = ""

    def draw(self, rng: np.random.Generator) -> Any:
        a = self.args
        if self.kind == "fixed":
            return float(a["value"])
        if self.kind == "uniform":
            return float(rng.uniform(a["low"], a["high"]))
        if self.kind == "lognormal":
            return float(a["median"] * math.exp(a["sigma"] * rng.standard_normal()))
        if self.kind == "normal":
            x = a["mean"] + a["sd"] * rng.standard_normal()
            return float(min(max(x, a.get("low", -math.inf)), a.get("high", math.inf)))
        return tuple(d.draw(rng) for d in self.items)


_ARGS = {"fixed": {"value"}, "uniform": {"low", "high"}, "lognormal": {"median", "sigma"},
         "normal": {"mean", "sd"}}
_FIELDS = {f.name: f for f in dataclasses.fields(OperatorPreset)}
_NOT_DRAWN = {"name", "description", "plan"}


def _distribution(where: str, t: Any, top: bool) -> ParameterDistribution:
    if not isinstance(t, dict):
        raise ParticipantError(f"{where}: not a table")
    kind = t.get("dist")
    source = str(t.get("source", ""))
    if top and not source.strip():
        raise ParticipantError(f"{where}: no source (every distribution cites where its "
                               "numbers come from)")
    if kind == "tuple":
        items = t.get("items")
        if not isinstance(items, list) or not items:
            raise ParticipantError(f"{where}: a tuple needs a list of items")
        return ParameterDistribution("tuple", {}, tuple(_distribution(f"{where}.items[{i}]", it, False)
                                               for i, it in enumerate(items)), source)
    if kind not in _ARGS:
        raise ParticipantError(f"{where}: unknown distribution {kind!r} (fixed, uniform, "
                               "lognormal, normal, tuple)")
    missing = _ARGS[kind] - set(t)
    if missing:
        raise ParticipantError(f"{where}: {kind} needs {', '.join(sorted(missing))}")
    args: dict[str, float] = {}
    for key in _ARGS[kind] | ({"low", "high"} & set(t)):
        value = t[key]
        if not isinstance(value, int | float) or not math.isfinite(value):
            raise ParticipantError(f"{where}: {key} must be a finite number")
        args[key] = float(value)
    if kind == "uniform" and args["low"] > args["high"]:
        raise ParticipantError(f"{where}: low > high")
    if kind in ("lognormal",) and (args["median"] <= 0.0 or args["sigma"] < 0.0):
        raise ParticipantError(f"{where}: a lognormal needs median > 0 and sigma >= 0")
    return ParameterDistribution(str(kind), args, (), source)


def load_distributions(path: str | Path | None = None) -> dict[str, dict[str, ParameterDistribution]]:
    """The parameter file's distributions, by preset (``all`` for every preset) and parameter;
    raises :class:`ParticipantError` naming the file and the entry."""
    if path is None:
        text = resources.files("phast.data").joinpath(PARTICIPANTS_FILE).read_text(
            encoding="utf-8")
        where = PARTICIPANTS_FILE
    else:
        where = str(path)
        try:
            text = Path(path).read_text(encoding="utf-8")
        except OSError as exc:
            raise ParticipantError(f"{where}: cannot read it ({exc})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParticipantError(f"{where}: not TOML ({exc})") from None
    out: dict[str, dict[str, ParameterDistribution]] = {}
    for group, table in data.items():
        if group == "version":
            continue
        if not isinstance(table, dict):
            raise ParticipantError(f"{where}: {group!r} is not a table of parameters")
        params: dict[str, ParameterDistribution] = {}
        for name, t in table.items():
            if name not in _FIELDS or name in _NOT_DRAWN:
                raise ParticipantError(f"{where}: [{group}.{name}] is no parameter of an "
                                       f"operator preset")
            params[name] = _distribution(f"{where}: [{group}.{name}]", t, True)
        out[group] = params
    return out


def participant_rng(seed: int, preset: str, index: int) -> np.random.Generator:
    """The random stream of participant ``index`` of ``preset`` in a sweep with ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(
        [int(seed) & 0xFFFFFFFF, _STREAM, zlib.crc32(preset.encode()), int(index)]))


def participant_name(preset: str, index: int) -> str:
    """How participant ``index`` of ``preset`` is named in results (``bci-03``)."""
    return f"{preset}-{index:02d}"


def draw_participant(base: OperatorPreset, index: int, seed: int,
                     distributions: Mapping[str, Mapping[str, ParameterDistribution]] | None = None,
                     ) -> OperatorPreset:
    """Participant ``index`` of ``base``: the preset with the ``all`` and the preset's own
    distributions drawn (the preset's own win), in the file's order."""
    dists = load_distributions() if distributions is None else distributions
    rng = participant_rng(seed, base.name, index)
    chosen = {**dists.get("all", {}), **dists.get(base.name, {})}
    values: dict[str, Any] = {}
    for name, dist in chosen.items():
        value = dist.draw(rng)
        if isinstance(getattr(base, name), tuple) and not isinstance(value, tuple):
            raise ParticipantError(f"[{base.name}.{name}] must be a tuple")
        values[name] = value
    return dataclasses.replace(
        base, description=f"virtual participant {index} drawn around '{base.name}'", **values)


def draw_participants(base: OperatorPreset, count: int, seed: int,
                      distributions: Mapping[str, Mapping[str, ParameterDistribution]] | None = None,
                      ) -> list[OperatorPreset]:
    """Participants ``0..count-1`` of ``base`` (see :func:`draw_participant`)."""
    dists = load_distributions() if distributions is None else distributions
    return [draw_participant(base, i, seed, dists) for i in range(count)]


def participant_table(p: OperatorPreset) -> dict[str, Any]:
    """A participant's drawn parameters as plain data (for the study's report)."""
    return {f.name: getattr(p, f.name) for f in dataclasses.fields(p)
            if f.name not in _NOT_DRAWN}
