"""The package's imports run one way (docs/design.md §2): from a layer to the layers below it,
never up, and never in a circle, between packages of one layer too; no two public things
share a name; the batch kernels are no twin of the reference components (docs/design.md
§17); the generic layers name no task's objects.

The imports are read from the source with ``ast`` — every ``import`` and ``from ... import``
anywhere in a module, inside functions and ``if TYPE_CHECKING:`` blocks too: a lazy or a
type-only import is a dependency all the same, and so is a registry's lazy ``"module:attr"``
entry. An import of a package counts as an import of its ``__init__``; ``from package import
module`` as an import of the module. What a registry of a lower layer takes from a higher one
is an entry point (``pyproject.toml``), checked to name what exists.
"""

from __future__ import annotations

import ast
import re
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    # bottom first; a module belongs to the layer of its longest listed prefix
    ("arithmetic", ("phast.jit", "phast.geometry", "phast.arith")),
    ("foundation", ("phast.diagnostics", "phast.catalog", "phast.colours",
                    "phast.files", "phast.printable",
                    "phast.images", "phast.bt", "phast.shapes", "phast.collision",
                    "phast.paths", "phast.outputs")),
    ("world", ("phast.world",)),
    ("scene", ("phast.scene",)),
    ("palette", ("phast.palette",)),
    ("tree", ("phast.tree", "phast.controller")),
    ("tree files and analysis", ("phast.formats", "phast.analysis")),
    ("robots", ("phast.robots",)),
    ("simulations", ("phast.sim",)),
    ("kernels", ("phast.kernels",)),
    ("tasks", ("phast.tasks",)),
    ("input", ("phast.inputs", "phast.devices")),
    ("baselines", ("phast.baselines",)),
    ("runtime", ("phast.runtime",)),
    ("observers", ("phast.observers", "phast.interop")),
    ("reports", ("phast.report",)),
    ("evaluation", ("phast.eval",)),
    ("applications", ("phast.demo", "phast.teleop", "phast.studio")),
    ("command line", ("phast.cli",)),
    ("facade", ("phast", "phast.__main__")),
)
"""The layers, bottom first. ``phast.interop`` and ``phast.studio`` have
their rooms before they exist."""


# --- reading the imports ------------------------------------------------------------------

