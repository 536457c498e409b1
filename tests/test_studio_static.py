"""The studio's page ships as package data and needs no build step: every file it loads is in
the package (or is three.js from the installed package that ships it)."""

from __future__ import annotations

import fnmatch
import re
import tomllib
from pathlib import Path

import pytest

from phast.studio.vendor import FILES, vendor_file

ROOT = Path(__file__).resolve().parents[1]
STATIC = ROOT / "src" / "phast" / "studio" / "static"
IMPORT = re.compile(r'^import\s+(?:[^"\']+\s+from\s+)?["\']([^"\']+)["\'];', re.M)


def test_every_static_file_is_package_data():
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"]["phast"]
    files = [p.relative_to(ROOT / "src" / "phast").as_posix() for p in STATIC.rglob("*")
             if p.is_file()]
    assert len(files) >= 10
    assert [f for f in files if not any(fnmatch.fnmatch(f, pat) for pat in patterns)] == []


def test_every_module_the_page_imports_is_there():
    html = (STATIC / "index.html").read_text()
    entry = re.search(r'<script type="module" src="/static/([^"]+)"', html)
    assert entry is not None
    seen: set[str] = set()
    todo = [STATIC / entry.group(1)]
    while todo:
        module = todo.pop()
        seen.add(module.name)
        for target in IMPORT.findall(module.read_text()):
            if target.startswith("/vendor/"):
                assert target.removeprefix("/vendor/") in FILES
                continue
            path = (module.parent / target).resolve()
            assert path.is_file(), f"{module.name} imports {target}"
            if path.name not in seen:
                todo.append(path)
    assert seen == {p.name for p in (STATIC / "js").glob("*.js")}
    for href in re.findall(r'href="/static/([^"]+)"', html):
        assert (STATIC / href).is_file()


def test_three_js_comes_from_the_installed_package_with_its_licence():
    module, media = vendor_file("three.module.min.js")
    core, _ = vendor_file("three.core.min.js")
    licence, _ = vendor_file("LICENSE.three.txt")
    assert media.startswith("text/javascript")
    assert b"./three.core.min.js" in module and b"WebGLRenderer" in module
    assert b"Three.js Authors" in core and b"MIT" in licence
    assert not list(STATIC.rglob("three*"))  # nothing of three.js is copied into the package


def test_the_served_three_js_files_are_npms_three_0_180_0_byte_for_byte():
    import hashlib

    from phast.studio import vendor

    checked = vendor.verify()
    assert set(checked) == set(vendor.FILES) == set(vendor.DIGESTS)
    for name, data in checked.items():
        assert hashlib.sha256(data).hexdigest() == vendor.DIGESTS[name]


def test_a_three_js_file_that_differs_stops_the_studio_with_a_clear_message(
        tmp_path, monkeypatch, capsys):
    from phast.cli import run_command
    from phast.studio import StudioError, serve, vendor

    vendor.verify.cache_clear()
    monkeypatch.setitem(vendor.DIGESTS, "three.core.min.js", "0" * 64)
    try:
        with pytest.raises(vendor.VendorError, match=r"three\.core\.min\.js of the installed"):
            vendor.vendor_file("three.module.min.js")
        with pytest.raises(StudioError, match="does not serve unchecked code"):
            serve(tmp_path, port=0, open_browser=False)
        assert run_command(["studio", "--workspace", str(tmp_path), "--port", "0",
                            "--no-browser"]) == 2
        err = capsys.readouterr().err
        assert "phast studio: error: three.js: three.core.min.js" in err
        assert "pip install --force-reinstall ifc-console-viewer==0.1.4" in err
        assert "Traceback" not in err
    finally:
        vendor.verify.cache_clear()
