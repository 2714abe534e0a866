"""The package's layers point only down: no import cycle, no import against the layers, and function-local
imports only where they defer a heavy optional import and say so (`# deferred: ...` on the line).

The layers, top to bottom (a package may import its own modules and those of lower layers):

    6  cli, figures        the command line and the paper's figures: they call the run layer
    5  runs                the only code that turns a case into engine calls
    4  io, plot, auto07p, calibration
    3  tailoring, simulate, basins   aircraft-aware engines
    2  model, periodic, aircraft
    1  continuation        the generic engine
    0  errors, results, facts, units, files, report, lazy, the package's own __init__
"""

from __future__ import annotations

import ast
import pathlib

import pytest

PKG = pathlib.Path(__file__).resolve().parents[1] / "f4bif"

LAYER = {
    "cli": 6, "figures": 6,
    "runs": 5,
    "io": 4, "plot": 4, "auto07p": 4, "calibration": 4,
    "tailoring": 3, "simulate": 3, "basins": 3,
    "model": 2, "periodic": 2, "aircraft": 2,
    "continuation": 1,
    "errors": 0, "results": 0, "facts": 0, "units": 0, "files": 0, "report": 0, "lazy": 0, "__init__": 0,
}
# Within a layer, who may use whom (else siblings are independent): the declarative aircraft takes the
# model's interpolation kernel; basins run the batch integrator.
SIBLINGS = {("calibration", "plot"), ("aircraft", "model"), ("basins", "simulate")}
# What the top layer may reach below the run layer: reading and writing files, drawing, the report, and
# (figures) the naming of branches.
TOP_MAY_USE = {"runs", "io", "plot", "report", "calibration", "errors", "results", "facts", "units", "files",
               "lazy", "__init__"}


def _modules() -> dict[str, pathlib.Path]:
    out = {}
    for p in sorted(PKG.rglob("*.py")):
        rel = p.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _resolve(importer: str, node: ast.ImportFrom | ast.Import) -> list[str]:
    """The f4bif modules an import statement loads (a submodule where `from pkg import name` names one)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name.split(".")[0] == "f4bif"]
    if node.level:
        base = importer.split(".")
        if not MODULES[importer].name == "__init__.py":
            base = base[:-1]
        base = base[:len(base) - node.level + 1]
        mod = ".".join(base + ([node.module] if node.module else []))
    else:
        mod = node.module or ""
    if mod.split(".")[0] != "f4bif":
        return []
    out = []
    for a in node.names:
        sub = f"{mod}.{a.name}"
        out.append(sub if sub in MODULES else mod)
    return out


def _imports():
    """(importer, imported, line, function-local?, line text) for every f4bif import and every local one."""
    for mod, path in MODULES.items():
        src = path.read_text(encoding="utf-8")
        lines = src.splitlines()
        tree = ast.parse(src)
        local_nodes = set()
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for n in ast.walk(fn):
                    if isinstance(n, (ast.Import, ast.ImportFrom)):
                        local_nodes.add(id(n))
        type_checking = set()
        for n in ast.walk(tree):
            if isinstance(n, ast.If) and "TYPE_CHECKING" in ast.unparse(n.test):
                for m in ast.walk(n):
                    type_checking.add(id(m))
        for n in ast.walk(tree):
            if isinstance(n, (ast.Import, ast.ImportFrom)) and id(n) not in type_checking:
                text = lines[n.lineno - 1]
                targets = _resolve(mod, n) or [None]
                for t in targets:
                    yield mod, t, n.lineno, id(n) in local_nodes, text


IMPORTS = list(_imports())


def test_every_room_has_a_layer():
    rooms = {_room(m) for m in MODULES}
    assert rooms <= set(LAYER), f"packages without a layer: {sorted(rooms - set(LAYER))}"


def test_imports_point_down():
    bad = []
    for mod, target, line, _, _ in IMPORTS:
        if target is None:
            continue
        a, b = _room(mod), _room(target)
        if a == b or LAYER[a] == LAYER[b] == 0:        # layer 0 is one flat room (cycles tested below)
            continue
        ok = LAYER[b] < LAYER[a] or (a, b) in SIBLINGS
        if LAYER[a] == 6 and b not in TOP_MAY_USE:
            ok = False
        if not ok:
            bad.append(f"{MODULES[mod].relative_to(PKG.parent)}:{line}: {mod} -> {target}")
    assert not bad, "imports against the layers:\n" + "\n".join(dict.fromkeys(bad))


def test_no_import_cycle():
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for mod, target, *_ in IMPORTS:
        if target is not None and target != mod:
            graph[mod].add(target)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    cycles: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:            # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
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

    for v in graph:
        if v not in index:
            visit(v)
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_function_local_imports_say_why():
    bad = [f"{MODULES[mod].relative_to(PKG.parent)}:{line}: {text.strip()}"
           for mod, _, line, local, text in IMPORTS if local and "# deferred" not in text]
    assert not bad, (f"{len(bad)} function-local import(s) without a `# deferred: <why>` comment "
                     "(move them to the top of the module):\n" + "\n".join(bad))


@pytest.mark.parametrize("room", ["continuation"])
def test_the_generic_engine_knows_no_aircraft(room):
    used = {_room(t) for m, t, *_ in IMPORTS if t and _room(m) == room}
    assert used <= {room, "errors", "results", "units", "files"}, used
