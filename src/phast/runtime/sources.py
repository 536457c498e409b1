"""Input sources by spec, whatever makes them: operator presets, source kinds, devices.

:func:`make_source` turns a preset, a preset's name or a ``KIND:ARGUMENT`` spec into an input
source; :func:`input_kinds` lists every ``--input`` kind. It is here, above the inputs and the
devices, because it knows both: the simulated operators and source kinds of
:data:`phast.inputs.registry.SOURCES`, and the devices of :data:`phast.devices.DEVICES`.
"""

from __future__ import annotations

from phast.catalog import EntryUnavailable, UnknownName
from phast.devices.registry import DEVICES
from phast.inputs.base import InputSource, SourceError
from phast.inputs.presets import OperatorPreset
from phast.inputs.registry import PRESETS, SOURCES


def input_kinds() -> list[str]:
    """Every ``--input`` kind: the sources' and the devices'."""
    return [*SOURCES.names(), *(d for d in DEVICES.names() if d not in SOURCES)]


def make_source(spec: str | OperatorPreset | InputSource) -> InputSource:
    """A source from a preset, a preset's name, a ``KIND:ARGUMENT`` spec or a ready source.

    Raises :class:`~phast.inputs.base.SourceError` for an unknown name or kind, or a source
    that cannot be opened (a missing file); a file that is there but cannot be used raises its
    kind's own error (:class:`~phast.inputs.replay.ReplayError`).
    """
    from phast.inputs.operators import SimulatedOperator

    if isinstance(spec, OperatorPreset):
        return SimulatedOperator(spec)
    if not isinstance(spec, str):
        return spec
    if spec in PRESETS:
        return SimulatedOperator(PRESETS.get(spec))
    kind, sep, argument = spec.partition(":")
    if kind in SOURCES:
        try:
            factory = SOURCES.get(kind)
        except EntryUnavailable as exc:
            raise SourceError(str(exc)) from None
        return factory(argument)
    if kind in DEVICES:
        from phast.devices.source import open_source

        return open_source(spec)
    if sep:
        raise SourceError(str(UnknownName("input source", kind, input_kinds(),
                                          SOURCES.suggest(kind) or DEVICES.suggest(kind))))
    raise SourceError(str(UnknownName("operator preset", spec, PRESETS.names(),
                                      PRESETS.suggest(spec))))
