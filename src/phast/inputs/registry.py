"""The input sources by name: operator presets (``--operator``) and source kinds (``--input``).

:data:`PRESETS` holds the simulated operators' presets (defined with them in
:mod:`phast.inputs.presets`): add one with
``PRESETS.add("mine", OperatorPreset("mine", "...", reaction_s=0.4))``. :data:`SOURCES` holds
the kinds of ``--input KIND:ARGUMENT`` specs, each a factory ``(argument) -> InputSource``:
built in, named lazily, ``replay`` (a CSV or MCAP file, :mod:`phast.inputs.replay`) and
``browser`` (a page of the studio, :mod:`phast.inputs.browser`) and ``ros2-joy``
(``sensor_msgs/Joy`` from a ROS 2 topic, :mod:`phast.interop.ros2.joy`); add a kind with
``SOURCES.add("mydevice", "mypackage.device:open_source")``. Every device kind of
:data:`phast.devices.DEVICES` is an input kind too (``gamepad:0``, ``keyboard``,
``spacemouse``: a person's device, :class:`phast.devices.source.DeviceSource`).
:func:`make_source` turns a preset, a preset's name or a spec into a source.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from phast.catalog import Catalog, EntryUnavailable, UnknownName
from phast.inputs.base import SourceError
from phast.inputs.presets import PRESETS, OperatorPreset

if TYPE_CHECKING:
    from phast.inputs.base import InputSource

SOURCES: Catalog[Callable[[str], InputSource]] = Catalog("input source", {
    "replay": "phast.inputs.replay:ReplaySource.from_spec",
    "browser": "phast.inputs.browser:BrowserInput.from_spec",
    "ros2-joy": "phast.interop.ros2.joy:JoySource.from_spec",
})
"""Input kind → factory of a source from the spec's argument (``replay:FILE.csv``,
``browser:NAME``; ``ros2-joy`` or ``ros2-joy:/spacenav/joy``, ``sensor_msgs/Joy`` over ROS 2)."""


def input_kinds() -> list[str]:
    """Every ``--input`` kind: the sources' and the devices'."""
    from phast.devices.registry import DEVICES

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
    from phast.devices.registry import DEVICES

    if kind in DEVICES:
        from phast.devices.source import open_source

        return open_source(spec)
    if sep:
        raise SourceError(str(UnknownName("input source", kind, input_kinds(),
                                          SOURCES.suggest(kind) or DEVICES.suggest(kind))))
    raise SourceError(str(UnknownName("operator preset", spec, PRESETS.names(),
                                      PRESETS.suggest(spec))))