def modules(src: Path, package: str = "phast") -> dict[str, Path]:
    """Module name → file, for every module of ``package`` under ``src``."""
    out = {}
    for path in sorted((src / package).rglob("*.py")):
        parts = path.relative_to(src).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = module.split(".")
    if not is_package:
        base = base[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join([*base, *([node.module] if node.module else [])])


LAZY_ENTRY = re.compile(r"(phast(?:\.\w+)+):[\w.]+")
"""A registry's lazy entry, ``"module:attr"``: an import all the same, made when first used."""


def imports(src: Path, package: str = "phast", lazy: bool = True) -> dict[str, set[str]]:
    """Module → the modules of ``package`` it imports (see the module docstring); with
    ``lazy``, a registry's lazy entry naming a module counts as an import of it (for the
    layers; a registry and what it names may form a circle, which no import makes)."""
    mods = modules(src, package)
    graph: dict[str, set[str]] = {}
    for name, path in mods.items():
        targets: set[str] = set()
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                entry = LAZY_ENTRY.fullmatch(node.value)
                if entry and lazy:
                    targets.add(entry.group(1))
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    targets.add(alias.name)
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(name, path.name == "__init__.py", node)
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    targets.add(sub if sub in mods else base)
        graph[name] = {t for t in targets if t in mods and t != name}
        graph[name] |= {t for t in targets if t == name}  # a module importing itself
    return graph


def layer_of(module: str, layers: Iterable[tuple[str, tuple[str, ...]]] = LAYERS) -> int | None:
    """The index of the layer ``module`` belongs to, or ``None``."""
    best: tuple[int, int] | None = None
    for k, (_, prefixes) in enumerate(layers):
        for prefix in prefixes:
            exact_only = "." not in prefix and prefix == module.split(".")[0]
            inside = module == prefix or (not exact_only and module.startswith(prefix + "."))
            if inside and (best is None or len(prefix) > best[0]):
                best = (len(prefix), k)
    return None if best is None else best[1]


def upward(graph: Mapping[str, set[str]],
           layers: tuple[tuple[str, tuple[str, ...]], ...] = LAYERS) -> list[str]:
    """Every import from a lower layer to a higher one, in words."""
    out = []
    for a, targets in sorted(graph.items()):
        la = layer_of(a, layers)
        for b in sorted(targets):
            lb = layer_of(b, layers)
            if la is not None and lb is not None and lb > la:
                out.append(f"{a} ({layers[la][0]}) imports {b} ({layers[lb][0]})")
    return out


def cycles(graph: Mapping[str, set[str]]) -> list[list[str]]:
    """The import cycles: strongly connected components of more than one module, and modules
    that import themselves (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0

    def visit(v: str) -> None:
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph.get(v, ()):
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def public_names(src: Path, package: str = "phast") -> dict[str, list[str]]:
    """Public top-level class, function and type-alias names → the modules defining them."""
    out: dict[str, list[str]] = {}
    for name, path in modules(src, package).items():
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            defined: list[str] = []
            if isinstance(node, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                defined = [node.name]
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                defined = [t.id for t in targets if isinstance(t, ast.Name)
                           and t.id[:1].isupper() and not t.id.isupper()]
            for d in defined:  # a module's overloads of one name are one name
                if not d.startswith("_") and name not in out.get(d, []):
                    out.setdefault(d, []).append(name)
    return out


# --- the package ---------------------------------------------------------------------------

GRAPH = imports(SRC)


def test_the_package_is_read():
    assert len(GRAPH) > 80
    assert "phast.tasks.pour" in GRAPH["phast.tasks.registry"] or \
        "phast.tasks.base" in GRAPH["phast.tasks.registry"]
    assert "phast.runtime.loop" in GRAPH["phast.runtime.trial"]


def test_every_module_has_a_layer():
    assert [m for m in GRAPH if layer_of(m) is None] == []


def test_no_import_runs_from_a_lower_layer_to_a_higher_one():
    assert upward(GRAPH) == []


def test_no_import_cycles():
    assert cycles(imports(SRC, lazy=False)) == []


def package_of(module: str) -> str:
    """The top-level part a module belongs to (``phast.inputs.noise`` → ``phast.inputs``)."""
    return ".".join(module.split(".")[:2])


def package_graph(graph: Mapping[str, set[str]]) -> dict[str, set[str]]:
    return {package_of(a): {package_of(b) for m, ts in graph.items() if package_of(m) ==
                            package_of(a) for b in ts} - {package_of(a)} for a in graph}


def test_the_packages_of_a_layer_import_one_way():
    """Two packages of one layer (inputs and devices, observers and interop) may not import
    each other: one is below the other."""
    assert cycles(package_graph(GRAPH)) == []


ROOT = SRC.parent


def entry_points() -> dict[str, dict[str, str]]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))["project"][
        "entry-points"]


def defines(path: Path, attr: str) -> bool:
    """Whether the module at ``path`` defines the top-level name ``attr``."""
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        names: list[str] = []
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names = [node.name]
        elif isinstance(node, ast.Assign):
            names = [t.id for t in node.targets if isinstance(t, ast.Name)]
        if attr in names:
            return True
    return False


def test_the_entry_points_name_what_exists_above_their_registry():
    mods = modules(SRC)
    groups = entry_points()
    assert {"phast.robots", "phast.input_sources"} <= set(groups)
    for group, entries in groups.items():
        for name, ref in entries.items():
            module, _, attr = ref.partition(":")
            assert module in mods, (group, name, ref)
            assert defines(mods[module], attr.split(".")[0]), (group, name, ref)


def test_a_lazy_registry_entry_is_an_import(toy: Path):
    _write(toy, {"phast/world.py": 'ENTRIES = {"x": "phast.runtime.clock:Clock"}\n'})
    assert upward(imports(toy)) == [
        "phast.world (world) imports phast.runtime.clock (runtime)"]


def test_the_checker_finds_a_back_edge_between_packages(toy: Path):
    _write(toy, {"phast/runtime/clock.py": "from phast.cli import main\n",
                 "phast/cli/__init__.py": "from phast.runtime.loop import run\n"})
    assert cycles(package_graph(imports(toy))) == [["phast.cli", "phast.runtime"]]


# --- one arithmetic, two callers -------------------------------------------------------------

COMPILED = ("phast.kernels", "phast.eval.batch")
"""The batch engine's modules: they call the components' arithmetic, and own none."""
FRAMEWORK = {"_getvalue", "_replace"}
"""Private-looking names that are a framework's public API (numba's struct proxies'
``_getvalue``, a named tuple's ``_replace``)."""


def _anonymous(node: ast.AST) -> str:
    """A function's body with every name, attribute and argument replaced by a placeholder:
    the same shape under other names compares equal."""
    class Strip(ast.NodeTransformer):
        def visit_Name(self, n: ast.Name) -> ast.AST:
            return ast.copy_location(ast.Name("_", n.ctx), n)

        def visit_Attribute(self, n: ast.Attribute) -> ast.AST:
            self.generic_visit(n)
            return ast.copy_location(ast.Attribute(n.value, "_", n.ctx), n)

        def visit_arg(self, n: ast.arg) -> ast.AST:
            return ast.copy_location(ast.arg("_"), n)

    body = [Strip().visit(ast.parse(ast.unparse(stmt))) for stmt in node.body  # type: ignore[attr-defined]
            if not (isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant))]
    return "\n".join(ast.dump(b) for b in body)


