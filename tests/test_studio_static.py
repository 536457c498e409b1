"""The studio's page ships as package data and needs no build step: every file it loads is in
the package (or is three.js from the installed package that ships it)."""

from __future__ import annotations

import fnmatch
import re
import tomllib
from pathlib import Path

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
