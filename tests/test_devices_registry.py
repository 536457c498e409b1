"""Device kinds by name: specs, options, and kinds added by users."""

from __future__ import annotations

import pytest

from phast.devices import (
    DEVICES,
    Device,
    DeviceError,
    DeviceInfo,
    DeviceKind,
    KindOption,
    Mapping,
    RawReading,
    list_devices,
    open_device,
    spec_forms,
)
from phast.devices import registry as registry_module


class Echo(Device):
    """A kind added by a test: its axis reads what ``value`` says."""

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
def echo_kind():
    DEVICES.add("echo-test", ECHO)
    yield ECHO
    DEVICES.remove("echo-test")


def test_an_added_kind_opens_by_spec_with_its_options(echo_kind, tmp_path):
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


def test_a_lazily_named_kind_is_imported_when_used(monkeypatch, tmp_path):
    module = tmp_path / "my_echo_kind.py"
    module.write_text("from test_devices_registry import ECHO as KIND\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    DEVICES.add("echo-test", "my_echo_kind:KIND")
    try:
        with open_device("echo-test") as dev:
            assert dev.read().axes[0] == 0.5
    finally:
        DEVICES.remove("echo-test")


def test_a_kind_whose_module_is_missing_says_so():
    DEVICES.add("broken-test", "phast_no_such_module:KIND")
    try:
        with pytest.raises(DeviceError, match="'broken-test' is not available here"):
            open_device("broken-test")
        assert "broken-test" in spec_forms()  # still named, for help texts
    finally:
        DEVICES.remove("broken-test")


def test_adding_a_name_twice_is_refused(echo_kind):
    with pytest.raises(ValueError, match="already registered"):
        DEVICES.add("echo-test", ECHO)


def test_unknown_kinds_and_bad_specs(echo_kind):
    with pytest.raises(DeviceError, match=r"unknown device 'gamepda' \(devices: .*gamepad:N.*\); "
                       r"did you mean 'gamepad'"):
        open_device("gamepda")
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


def test_built_in_kinds_are_there_without_importing_a_driver():
    import subprocess
    import sys

    forms = spec_forms()
    for form in ("keyboard", "gamepad", "gamepad:N", "spacemouse", "spacemouse:N"):
        assert form in forms
    assert registry_module.DEVICES.names()[:3] == ["keyboard", "gamepad", "spacemouse"]
    code = ("import sys, phast.devices as d; d.spec_forms(); "
            "print('sdl2' in sys.modules, 'pyspacemouse' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]
