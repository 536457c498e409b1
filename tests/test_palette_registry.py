"""The palette as data (``PALETTE.describe()``, ``phast palette --json``, the studio's
``GET /api/palette``): what a form needs to refuse a bad value."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from phast.cli import app
from phast.palette.registry import PALETTE


def ports(node_id: str) -> dict[str, dict]:
    node = next(n for n in PALETTE.describe() if n["id"] == node_id)
    return {p["name"]: p for p in node["ports"]}


def test_ports_carry_their_bounds_choices_and_keypoint_owner():
    distance = ports("Distance")
    assert distance["op"]["choices"] == ["lt", "le", "gt", "ge"] and distance["op"]["required"]
    assert (distance["value"]["low"], distance["value"]["high"]) == (0, 100)
    assert distance["value"]["unit"] == "m"
    rotate = ports("RotateAbout")
    assert rotate["point"]["kind"] == "keypoint" and rotate["point"]["keypoint_of"] == "object"
    assert not rotate["rate"]["required"] and rotate["rate"]["default"] == 30.0


def test_the_command_line_prints_the_same_data():
    res = runner_json()
    assert res == json.loads(json.dumps(PALETTE.describe()))


def runner_json() -> list:
    return json.loads(CliRunner().invoke(app, ["palette", "--json"]).stdout)
