"""The [device] TOML mapping: overrides of the defaults, and located errors for bad values."""

from __future__ import annotations

import pytest

from phast.devices import DEVICES, MappingError, device_kinds, get_kind, load_device_config, mapping_toml


@pytest.fixture
def write(tmp_path):
    def write(text: str):
        path = tmp_path / "dev.toml"
        path.write_text(text)
        return path
    return write


@pytest.mark.parametrize("name", [k.name for k in device_kinds()])
def test_the_printed_defaults_read_back_as_the_defaults(write, name):
    kind = get_kind(name)
    mapping, options = load_device_config(write(mapping_toml(kind)), kind, DEVICES.names())
    assert mapping == kind.defaults
    for key, value in options.items():
        assert kind.option(key).default == value


def test_device_then_kind_table_override_the_defaults(write):
    kind = get_kind("gamepad")
    mapping, _ = load_device_config(write("""
[device]
deadzone = 0.2
expo = 0.3
scale = 0.5

[device.gamepad]
deadzone = 0.15
invert = ["ux"]
scale = [1, 1, 1, 0.5, 0.5, 0.5]

[device.gamepad.buttons]
clutch = "leftshoulder"
mode = ""
grip = "b"

[device.keyboard]
deadzone = 0.9
"""), kind, DEVICES.names())
    assert mapping.deadzone == 0.15
    assert mapping.expo == 0.3
    assert mapping.scale == (1.0, 1.0, 1.0, 0.5, 0.5, 0.5)
    assert mapping.invert == frozenset({"ux"})
    assert mapping.axes == kind.defaults.axes
    assert mapping.button("clutch") == "leftshoulder"
    assert mapping.button("mode") == ""
    assert mapping.button("stop") == "start"
    assert mapping.button("grip") == "b"


def test_kind_options_come_from_the_kind_table(write):
    kind = get_kind("keyboard")
    _, options = load_device_config(write("[device.keyboard]\nrepeat_delay_s = 0.5\n"), kind)
    assert options == {"repeat_delay_s": 0.5}


@pytest.mark.parametrize(("text", "where", "what"), [
    ("[device]\ndeadzone = 1.5\n", "[device] deadzone", "not in [0, 1)"),
    ("[device]\ndeadzone = \"big\"\n", "[device] deadzone", "not a number"),
    ("[device]\ndeadzone = true\n", "[device] deadzone", "not a number"),
    ("[device]\nexpo = -0.1\n", "[device] expo", "not in [0, 1]"),
    ("[device]\nscale = [1, 2]\n", "[device] scale", "one gain, or six"),
    ("[device]\nscale = 9\n", "[device] scale", "not in (0, 4]"),
    ("[device]\nstuck_s = -1\n", "[device] stuck_s", "duration"),
    ("[device]\ndeadzon = 0.1\n", "[device] deadzon", "did you mean 'deadzone'"),
    ("[device]\ninvert = [\"vx\"]\n", "[device] invert", "'vx' is not an axis"),
    ("[device.gamepad]\naxes = [\"lefty\"]\n", "[device.gamepad] axes", "six device axis names"),
    ("[device.gamepad]\nsticks = [\"leftx\"]\n", "[device.gamepad] sticks", "lists of device axis names"),
    ("[device.gamepad]\nsticks = [[\"leftx\", \"lefty\"], [\"lefty\"]]\n", "", "two sticks"),
    ("[device.gamepad]\nwait = 3\n", "[device.gamepad] wait", "not true or false"),
    ("[device.gamepad]\ntopic = \"/joy\"\n", "[device.gamepad] topic", "unknown key"),
    ("[device.gamepad.buttons]\nmode = 1\n", "[device.gamepad.buttons] mode", "button name"),
    ("[device.keyboard]\nterminal_fd = 3\n", "[device.keyboard] terminal_fd", "unknown key"),
    ("[device]\ngamepad = 3\n", "[device] gamepad", "must be a table"),
    ("[pad]\ndeadzone = 0.1\n", "", "no [device] table"),
    ("[device\ndeadzone = 0.1\n", "", "not valid TOML"),
])
def test_bad_values_are_located(write, text, where, what):
    path = write(text)
    with pytest.raises(MappingError) as err:
        kind = get_kind("keyboard" if "keyboard" in text else "gamepad")
        load_device_config(path, kind, DEVICES.names())
    message = str(err.value)
    assert message.startswith(str(path) + ":")
    assert where in message
    assert what in message


def test_toml_syntax_errors_name_the_line(write):
    path = write("[device]\ndeadzone = 0.1\nexpo = = 2\n")
    with pytest.raises(MappingError, match=r"line 3"):
        load_device_config(path, get_kind("gamepad"))


def test_a_missing_file(tmp_path):
    with pytest.raises(MappingError, match="no such file"):
        load_device_config(tmp_path / "nope.toml", get_kind("gamepad"))
