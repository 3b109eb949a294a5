"""The package's shape: no import cycles among stereors' modules, dependencies pointing one
way through the layers (cli -> measure/maps -> matching/cv -> kernels -> _core), and a short
list of modules at the top of the package."""

from __future__ import annotations

import ast
from pathlib import Path

import stereors

PKG = Path(stereors.__file__).resolve().parent

# Lower numbers are lower layers; a module may import only from its own layer or below.
LAYER = {
    "_core": 0,
    "errors": 0,
    "_io": 1,
    "rig": 2,
    "kernels": 2,
    "visualize": 2,
    "figures": 2,
    "cv": 3,
    "calibration": 3,
    "synthetic": 3,
    "cloud": 3,
    "matching": 4,
    "sources": 4,
    "maps": 5,
    "measure": 6,
    "batch": 7,
    "cli": 7,
    "live": 7,
    "station": 7,
}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PKG).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(["stereors", *parts])


def imports_of(path: Path) -> set[str]:
    """stereors modules ``path`` imports anywhere (also inside functions), except under
    ``if TYPE_CHECKING:``."""
    tree = ast.parse(path.read_text())
    me = module_name(path).split(".")
    package = me if path.name == "__init__.py" else me[:-1]
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(n) for n in ast.walk(node)}
    found = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            target = ".".join(base + ([node.module] if node.module else [])) if node.level else (node.module or "")
            if target.startswith("stereors"):
                for alias in node.names:  # "from . import x" may name a module
                    sub = PKG.parent / (target + "." + alias.name).replace(".", "/")
                    if sub.with_suffix(".py").exists() or (sub / "__init__.py").exists() or alias.name == "_core":
                        found.add(target + "." + alias.name)
                    else:
                        found.add(target)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("stereors")}
    return found


def graph() -> dict[str, set[str]]:
    """Module -> the modules importing it runs: what it names, and the packages above those
    (importing ``a.b.c`` first runs ``a/__init__`` and ``a/b/__init__``)."""
    g = {}
    for p in PKG.rglob("*.py"):
        deps = set()
        for dep in imports_of(p):
            parts = dep.split(".")
            deps |= {".".join(parts[:i]) for i in range(2, len(parts) + 1)}
        me = module_name(p)
        own_packages = {me.rsplit(".", i)[0] for i in range(1, me.count(".") + 1)}  # already running
        g[me] = deps - {me} - own_packages
    return g


def test_no_import_cycles():
    g = graph()
    # Package __init__ files only re-export; an edge into a package is an edge to the
    # package itself, which is fine for cycles only if the package does not import back.
    index, low, stack, on, cycles = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in g:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in g:
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def layer_of(module: str) -> int | None:
    parts = module.split(".")
    return LAYER.get(parts[1]) if len(parts) > 1 else None


def test_dependencies_point_down_the_layers():
    wrong = []
    for mod, deps in graph().items():
        mine = layer_of(mod)
        if mine is None:
            continue
        for dep in deps:
            theirs = layer_of(dep)
            if theirs is None and dep == "stereors":
                wrong.append((mod, dep))  # the package root imports everything: never import it
            elif theirs is not None and theirs > mine:
                wrong.append((mod, dep))
    assert not wrong, f"imports that point up the layers: {sorted(wrong)}"


def test_every_top_level_module_has_a_layer_and_there_are_at_most_eight():
    top = {p.stem for p in PKG.glob("*.py") if p.stem != "__init__"} | {
        p.name.split(".")[0] for p in PKG.glob("_core*") if p.suffix in {".so", ".pyd"}
    }
    assert len(top) + 1 <= 8, sorted(top)  # + __init__
    folders = {p.name for p in PKG.iterdir() if (p / "__init__.py").exists()}
    assert (top | folders) <= set(LAYER), sorted((top | folders) - set(LAYER))