def function_bodies(src: Path) -> dict[str, list[tuple[str, str, int]]]:
    """Anonymous body → the functions (module, name, statements) with it, for functions of
    six statements or more."""
    out: dict[str, list[tuple[str, str, int]]] = {}
    for name, path in modules(src).items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                size = sum(1 for _ in ast.walk(node) if isinstance(_, ast.stmt)) - 1
                if size >= 6:
                    out.setdefault(_anonymous(node), []).append((name, node.name, size))
    return out


def twins(src: Path) -> list[str]:
    """Functions of the batch engine with the body of a function elsewhere (renamed or not)."""
    found = []
    for group in function_bodies(src).values():
        compiled = [g for g in group if g[0].startswith(COMPILED)]
        others = [g for g in group if not g[0].startswith(COMPILED)]
        found += [f"{c[0]}.{c[1]} ~ {o[0]}.{o[1]}" for c in compiled for o in others]
    return found


def private_reads(src: Path) -> list[str]:
    """Where the batch engine reads another object's private attribute (``x._y``, not
    ``self``'s) or imports a private name of another package."""
    out = []
    for name, path in modules(src).items():
        if not name.startswith(COMPILED):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Attribute) and node.attr.startswith("_") \
                    and not node.attr.startswith("__") and node.attr not in FRAMEWORK \
                    and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
                out.append(f"{name}:{node.lineno} reads .{node.attr}")
            if isinstance(node, ast.ImportFrom) and node.module and \
                    package_of(node.module) != package_of(name):
                out += [f"{name}:{node.lineno} imports {node.module}.{a.name}"
                        for a in node.names if a.name.startswith("_")]
    return out


def test_the_batch_engine_is_no_twin_of_the_reference():
    assert twins(SRC) == []


def test_the_batch_engine_reads_no_private_attribute():
    assert private_reads(SRC) == []


def test_the_twin_checks_see_a_twin(tmp_path: Path):
    body = ("    a = x + 1\n    b = a * y\n    c = b - x\n    d = c / 2.0\n    e = d + b\n"
            "    f = e * e\n    return f\n")
    _write(tmp_path, {"phast/__init__.py": "", "phast/sim/__init__.py": "",
                      "phast/sim/liquid.py": f"def step(x, y):\n{body}",
                      "phast/kernels/__init__.py": "",
                      "phast/kernels/liquid.py": "def kernel_step(p, q):\n" +
                      body.replace("x", "p").replace("y", "q") +
                      "\ndef fill(task):\n    return task.liquid._k\n"})
    assert twins(tmp_path) == ["phast.kernels.liquid.kernel_step ~ phast.sim.liquid.step"]
    assert private_reads(tmp_path) == ["phast.kernels.liquid:11 reads ._k"]


NEVER: tuple[tuple[str, str, str], ...] = (
    ("phast.inputs", "phast.sim", "an operator perceives through the task, not the simulation"),
    ("phast.inputs", "phast.tasks.pour", "operators know no task by name"),
    ("phast.runtime", "phast.sim", "the loop drives robots through the Robot seam"),
    ("phast.runtime", "phast.tasks.pour", "the loop knows no task by name"),
    ("phast.observers", "phast.tasks.pour", "observers know no task by name"),
    ("phast.report", "phast.tasks.pour", "reports draw the task's views"),
    ("phast.eval", "phast.tasks.pour", "the evaluation takes its columns from the task"),
    ("phast.cli", "phast.tasks.pour", "the command line goes through the registries"),
    ("phast.robots", "phast.sim", "the registry names the simulations lazily"),
    ("phast.studio", "phast.tasks.pour", "the studio shows what the task declares"),
)
"""Imports that no module of the first part may make, even where the layers would allow it."""


def _within(module: str, part: str) -> bool:
    return module == part or module.startswith(part + ".")


