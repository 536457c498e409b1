"""Registries: names in order, built-ins named lazily, clear errors for unknown names."""

from __future__ import annotations

import sys

import pytest

from phast.catalog import Catalog, EntryUnavailable, UnknownName


def test_lazy_entries_are_imported_on_first_use(tmp_path, monkeypatch):
    (tmp_path / "catalog_plugin.py").write_text(
        "class Arm:\n    @classmethod\n    def make(cls):\n        return cls()\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    c: Catalog[object] = Catalog("robot", {"arm": "catalog_plugin:Arm.make"})
    assert "catalog_plugin" not in sys.modules
    assert c.names() == ["arm"] and "arm" in c and len(c) == 1
    factory = c.get("arm")
    assert "catalog_plugin" in sys.modules
    assert factory == sys.modules["catalog_plugin"].Arm.make and c.get("arm") is factory
    monkeypatch.delitem(sys.modules, "catalog_plugin")


def test_users_add_objects_and_names_keep_their_order():
    c: Catalog[int] = Catalog("number", {"one": 1})
    c.add("two", 2)
    assert list(c) == ["one", "two"] and c.listing() == "one, two" and c.get("two") == 2
    with pytest.raises(ValueError, match="already registered"):
        c.add("two", 3)
    c.add("two", 3, replace=True)
    assert c.get("two") == 3
    for bad in ("", "a b", "a:b"):
        with pytest.raises(ValueError):
            c.add(bad, 4)
    with pytest.raises(ValueError, match="module:attr"):
        c.add("lazy", "no colon here")


def test_unknown_names_say_what_there_is():
    c: Catalog[int] = Catalog("baseline", {"direct": 1, "sct": 2})
    with pytest.raises(UnknownName, match=r"unknown baseline 'drect' \(choose from direct, sct\); "
                                          r"did you mean 'direct'\?"):
        c.get("drect")


def test_an_entry_whose_module_is_missing_is_unavailable():
    c: Catalog[object] = Catalog("simulation", {"gazebo": "phast_no_such_module:Robot"})
    with pytest.raises(EntryUnavailable, match="simulation 'gazebo' is not available"):
        c.get("gazebo")
