"""The input sources by name: operator presets (``--operator``) and source kinds (``--input``).

:data:`PRESETS` holds the simulated operators' presets (defined with them in
:mod:`phast.inputs.presets`): add one with
``PRESETS.add("mine", OperatorPreset("mine", "...", reaction_s=0.4))``. :data:`SOURCES` holds
the kinds of ``--input KIND:ARGUMENT`` specs, each a factory ``(argument) -> InputSource``:
built in, named lazily, ``replay`` (a CSV or MCAP file, :mod:`phast.inputs.replay`) and
``browser`` (a page of the studio, :mod:`phast.inputs.browser`) and ``ros2-joy``
(``sensor_msgs/Joy`` from a ROS 2 topic, :mod:`phast.interop.ros2.joy`); add a kind with
``SOURCES.add("mydevice", "mypackage.device:open_source")``; a package of its own registers
its kinds as entry points of the group ``phast.input_sources`` (as ``ros2-joy`` does). Every
device kind of :data:`phast.devices.DEVICES` is an input kind too (``gamepad:0``,
``keyboard``, ``spacemouse``: a person's device, :class:`phast.devices.source.DeviceSource`).
(:func:`phast.runtime.sources.make_source` turns a preset, a preset's name or a spec into a
source: it knows the devices, which are above the inputs.)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from phast.catalog import Catalog
from phast.inputs.presets import PRESETS

if TYPE_CHECKING:
    from phast.inputs.base import InputSource

SOURCES: Catalog[Callable[[str], InputSource]] = Catalog("input source", {
    "replay": "phast.inputs.replay:ReplaySource.from_spec",
    "browser": "phast.inputs.browser:BrowserInput.from_spec",
}, entry_points="phast.input_sources")
"""Input kind → factory of a source from the spec's argument (``replay:FILE.csv``,
``browser:NAME``; ``ros2-joy`` or ``ros2-joy:/spacenav/joy``, ``sensor_msgs/Joy`` over ROS 2)."""

__all__ = ["PRESETS", "SOURCES"]
