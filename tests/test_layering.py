"""Subpackages import one way only: every ``import bvq.X`` / ``from bvq.X import`` under ``bvq/``,
function-local ones included, must point to a layer below the importer's.

The declared order, read from what each layer needs (``a → b``: b may import a, and all a may):

* leaves ``errors``, ``atomic``, ``stats``, ``tomlfile``, ``settings``: each imports at most the
  leaves listed before it (``tomlfile`` and ``settings`` raise ``errors``' BvqError; ``stats`` is numpy/scipy);
* ``pipeline → boards``: a board carries the ADC/PWM facts (``pipeline.targets.Target``) the
  pipeline is built for; the registry is the only place that resolves a board name;
* ``boards → robot``: the robot profile names a board and checks its pins;
* ``robot → sim → controllers → learn → experiments``: the simulator runs the profile's robot
  and the integer pipeline on its board's ADC, controllers drive the simulator
  (``controllers.episode`` runs one episode), learning trains in it, experiments evaluate and
  compare everything below;
* ``robot → codegen → verify``: firmware is rendered for a board and a robot from the pipeline
  and verified against it;
* ``telemetry → codegen``: codegen renders the C encoder from telemetry's field description;
* ``telemetry, controllers, verify → hil``: the HIL controller speaks the telemetry protocol,
  is a controller, and runs firmware that verify builds;
* ``experiments, telemetry → viz``: an episode is drawn from a simulation (any controller,
  ``experiments.registry``) or a telemetry log; nothing but ``cli`` imports ``viz``;
* ``cli`` on top imports anything; nothing imports ``cli``.

A new subpackage fails here until it is given a place in ``EDGES``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "bvq"

LEAVES = ("errors", "atomic", "stats", "tomlfile", "settings")
#: (lower, upper): upper may import lower and everything lower may import
EDGES = (
    ("pipeline", "boards"), ("boards", "robot"), ("robot", "sim"), ("sim", "controllers"),
    ("controllers", "learn"), ("learn", "experiments"),
    ("robot", "codegen"), ("codegen", "verify"),
    ("telemetry", "codegen"),
    ("telemetry", "hil"), ("controllers", "hil"), ("verify", "hil"),
    ("experiments", "viz"), ("telemetry", "viz"),
)
TOP = "cli"


def allowed() -> dict[str, set[str]]:
    """Each layer -> the bvq layers it may import (the transitive closure of EDGES, plus leaves)."""
    layers = {x for e in EDGES for x in e}
    below: dict[str, set[str]] = {x: set() for x in layers}
    changed = True
    while changed:
        changed = False
        for lo, hi in EDGES:
            new = {lo} | below[lo]
            if not new <= below[hi]:
                below[hi] |= new
                changed = True
    out = {x: below[x] | set(LEAVES) for x in layers}
    out.update({leaf: set(LEAVES[:i]) for i, leaf in enumerate(LEAVES)})
    out[TOP] = set(out) | {TOP}
    return out


def layer_of(path: Path) -> str:
    """The subpackage a module is in; ``bvq/__main__.py`` (``python -m bvq``) is the CLI's."""
    rel = path.relative_to(PKG)
    if rel.parts == ("__main__.py",):
        return TOP
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def bvq_imports(path: Path) -> list[tuple[int, str]]:
    """(line, layer) of every bvq import in the file, at any depth (function-local ones too)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}:{node.lineno}: relative import; write it absolute"
            m = node.module or ""
            names = [f"{m}.{a.name}" for a in node.names] if m == "bvq" else [m]
        else:
            continue
        for name in names:
            parts = name.split(".")
            if parts[0] == "bvq" and len(parts) > 1:
                out.append((node.lineno, parts[1]))
    return out


MODULES = sorted(p for p in PKG.rglob("*.py") if p.name != "__init__.py" or p.parent != PKG)


def test_every_module_is_seen():
    assert len(MODULES) > 50 and all(layer_of(p) for p in MODULES)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_imports_point_down(path):
    rules = allowed()
    me = layer_of(path)
    assert me in rules, f"bvq/{me} has no place in the layer order of tests/test_layering.py"
    bad = [f"line {n}: bvq.{dep}" for n, dep in bvq_imports(path) if dep != me and dep not in rules[me]]
    assert not bad, f"{path.relative_to(PKG.parent)} ({me}) imports above its layer: {', '.join(bad)}"


def test_the_rules_catch_a_back_edge(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("def f():\n    from bvq.cli.train_cmd import command\n    import bvq.experiments.stats\n")
    deps = [d for _, d in bvq_imports(f)]
    assert deps == ["cli", "experiments"]
    rules = allowed()
    assert "cli" not in rules["experiments"] and "experiments" not in rules["learn"]
    assert "codegen" not in rules["telemetry"] and "telemetry" in rules["codegen"]
    assert rules["errors"] == set() and "errors" in rules["pipeline"]


def module_name(path: Path) -> str:
    """``bvq/experiments/adapt.py`` -> ``bvq.experiments.adapt`` (a package is its ``__init__``)."""
    parts = path.relative_to(PKG.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_imports(path: Path, known: set[str]) -> set[str]:
    """The bvq modules the file imports, at any depth: ``from bvq.a import b`` is ``bvq.a.b`` when
    that is a module, else ``bvq.a``."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name in known}
        elif isinstance(node, ast.ImportFrom):
            subs = {f"{node.module}.{a.name}" for a in node.names} & known
            out |= subs or ({node.module} & known)
    return out


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per strongly connected component of more than one module (or a self-import)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out = []

    def visit(v: str) -> None:  # Tarjan's algorithm
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while not comp or comp[-1] != v:
                comp.append(stack.pop())
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


