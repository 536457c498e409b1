"""The project's documents: the design document that code cites, and the README's layout."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "design.md"
CITATION = re.compile(r"docs/design\.md §(\d+)([a-z]?)(?:\.(\d+))?")


def _sections() -> set[str]:
    heads = re.findall(r"^#{2,3} (\d+)([a-z]?)\. ", DOC.read_text(encoding="utf-8"), re.M)
    return {n + letter for n, letter in heads}


def _sources() -> list[Path]:
    return sorted([*(ROOT / "src").rglob("*.py"), *(ROOT / "tests").rglob("*.py"),
                   *(ROOT / "benchmarks").glob("*.py"), ROOT / "README.md"])


def test_every_citation_names_a_section_of_the_design_document():
    sections = _sections()
    assert {"2", "3", "4", "5", "6", "6a", "7", "8"} <= sections
    cited = []
    for path in _sources():
        for m in CITATION.finditer(path.read_text(encoding="utf-8")):
            cited.append((path.name, m.group(1) + m.group(2)))
    assert cited, "the code cites the design document"
    assert [c for c in cited if c[1] not in sections] == []


def test_numbered_items_cited_exist():
    """``§3.5`` is the fifth item of §3's list."""
    text = DOC.read_text(encoding="utf-8")
    tick = text.split("## 3. ")[1].split("\n## ")[0]
    items = re.findall(r"^(\d+)\. ", tick, re.M)
    for path in _sources():
        for m in CITATION.finditer(path.read_text(encoding="utf-8")):
            if m.group(1) == "3" and m.group(3):
                assert m.group(3) in items, (path.name, m.group(0))


def test_every_section_cited_is_one_of_this_repository():
    """A ``§`` cites docs/design.md (or the paper), never a document outside the repository."""
    section = re.compile(r"(\S+) §\d")
    outside = re.compile(r"\.\./shared|/work/")
    hits = []
    for p in _sources():
        for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
            for m in section.finditer(line):
                if not m.group(1).endswith(("docs/design.md", "paper", "of")):
                    hits.append(f"{p.relative_to(ROOT)}:{n}: {m.group(0)}")
            if outside.search(line) and p.name != "test_docs.py":
                hits.append(f"{p.relative_to(ROOT)}:{n}: {line.strip()}")
    assert hits == []


def test_the_readme_layout_names_every_part_of_the_package():
    readme = ROOT / "README.md"
    text = readme.read_text(encoding="utf-8")
    layout = text.split("## Layout")[1].split("```")[1]
    package = ROOT / "src" / "phast"
    parts = [p.name + ("/" if p.is_dir() else "") for p in package.iterdir()
             if not p.name.startswith(("_", ".")) and (p.is_dir() or p.suffix == ".py")
             and p.name != "data"]
    assert [p for p in parts if p not in layout] == []
    assert "docs/design.md" in text


def test_ci_runs_the_readmes_test_command_and_the_readme_names_the_fast_lane():
    import tomllib

    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text(encoding="utf-8")
    after = readme[readme.index("Set up and run the tests:"):]
    blocks = re.findall(r"```bash\n(.*?)\n```", after, re.S)
    full, fast = blocks[0].strip(), blocks[1].strip()
    ci = [ln for ln in (root / ".ci" / "run").read_text().splitlines() if ln.strip()]
    assert ci[-1].strip() == full and full.endswith("&& pytest")
    assert fast == 'pytest -m "not slow"'
    markers = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"][
        "markers"]
    assert any(m.startswith("slow:") for m in markers)
