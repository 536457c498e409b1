"""Device kinds by name: specs, options, and kinds added from outside."""

from __future__ import annotations

import pytest

from phast.devices import (
    Device,
    DeviceError,
    DeviceInfo,
    DeviceKind,
    KindOption,
    Mapping,
    RawReading,
    list_devices,
    open_device,
    register_device_kind,
    spec_forms,
)
from phast.devices import registry as registry_module


class Echo(Device):
    """A kind registered by a test: its axis reads what ``value`` says."""

    kind = "echo"

    def __init__(self, arg, mapping, *, clock, value=0.5):
        super().__init__(DeviceInfo(f"echo:{arg}" if arg else "echo", "echo", f"Echo {arg}", ("v",),
                                    ("push",)), mapping, clock=clock)
        self.arg = arg
        self.value = value

    def _poll(self):
        return RawReading((self.value,), 1)


ECHO = DeviceKind(
    name="echo-test", open=Echo, description="a test kind",
    defaults=Mapping(axes=("v", "", "", "", "", ""), deadzone=0.0, buttons=(("mode", "push"),),
                     where="the defaults of echo-test"),
    options=(KindOption("value", 0.5, float, "what it reads"),),
    arg="N: which echo",
    list=lambda: [DeviceInfo("echo-test:0", "echo-test", "Echo 0", ("v",), ("push",))],
)


@pytest.fixture
def echo_kind(monkeypatch):
    monkeypatch.setattr(registry_module, "_KINDS", dict(registry_module._KINDS))
    register_device_kind(ECHO)
    return ECHO


def test_a_registered_kind_opens_by_spec_with_its_options(echo_kind, tmp_path):
    with open_device("echo-test:3", value=0.25) as dev:
        assert dev.arg == "3"
        s = dev.read()
        assert s.axes[0] == 0.25 and s.buttons == frozenset({"mode"})
    cfg = tmp_path / "e.toml"
    cfg.write_text("[device.echo-test]\nvalue = 0.75\nscale = 0.5\n")
    with open_device("echo-test", config=cfg) as dev:
        assert dev.read().axes[0] == pytest.approx(0.375)
    with open_device("echo-test", config=cfg, value=1.0) as dev:  # a keyword wins over the file
        assert dev.read().axes[0] == pytest.approx(0.5)
    assert "echo-test:N" in spec_forms()
    assert any(d.kind == "echo-test" for d in list_devices())


def test_registering_a_name_twice_is_refused(echo_kind):
    with pytest.raises(ValueError, match="already registered"):
        register_device_kind(ECHO)
    register_device_kind(ECHO, replace=True)


def test_unknown_kinds_and_bad_specs(echo_kind):
    with pytest.raises(DeviceError, match=r"unknown device 'joypad'; known: .*gamepad:N.*keyboard"):
        open_device("joypad")
    with pytest.raises(DeviceError, match="takes no argument"):
        open_device("keyboard:2")
    with pytest.raises(DeviceError, match="missing the argument"):
        open_device("echo-test:")
    with pytest.raises(DeviceError, match="empty device spec"):
        open_device("  ")
    with pytest.raises(DeviceError, match=r"no option 'colour' \(options: clock, value\)"):
        open_device("echo-test", colour="red")
    with pytest.raises(DeviceError, match="either a mapping or a config"):
        open_device("echo-test", mapping=ECHO.defaults, config="x.toml")


def test_kinds_from_entry_points(monkeypatch):
    monkeypatch.setattr(registry_module, "_KINDS", dict(registry_module._KINDS))
    monkeypatch.setattr(registry_module, "_PLUGIN_ERRORS", {})
    monkeypatch.setattr(registry_module, "_plugins_loaded", False)

    class EntryPoint:
        def __init__(self, name, obj):
            self.name = name
            self._obj = obj

        def load(self):
            if isinstance(self._obj, Exception):
                raise self._obj
            return self._obj

    points = [EntryPoint("echo-test", ECHO), EntryPoint("broken", ImportError("no module named zmq"))]
    monkeypatch.setattr(registry_module, "entry_points",
                        lambda group: points if group == "phast.devices" else [])
    with open_device("echo-test") as dev:
        assert dev.read().axes[0] == 0.5
    with pytest.raises(DeviceError, match="'broken' failed to load: ImportError: no module named zmq"):
        open_device("broken")


def test_built_in_kinds_are_there():
    forms = spec_forms()
    for form in ("keyboard", "gamepad", "gamepad:N", "spacemouse", "spacemouse:N"):
        assert form in forms
