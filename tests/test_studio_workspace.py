"""The studio's workspace (phast.studio.workspace): paths that leave it or are not tree files
are refused and nothing is written; saves are atomic."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from phast.studio.workspace import Workspace, WorkspaceError


@pytest.fixture
def space(tmp_path: Path) -> Workspace:
    root = tmp_path / "ws"
    (root / "trees").mkdir(parents=True)
    (root / "trees" / "a.xml").write_text("<root/>")
    (root / "b.xml").write_text("<root/>")
    (root / "notes.txt").write_text("x")
    (root / ".git").mkdir()
    (root / ".git" / "hidden.xml").write_text("<root/>")
    (tmp_path / "outside.xml").write_text("secret")
    return Workspace(root)


def files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_lists_the_tree_files_but_no_hidden_ones(space: Workspace):
    assert space.trees() == ["b.xml", "trees/a.xml"]


@pytest.mark.parametrize("path, why", [
    ("../x.xml", "'..' leaves the workspace"),
    ("trees/../../x.xml", "'..' leaves the workspace"),
    ("/etc/x.xml", "absolute"),
    ("~/x.xml", "absolute"),
    ("notes.txt", "only .xml files"),
    ("tree.xml.bak", "only .xml files"),
    (".git/hidden.xml", "hidden"),
    ("a\\..\\x.xml", "not a workspace path"),
    ("a\x00.xml", "not a workspace path"),
    ("", "not a workspace path"),
])
def test_paths_that_leave_or_are_not_trees_are_refused_and_nothing_is_written(
        space: Workspace, path: str, why: str):
    outside = space.root.parent
    before = files(outside)
    with pytest.raises(WorkspaceError, match=why):
        space.save(path, "<root/>")
    assert files(outside) == before


def test_a_symlink_out_of_the_workspace_is_refused(space: Workspace):
    (space.root / "link.xml").symlink_to(space.root.parent / "outside.xml")
    (space.root / "linkdir").symlink_to(space.root.parent)
    for path in ("link.xml", "linkdir/outside.xml", "linkdir/new.xml"):
        with pytest.raises(WorkspaceError, match="symlink"):
            space.save(path, "overwritten")
        with pytest.raises(WorkspaceError, match="symlink"):
            space.read(path)
    assert (space.root.parent / "outside.xml").read_text() == "secret"
    assert "link.xml" not in space.trees()


def test_a_symlink_inside_the_workspace_is_followed(space: Workspace):
    (space.root / "alias.xml").symlink_to(space.root / "b.xml")
    space.save("alias.xml", "<root>new</root>")
    assert (space.root / "b.xml").read_text() == "<root>new</root>"


def test_save_writes_a_temporary_file_and_renames_it(space: Workspace, monkeypatch):
    renames = []
    real = os.replace

    def spy(src: str, dst: str) -> None:
        renames.append((Path(src).name, Path(dst).name, Path(src).read_text()))
        real(src, dst)

    monkeypatch.setattr(os, "replace", spy)
    space.save("trees/new/c.xml", "<root>c</root>")
    (tmp_name, target, text), = renames
    assert tmp_name.startswith(".c.xml.") and tmp_name.endswith(".tmp")
    assert (target, text) == ("c.xml", "<root>c</root>")
    assert (space.root / "trees" / "new" / "c.xml").read_text() == "<root>c</root>"
    assert [p.name for p in (space.root / "trees" / "new").iterdir()] == ["c.xml"]


def test_a_failed_save_leaves_the_old_file_and_no_temporary_one(space: Workspace, monkeypatch):
    def broken(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(WorkspaceError, match="No space left"):
        space.save("b.xml", "<root>half</root>")
    assert (space.root / "b.xml").read_text() == "<root/>"
    assert sorted(p.name for p in space.root.iterdir()) == [".git", "b.xml", "notes.txt", "trees"]


def test_reading_a_missing_file_says_so(space: Workspace):
    with pytest.raises(FileNotFoundError, match="no such file"):
        space.read("missing.xml")


def test_the_workspace_must_be_a_directory(tmp_path: Path):
    with pytest.raises(WorkspaceError, match="must be a directory"):
        Workspace(tmp_path / "nope")