SUBPACKAGES = sorted(p.name for p in PKG.iterdir() if (p / "__init__.py").exists())


@pytest.mark.parametrize("sub", SUBPACKAGES)
def test_no_import_circle_inside_a_subpackage(sub):
    """Imports hidden inside functions count: a circle is a circle wherever its imports sit."""
    files = {module_name(p): p for p in (PKG / sub).rglob("*.py")}
    graph = {m: module_imports(p, set(files)) - {m} for m, p in files.items()}
    found = cycles(graph)
    assert not found, f"bvq/{sub}: import circles: " + "; ".join(" <-> ".join(c) for c in found)


def test_a_circle_is_found(tmp_path):
    pkg = tmp_path / "bvq" / "p"
    pkg.mkdir(parents=True)
    (pkg / "a.py").write_text("from bvq.p.b import x\n")
    (pkg / "b.py").write_text("def f():\n    from bvq.p import c\n")
    (pkg / "c.py").write_text("import bvq.p.a\n")
    (pkg / "d.py").write_text("from bvq.p import a\n")
    known = {"bvq.p.a", "bvq.p.b", "bvq.p.c", "bvq.p.d"}
    graph = {f"bvq.p.{n}": module_imports(pkg / f"{n}.py", known) for n in "abcd"}
    assert graph["bvq.p.b"] == {"bvq.p.c"} and graph["bvq.p.d"] == {"bvq.p.a"}
    assert cycles(graph) == [["bvq.p.a", "bvq.p.b", "bvq.p.c"]]
    assert cycles({**graph, "bvq.p.c": set()}) == []


MAX_LINES = 60


def long_functions(path: Path) -> list[str]:
    """``name (n lines)`` for every function or method in the file longer than MAX_LINES."""
    return [f"{node.name} ({node.end_lineno - node.lineno + 1} lines)"
            for node in ast.walk(ast.parse(path.read_text(), str(path)))
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            and node.end_lineno - node.lineno + 1 > MAX_LINES]


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_no_function_over_60_lines(path):
    long = long_functions(path)
    assert not long, f"{path.relative_to(PKG.parent)}: over {MAX_LINES} lines: {', '.join(long)}"


def test_a_long_function_is_found(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("def short():\n    pass\n\n\nclass C:\n    def long(self):\n" + "        x = 1\n" * 60)
    assert long_functions(f) == ["long (61 lines)"]


def private_uses(path: Path) -> list[str]:
    """``module._name`` for every private name the file takes from another bvq module: imported
    (``from bvq.m import _name``) or read off an imported module (``m._name``)."""
    tree = ast.parse(path.read_text(), str(path))
    out, aliases = [], {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("bvq"):
            for a in node.names:
                if a.name.startswith("_"):
                    out.append(f"{node.module}.{a.name}")
                aliases[a.asname or a.name] = f"{node.module}.{a.name}"
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("bvq"):
                    aliases[a.asname or a.name] = a.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                and node.attr.startswith("_") and not node.attr.startswith("__")):
            out.append(f"{aliases[node.value.id]}.{node.attr}")
    return out


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_no_private_helper_is_used_across_modules(path):
    used = private_uses(path)
    assert not used, f"{path.relative_to(PKG.parent)} uses another module's private names: {', '.join(used)}"


def test_a_private_use_is_found(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("from bvq.experiments import report\nfrom bvq.experiments.figures import _fig, png\n"
                 "import bvq.x as x\n\ndef f(obj):\n    return report._csv(1), x._y, obj._z, report.__name__\n")
    assert sorted(private_uses(f)) == ["bvq.experiments.figures._fig", "bvq.experiments.report._csv", "bvq.x._y"]


def unexplained_local_imports(path: Path) -> list[str]:
    """``function:line`` of every function whose imports come with no comment saying why they are
    there (``deferred`` for a heavy import, ``cycle`` for one that breaks a circle), on an import's
    line or on the line just above the first."""
    lines = path.read_text().splitlines()
    out = []
    for f in ast.walk(ast.parse("\n".join(lines), str(path))):
        if not isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        imports = [n for n in ast.walk(f) if isinstance(n, (ast.Import, ast.ImportFrom))]
        if not imports:
            continue
        first = min(n.lineno for n in imports)
        text = " ".join([lines[first - 2], *(lines[n.lineno - 1] for n in imports)]).lower()
        if "deferred" not in text and "cycle" not in text:
            out.append(f"{f.name}:{first}")
    return out


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_imports_inside_functions_say_why(path):
    bad = unexplained_local_imports(path)
    assert not bad, (f"{path.relative_to(PKG.parent)}: imports inside functions without a comment saying "
                     f"which heavy import they defer or which cycle they break: {', '.join(bad)}")


def test_an_unexplained_local_import_is_found(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("def a():\n    import os\n    import re\n\n\ndef b():\n    import scipy  # deferred: slow\n"
                 "    import numpy\n\n\ndef c():\n    # breaks the cycle a <-> c\n    from m import a\n")
    assert unexplained_local_imports(f) == ["a:2"]
