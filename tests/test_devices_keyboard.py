"""The keyboard device with synthetic key events (as a window would send them)."""

from __future__ import annotations

import pytest

from phast.devices import KEYS, DeviceError, keyboard_help, open_device
from phast.devices.keys import KEY_NAMES, normalize_key


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def clock() -> Clock:
    return Clock()


def window_keyboard(clock, **options):
    options.setdefault("ramp_s", 0.0)  # full speed at once, unless a test says otherwise
    return open_device("keyboard", terminal=False, window=True, clock=clock, **options)


@pytest.mark.parametrize(("key", "axes"), [
    ("w", (1, 0, 0)), ("s", (-1, 0, 0)), ("a", (0, 1, 0)), ("d", (0, -1, 0)),
    ("r", (0, 0, 1)), ("f", (0, 0, -1)),
])
def test_each_key_drives_its_axis(clock, key, axes):
    with window_keyboard(clock) as kb:
        kb.key_down(key)
        s = kb.read()
        assert s.ok and s.axes == (*map(float, axes), 0.0, 0.0, 0.0)
        kb.key_up(key)
        assert kb.read().axes == (0.0,) * 6


def test_shift_switches_the_keys_to_rotation(clock):
    with window_keyboard(clock) as kb:
        kb.key_down("w")
        kb.key_down("Shift")
        kb.key_down("f")
        assert kb.read().axes == (0.0, 0.0, 0.0, 1.0, 0.0, -1.0)
        kb.key_up("Shift")
        assert kb.read().axes == (1.0, 0.0, -1.0, 0.0, 0.0, 0.0)


def test_opposite_keys_cancel(clock):
    with window_keyboard(clock) as kb:
        kb.key_down("a")
        kb.key_down("d")
        assert kb.read().axes == (0.0,) * 6


def test_clutch_mode_and_stop_buttons(clock):
    with window_keyboard(clock) as kb:
        kb.key_down(" ")
        assert kb.read().buttons == frozenset({"clutch"})
        kb.key_up("Space")
        kb.key_down("M")
        assert kb.read().buttons == frozenset({"mode"})
        kb.key_up("m")
        kb.key_down("Escape")
        assert kb.read().buttons == frozenset({"stop"})
        kb.key_up("Escape")
        kb.key_down("q")
        assert kb.read().buttons == frozenset({"stop"})


def test_browser_key_codes_are_understood():
    assert normalize_key("KeyW") == "w"
    assert normalize_key("Digit3") == "3"
    assert normalize_key("ShiftLeft") == "shift"
    assert normalize_key(" ") == "space"
    assert normalize_key("W") == "w"
    assert normalize_key("F13") is None
    assert normalize_key("") is None


def test_pulses_hold_a_key_through_auto_repeat_and_let_go_after_it(clock):
    with window_keyboard(clock, window_releases=False, repeat_delay_s=0.6, repeat_gap_s=0.1) as kb:
        kb.key_pulse("w")  # the press
        clock.t = 0.55  # still within the auto-repeat delay
        assert kb.read().axes[0] == 1.0
        for k in range(10):  # auto-repeat at 30 Hz from 0.58 s
            clock.t = 0.58 + k / 30
            kb.key_pulse("w")
            assert kb.read().axes[0] == 1.0
        last = clock.t
        clock.t = last + 0.09
        assert kb.read().axes[0] == 1.0
        clock.t = last + 0.11  # no repeat for longer than the gap: released
        assert kb.read().axes[0] == 0.0


def test_a_single_tap_moves_only_for_the_repeat_delay(clock):
    with window_keyboard(clock, window_releases=False, repeat_delay_s=0.6, repeat_gap_s=0.1) as kb:
        kb.key_pulse("r")
        clock.t = 0.59
        assert kb.read().axes[2] == 1.0
        clock.t = 0.61
        assert kb.read().axes[2] == 0.0


def test_without_releases_the_default_clutch_is_off_and_says_so(clock):
    with window_keyboard(clock, window_releases=False) as kb:
        assert not kb.releases
        assert any("clutch is off" in n for n in kb.notes)
        kb.key_pulse("space")
        assert kb.read().buttons == frozenset()
        kb.attach_window(releases=True)  # a window that reports releases joins
        assert kb.releases and not kb.notes
        kb.key_down("space")
        assert kb.read().buttons == frozenset({"clutch"})


def test_a_configured_clutch_is_kept_as_given(clock, tmp_path):
    cfg = tmp_path / "kb.toml"
    cfg.write_text('[device.keyboard.buttons]\nclutch = "tab"\n')
    with open_device("keyboard", terminal=False, window=True, window_releases=False, ramp_s=0.0,
                     clock=clock,
                     config=cfg) as kb:
        kb.key_pulse("tab")
        assert kb.read().buttons == frozenset({"clutch"})
        assert not kb.notes


def test_release_all_lets_go_of_every_key(clock):
    with window_keyboard(clock) as kb:
        kb.key_down("w")
        kb.key_down("shift")
        kb.release_all()
        assert kb.read().axes == (0.0,) * 6


def test_keys_from_another_thread(clock):
    import threading

    with window_keyboard(clock) as kb:
        t = threading.Thread(target=kb.key_down, args=("d",))
        t.start()
        t.join()
        assert kb.read().axes[1] == -1.0


def test_a_keyboard_needs_a_terminal_or_a_window():
    with pytest.raises(DeviceError, match="needs a terminal"):
        open_device("keyboard", terminal=False)


def test_the_key_table_documents_every_bound_key():
    text = keyboard_help()
    for keys, what in KEYS:
        assert keys in text and what in text
    from phast.devices import get_kind

    defaults = get_kind("keyboard").defaults
    for _, source in defaults.buttons:
        assert source in KEY_NAMES
        label = {"space": "Space", "escape": "Esc"}.get(source, source.upper())
        assert label in text
    for key in "WSADRF":
        assert key in text


def test_the_readme_shows_the_same_keys():
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    assert keyboard_help() in readme


def test_a_held_key_ramps_from_a_quarter_to_full_speed(clock):
    from phast.devices.keyboard import RAMP_S, RAMP_START, key_speed

    assert key_speed(0.0) == RAMP_START == 0.25 and key_speed(RAMP_S) == 1.0
    assert key_speed(RAMP_S / 2) == pytest.approx((1 + RAMP_START) / 2)
    assert key_speed(0.0, ramp_s=0.0) == 1.0
    with window_keyboard(clock, ramp_s=1.0) as kb:
        kb.key_down("w")
        assert kb.read().axes[0] == pytest.approx(0.25)
        clock.t = 0.5
        kb.key_down("w")  # an auto-repeat of a held key does not restart the ramp
        assert kb.read().axes[0] == pytest.approx(0.625)
        clock.t = 2.0
        kb.key_down("shift")
        assert kb.read().axes[3] == pytest.approx(1.0)  # the ramp is the key's, not Shift's
        kb.key_up("shift")
        kb.key_up("w")
        assert kb.read().axes[0] == 0.0
        kb.key_down("w")  # pressed again: from a quarter again
        assert kb.read().axes[0] == pytest.approx(0.25)
    with pytest.raises(DeviceError, match="ramp_s"):
        window_keyboard(clock, ramp_s=-1.0)