def test_the_seams_are_kept():
    broken = [f"{a} imports {b}: {why}" for part, target, why in NEVER
              for a, targets in sorted(GRAPH.items()) if _within(a, part)
              for b in sorted(targets) if _within(b, target)]
    assert broken == []


def test_one_name_for_one_thing():
    twice = {name: mods for name, mods in public_names(SRC).items() if len(mods) > 1}
    assert twice == {}


GENERIC = ("phast.runtime", "phast.inputs", "phast.observers", "phast.report", "phast.eval",
           "phast.cli", "phast.robots", "phast.catalog", "phast.colours", "phast.controller",
           "phast.studio", "phast.kernels", "phast.arith", "phast.jit", "phast.world")
"""Modules that must name no object of a task: the task names them."""
PHYSICS = ("phast.arith.liquid",)
"""Generic modules that are a physical model of the objects themselves (the liquid)."""
OBJECT_WORDS = ("bottle", "cup", "liquid", "spill", "pour")


def named_objects(path: Path) -> list[str]:
    """Identifiers and string constants (not docstrings; not paths of ``activities/``) that
    contain one of :data:`OBJECT_WORDS`, with their lines."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docstrings = set()
    for node in ast.walk(tree):
        # a bare string is documentation: a docstring, or one after an assignment
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            docstrings.add(id(node.value))
    out = []
    for node in ast.walk(tree):
        text = ""
        if isinstance(node, ast.Name):
            text = node.id
        elif isinstance(node, ast.Attribute):
            text = node.attr
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            text = node.name
        elif isinstance(node, ast.arg):
            text = node.arg
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) \
                and id(node) not in docstrings and "activities/" not in node.value:
            text = node.value
        if any(w in text.lower() for w in OBJECT_WORDS):
            out.append(f"{path.name}:{getattr(node, 'lineno', 0)}: {text[:60]!r}")
    return out


def test_the_generic_modules_name_no_object():
    """The loop, the operators, the observers, the reports and the evaluation know no bottle,
    cup or liquid: the task does (docs/design.md §7)."""
    found = {m: named_objects(p) for m, p in modules(SRC).items()
             if any(m == g or m.startswith(g + ".") for g in GENERIC) and m not in PHYSICS}
    assert {m: f for m, f in found.items() if f} == {}


def test_the_object_check_sees_code_not_docstrings(tmp_path: Path):
    path = tmp_path / "m.py"
    path.write_text('"""Pours from the bottle."""\n\ndef f(cup):\n    """The cup."""\n'
                    '    return "activities/pour.xml", cup.liquid\n')
    assert [x.split(": ")[1] for x in named_objects(path)] == ["'cup'", "'liquid'", "'cup'"]


# --- the checker itself ----------------------------------------------------------------------

def _write(root: Path, files: Mapping[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


@pytest.fixture
def toy(tmp_path: Path) -> Path:
    _write(tmp_path, {
        "phast/__init__.py": "",
        "phast/geometry.py": "import math\n",
        "phast/world.py": "from phast.geometry import dot\n",
        "phast/runtime/__init__.py": "from phast.runtime.loop import run\n",
        "phast/runtime/loop.py": "from phast import world\nfrom .clock import Clock\n",
        "phast/runtime/clock.py": "",
        "phast/cli/__init__.py": "from phast.runtime import run\n",
    })
    return tmp_path


def test_the_checker_reads_absolute_relative_and_lazy_imports(toy: Path):
    _write(toy, {"phast/world.py": "def f():\n    from .geometry import dot\n"})
    graph = imports(toy)
    assert graph["phast.world"] == {"phast.geometry"}
    assert graph["phast.runtime.loop"] == {"phast.world", "phast.runtime.clock"}
    assert graph["phast.runtime"] == {"phast.runtime.loop"}
    assert upward(graph) == [] and cycles(graph) == []


def test_the_checker_finds_an_upward_import(toy: Path):
    _write(toy, {"phast/world.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                                   "    from phast.runtime.clock import Clock\n"})
    assert upward(imports(toy)) == [
        "phast.world (world) imports phast.runtime.clock (runtime)"]


def test_the_checker_finds_a_cycle(toy: Path):
    _write(toy, {"phast/runtime/clock.py": "def now():\n    from phast.runtime import loop\n"})
    assert cycles(imports(toy)) == [["phast.runtime.clock", "phast.runtime.loop"]]


def test_a_module_without_a_layer_is_found(toy: Path):
    _write(toy, {"phast/gizmo.py": ""})
    assert [m for m in imports(toy) if layer_of(m) is None] == ["phast.gizmo"]
