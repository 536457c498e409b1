"""Controllers by name or tree file (phast.baselines.registry)."""

from __future__ import annotations

from pathlib import Path

import pytest

from phast.baselines.direct import DirectController
from phast.baselines.registry import load_controller
from phast.controller import ControllerError, TreeController

ROOT = Path(__file__).resolve().parents[1]
POUR = ROOT / "activities" / "pour.xml"


def test_load_controller_by_file_or_name():
    c = load_controller(POUR)
    assert isinstance(c, TreeController) and c.name == "pour" and c.interface == "assisted"
    d = load_controller("direct")
    assert isinstance(d, DirectController) and d.interface == "modal-hand"
    with pytest.raises(ControllerError, match="no such tree file"):
        load_controller("nothing.xml")


def test_invalid_tree_file_is_a_controller_error(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text('<root BTCPP_format="4"><BehaviorTree ID="T"><Sequence/></BehaviorTree>'
                   "</root>")
    with pytest.raises(ControllerError):
        load_controller(bad)
