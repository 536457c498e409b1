"""Where a command writes: outputs never inputs, existing files only with force, directories
that can be written (phast.outputs)."""

from __future__ import annotations

import os

import pytest

from phast.outputs import OutputError, check_output_dir, check_output_file, same_file


def test_same_file_sees_through_hard_and_symbolic_links(tmp_path):
    a = tmp_path / "a.xml"
    a.write_text("x")
    hard, sym = tmp_path / "hard", tmp_path / "sym"
    os.link(a, hard)
    sym.symlink_to(a)
    assert same_file(a, hard) and same_file(a, sym) and same_file(sym, tmp_path / "." / "a.xml")
    other = tmp_path / "b.xml"
    other.write_text("x")
    assert not same_file(a, other) and not same_file(a, tmp_path / "missing")


def test_an_output_file_is_new_or_forced_and_never_an_input(tmp_path):
    tree = tmp_path / "tree.xml"
    tree.write_text("<root/>")
    old = tmp_path / "old.mcap"
    old.write_bytes(b"data")
    new = tmp_path / "new.mcap"
    assert check_output_file(new, flag="--record") == new
    with pytest.raises(OutputError, match="exists; give --force"):
        check_output_file(old, flag="--record")
    assert check_output_file(old, flag="--record", force=True) == old
    with pytest.raises(OutputError, match="that is the tree"):
        check_output_file(tree, flag="--record", inputs={"the tree": tree}, force=True)
    link = tmp_path / "link.mcap"
    os.link(tree, link)
    with pytest.raises(OutputError, match="that is the tree"):
        check_output_file(link, flag="--record", inputs={"the tree": tree}, force=True)
    with pytest.raises(OutputError, match="is a directory"):
        check_output_file(tmp_path, flag="--record")
    with pytest.raises(OutputError, match="does not exist"):
        check_output_file(tmp_path / "no" / "x.mcap", flag="--record")
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="FIFO"):
        check_output_file(fifo, flag="--record", force=True)
    dangling = tmp_path / "dangling.mcap"
    dangling.symlink_to(tmp_path / "nowhere" / "x")
    with pytest.raises(OutputError, match="symbolic link to nothing"):
        check_output_file(dangling, flag="--record")
    assert tree.read_text() == "<root/>" and old.read_bytes() == b"data"


def test_devices_and_kernel_files_are_left_to_fail_when_written():
    check_output_file("/dev/null", flag="--record")
    if os.path.exists("/proc/version"):
        check_output_file("/proc/version", flag="--record")


def test_an_output_directory_is_made_written_and_holds_no_input(tmp_path):
    out = tmp_path / "a" / "b"
    assert check_output_dir(out, flag="--out") == out and out.is_dir()
    assert list(out.iterdir()) == []  # the probe is gone
    scene = out / "report.html"
    scene.write_text("scene")
    with pytest.raises(OutputError, match="would overwrite the scene"):
        check_output_dir(out, flag="--out", inputs={"the scene": scene}, writes=("report.html",))
    check_output_dir(out, flag="--out", inputs={"the scene": scene}, writes=("*.png",))
    with pytest.raises(OutputError, match="not a directory"):
        check_output_dir(scene, flag="--out")
    if os.path.isdir("/proc/self"):
        with pytest.raises(OutputError, match="cannot write there"):
            check_output_dir("/proc/phast-nothing", flag="--out")
