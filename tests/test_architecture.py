"""The package's layers (docs/architecture.md): a module imports from its own folder and
from the layers below its own, never from a layer above.

Every module under src/rollerblader is parsed with :mod:`ast`; every import counts: at
module level and inside functions (the late imports that keep ``import rollerblader``
light), relative and absolute, ``if TYPE_CHECKING:`` blocks included, and the lazy
tables (``_LAZY = {name: "rollerblader.module"}``) of the package facades. The
checker is tested on a small package of its own first, so that a checker that finds
nothing cannot pass for a clean package.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "rollerblader"

# Lowest first. A folder (or a top-level module) may import its own modules and anything
# in a lower layer; folders of one layer do not import each other. The reasons for this
# order are in docs/architecture.md.
LAYERS: tuple[tuple[str, frozenset[str]], ...] = (
    # the foundation, in three steps: modules that import nothing of the package; the
    # file writers and the parallel map (Dask) that batch, sweep and synthesis share; the
    # trajectories
    ("base", frozenset({"_validation", "_progress", "_numba_cache", "frames", "modes"})),
    ("services", frozenset({"_io", "parallel"})),
    ("trajectories", frozenset({"trajectory"})),
    ("model", frozenset({"model"})),
    ("dynamics", frozenset({"dynamics"})),
    ("gaits", frozenset({"gaits"})),
    ("simulation", frozenset({"simulation"})),
    ("views of a run", frozenset({"analysis", "geometry"})),
    ("studies and tracking", frozenset({"sweep", "tracking"})),
    ("hardware", frozenset({"hardware"})),
    ("synthesis and fitting", frozenset({"synthesis", "fitting"})),
    ("control", frozenset({"control"})),
    ("studio", frozenset({"studio"})),
    ("cli", frozenset({"cli"})),
    # rollerblader/__init__.py: the facade re-exports from below. Names defined in it
    # (``__version__``) are no dependency: the root package is imported before any of
    # its modules.
    ("facade", frozenset({"rollerblader"})),
)

# Known upward imports that others are removing now: (importing module, imported module)
# -> who removes it. Remove an entry when its import is gone (a test says so); never add
# one without a name beside it.
KNOWN: dict[tuple[str, str], str] = {
    # SimResult.plot/.animate and the MuJoCo comparison figure draw with analysis: the
    # simulation/* internals are the lead's (issue 18 item 1)
    ("rollerblader.simulation.result", "rollerblader.analysis.plots"): "lead (simulation/*)",
    ("rollerblader.simulation.result", "rollerblader.analysis.animation"):
        "lead (simulation/*)",
    ("rollerblader.simulation.mujoco_engine", "rollerblader.analysis.plots"):
        "lead (simulation/*)",
}


def _module_name(path: Path, root: Path) -> str:
    rel = path.relative_to(root.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _unit(module: str, root: Path) -> str:
    """The folder (or top-level module) a dotted module name belongs to."""
    parts = module.split(".")
    return root.name if len(parts) == 1 else parts[1]


def _layer_of(unit: str, layers) -> tuple[int, str]:
    for k, (name, units) in enumerate(layers):
        if unit in units:
            return k, name
    raise AssertionError(f"{unit!r} is in no layer: place it in LAYERS and in "
                         "docs/architecture.md")


def _root_names(root: Path) -> dict[str, str]:
    """Names the root package re-exports -> the module that defines them; names defined
    in the root package itself are absent."""
    tree = ast.parse((root / "__init__.py").read_text())
    out: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
            for a in node.names:
                out[a.asname or a.name] = f"{root.name}.{node.module}"
    for name, module in _lazy_tables(tree):
        out[name] = module
    return out


def _lazy_tables(tree: ast.Module):
    """(name, module) of every ``_LAZY = {name: "package.module"}`` table."""
    for node in tree.body:
        if (isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict)
                and any(isinstance(t, ast.Name) and t.id == "_LAZY" for t in node.targets)):
            for k, v in zip(node.value.keys, node.value.values, strict=True):
                if isinstance(k, ast.Constant) and isinstance(v, ast.Constant):
                    yield k.value, v.value


def imports_of(path: Path, root: Path):
    """(line, imported module) for every import of the package in one file."""
    module = _module_name(path, root)
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    tree = ast.parse(path.read_text(), str(path))
    root_names = None
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == root.name:
                    yield node.lineno, a.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != root.name:
                continue
            folder = root.parent.joinpath(*target.split("."))
            if all(not ((folder / a.name).is_dir() or (folder / f"{a.name}.py").is_file())
                   for a in node.names) and target != root.name:
                yield node.lineno, target          # from module import names: once
                continue
            for a in node.names:
                if (folder / a.name).is_dir() or (folder / f"{a.name}.py").is_file():
                    yield node.lineno, f"{target}.{a.name}"     # from . import module
                elif target != root.name:
                    yield node.lineno, target
                else:  # a name of the facade: from rollerblader import X, from .. import X
                    root_names = _root_names(root) if root_names is None else root_names
                    yield node.lineno, root_names.get(a.name, root.name)
    for _name, target in _lazy_tables(tree):
        if isinstance(target, str) and target.split(".")[0] == root.name:
            yield 0, target


def violations(root: Path = SRC, layers=LAYERS) -> list[tuple[str, str, str]]:
    """(importing module, imported module, message) of every upward import."""
    out = []
    for path in sorted(root.rglob("*.py")):
        module = _module_name(path, root)
        unit = _unit(module, root)
        if path == root / "__init__.py":
            unit = root.name
        k, name = _layer_of(unit, layers)
        for line, target in imports_of(path, root):
            t_unit = _unit(target, root)
            if t_unit == unit or target == root.name:  # its own folder; a root name
                continue
            kt, t_name = _layer_of(t_unit, layers)
            if kt > k or (kt == k and t_unit != unit):
                where = f"line {line}" if line else "its _LAZY table"
                above = "a higher layer" if kt > k else "a folder of its own layer"
                out.append((module, target, f"{module} imports {target} ({where}): layer "
                            f"{name!r} ({unit}) imports from {above}, {t_name!r} ({t_unit})"))
    return out


# -- the checker on a package of its own ---------------------------------------------------
def _write(root: Path, rel: str, text: str) -> None:
    p = root / rel
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text)


def test_the_checker_finds_upward_imports_of_every_kind(tmp_path):
    root = tmp_path / "pkg"
    _write(root, "__init__.py", "from .low import thing\n__version__ = '1'\n")
    _write(root, "low/__init__.py", "")
    _write(root, "low/a.py", "from .. import __version__\nfrom . import b\n"
           "def f():\n    from ..high.x import y\n")                    # late, relative
    _write(root, "low/b.py", "import pkg.high.x\n")                       # absolute
    _write(root, "low/c.py", "from pkg import high\n")                    # package by name
    _write(root, "low/d.py", "_LAZY = {'z': 'pkg.high.x'}\n")             # lazy table
    _write(root, "low/e.py", "from .. import thing\n")                    # via the facade
    _write(root, "side/__init__.py", "from ..twin import w\n")            # same layer
    _write(root, "twin/__init__.py", "")
    _write(root, "high/__init__.py", "")
    _write(root, "high/x.py", "from ..low.a import f\nfrom pkg.low import b\n")  # downward
    layers = (("low", frozenset({"low"})), ("mid", frozenset({"side", "twin"})),
              ("high", frozenset({"high"})), ("facade", frozenset({"pkg"})))
    found = {(m, t): msg for m, t, msg in violations(root, layers)}
    assert set(found) == {("pkg.low.a", "pkg.high.x"), ("pkg.low.b", "pkg.high.x"),
                          ("pkg.low.c", "pkg.high"), ("pkg.low.d", "pkg.high.x"),
                          ("pkg.side", "pkg.twin")}
    msg = found["pkg.low.a", "pkg.high.x"]
    assert msg == ("pkg.low.a imports pkg.high.x (line 4): layer 'low' (low) imports from "
                   "a higher layer, 'high' (high)")
    assert "its own layer" in found["pkg.side", "pkg.twin"]


def test_every_folder_and_top_module_has_a_layer():
    units = {p.stem for p in SRC.glob("*.py") if p.name != "__init__.py"}
    units |= {p.name for p in SRC.iterdir() if (p / "__init__.py").is_file()}
    placed = set().union(*(u for _, u in LAYERS))
    assert units <= placed, f"not in LAYERS (and docs/architecture.md): {units - placed}"
    assert placed - {SRC.name} <= units, f"LAYERS names what is gone: {placed - units}"


def test_the_doc_draws_every_layer_with_its_folders():
    doc = (SRC.parents[1] / "docs" / "architecture.md").read_text()
    diagram = doc.split("```")[1]
    rows = {line.split()[0]: line for line in diagram.splitlines() if line.strip()}
    for name, units in LAYERS:
        row = rows.get(name.split()[0])
        assert row is not None, f"docs/architecture.md's diagram lacks the layer {name!r}"
        for u in units - {SRC.name}:
            assert f"{u}/" in row or f"{u}.py" in row, f"{u} not drawn in the {name!r} row"


# -- the package ---------------------------------------------------------------------------
def test_no_module_imports_from_a_layer_above_its_own():
    new = [msg for m, t, msg in violations() if (m, t) not in KNOWN]
    assert not new, "imports against the layers (docs/architecture.md):\n" + "\n".join(new)


def test_every_known_exception_still_happens():
    seen = {(m, t) for m, t, _ in violations()}
    gone = [f"{m} -> {t} ({who})" for (m, t), who in KNOWN.items() if (m, t) not in seen]
    assert not gone, "no longer imported: delete from KNOWN:\n" + "\n".join(gone)


# Known import circles inside a folder (a circle across folders is an upward import,
# found above): modules that may still form circles among themselves -> who removes them.
KNOWN_CIRCLES: dict[frozenset[str], str] = {}


def circles(root: Path = SRC) -> list[frozenset[str]]:
    """The import circles among the modules of each folder (module-level and late
    imports alike; a package's ``__init__`` is left out: it re-exports its modules)."""
    graph: dict[str, set[str]] = {}
    for path in sorted(root.rglob("*.py")):
        if path.name == "__init__.py":
            continue
        module = _module_name(path, root)
        folder = module.rsplit(".", 1)[0]
        graph[module] = {t for _, t in imports_of(path, root)
                         if t.rsplit(".", 1)[0] == folder and t != module}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(frozenset(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_circle_finder_finds_a_late_import_circle(tmp_path):
    root = tmp_path / "pkg"
    _write(root, "__init__.py", "")
    _write(root, "low/__init__.py", "from .a import f\n")
    _write(root, "low/a.py", "from .b import g\n")
    _write(root, "low/b.py", "def g():\n    from . import c\n")
    _write(root, "low/c.py", "def h():\n    from .a import f\n")
    _write(root, "low/d.py", "from . import a\n")
    assert circles(root) == [frozenset({"pkg.low.a", "pkg.low.b", "pkg.low.c"})]


def test_no_import_circle_inside_a_folder():
    found = circles()
    new = [" <-> ".join(sorted(c)) for c in found if not any(c <= k for k in KNOWN_CIRCLES)]
    assert not new, "import circles (move the shared piece down):\n" + "\n".join(new)
    gone = [f"{sorted(k)} ({who})" for k, who in KNOWN_CIRCLES.items()
            if not any(c <= k for c in found)]
    assert not gone, "no longer a circle: delete from KNOWN_CIRCLES:\n" + "\n".join(gone)


@pytest.mark.parametrize("module", ["gaits.gait", "gaits.sequence", "gaits.braking",
                                    "gaits.reference"])
def test_the_gait_data_classes_do_not_import_the_name_and_file_look_up(module):
    path = SRC.joinpath(*module.split(".")).with_suffix(".py")
    targets = {t for _, t in imports_of(path, SRC)}
    assert "rollerblader.gaits.library" not in targets
    assert not {"rollerblader.gaits", "rollerblader"} & targets
