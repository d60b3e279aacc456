"""The package's layout: layers without import cycles, private names kept inside
their package, modules of a readable length, and a light command line.

The module graph is read from the sources with :mod:`ast` (every import,
those inside functions too: a deferred import is still a dependency), so the
checks see what a reader sees.
"""
from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "ppfctl"
MAX_LINES = 600


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))
           if "__pycache__" not in p.parts}


def package_of(module: str) -> str:
    """The package a module's private names belong to (a package's own for its ``__init__``)."""
    path = MODULES[module]
    return module if path.name == "__init__.py" else module.rpartition(".")[0]


def is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


class Import:
    """One imported name: the module it comes from and, if any, the name in it."""

    def __init__(self, module: str, name: str | None, line: int):
        self.module, self.name, self.line = module, name, line


def imports_of(module: str, source: str | None = None
               ) -> tuple[list[Import], dict[str, str], ast.Module]:
    """The imports of `module` (resolved to full module names) and the local
    names bound to imported modules; `source` replaces the module's file."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8") if source is None else source)
    pkg = package_of(module).split(".")
    out: list[Import] = []
    aliases: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "ppfctl":
                    out.append(Import(a.name, None, node.lineno))
                    if a.asname:
                        aliases[a.asname] = a.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[:len(pkg) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "ppfctl":
                continue
            for a in node.names:
                sub = f"{target}.{a.name}"
                if sub in MODULES:
                    out.append(Import(sub, None, node.lineno))
                    aliases[a.asname or a.name] = sub
                else:
                    out.append(Import(target, a.name, node.lineno))
    return out, aliases, tree


GRAPH = {m: imports_of(m) for m in MODULES}


def edges() -> dict[str, set[str]]:
    return {m: {i.module for i in imps if i.module in MODULES and i.module != m}
            for m, (imps, _, _) in GRAPH.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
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
                out.append(sorted(comp))

    sys.setrecursionlimit(max(1000, 10 * len(graph)))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_walk_sees_the_package():
    assert {"ppfctl", "ppfctl.jit", "ppfctl.loop.registry", "ppfctl.engine.driver"} <= set(MODULES)
    assert "ppfctl.params.model" in edges()["ppfctl.blocks.plant"]


def test_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle():
    found = cycles(edges())
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


#: The layers, in the order of README's Layout: a module imports from its own
#: layer and the ones before it (``ppfctl/__init__.py``, the package's face, from any).
LAYERS = ("jit", "params", "blocks", "loop", "engine", "simulation", "analysis", "plotting",
          "studies", "cli")
#: The one import against that order: a run's result computes its metrics when made.
UPWARD = {("ppfctl.simulation.result", "ppfctl.analysis.metrics")}


def layer_of(module: str) -> str:
    return module.split(".")[1] if module != "ppfctl" else "ppfctl"


def test_layers_import_only_from_the_layers_before_them():
    bad = []
    for a, targets in edges().items():
        if a == "ppfctl":
            continue
        for b in sorted(targets):
            if LAYERS.index(layer_of(b)) > LAYERS.index(layer_of(a)) and (a, b) not in UPWARD:
                bad.append(f"{a} -> {b}")
    assert not bad, "imports against the layer order:\n" + "\n".join(bad)


def test_every_subpackage_is_a_layer():
    assert {layer_of(m) for m in MODULES} - {"ppfctl"} == set(LAYERS)


def private_uses(module: str, source: str | None = None) -> list[str]:
    """Private names `module` takes from another package: ``from X import _n``,
    a private module on the path, or ``alias._n`` of an imported module."""
    imps, aliases, tree = GRAPH[module] if source is None else imports_of(module, source)
    home = package_of(module)
    bad = []
    for i in imps:
        if i.module not in MODULES and i.module.rpartition(".")[0] in MODULES:
            continue  # an attribute of a package, checked as a name below
        owner = package_of(i.module) if i.module in MODULES else i.module
        path_private = any(is_private(p) for p in i.module.split("."))
        if owner != home and (path_private or (i.name and is_private(i.name))):
            bad.append(f"{module}:{i.line}: {i.module}{'.' + i.name if i.name else ''}")
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in aliases and is_private(node.attr)):
            target = aliases[node.value.id]
            if package_of(target) != home:
                bad.append(f"{module}:{node.lineno}: {target}.{node.attr}")
    return bad


def test_private_checker_sees_both_forms():
    """A private name taken across packages is found in both spellings; one
    taken from a sibling module of the same package is allowed."""
    across = ("from ..engine.driver import _entry\n"
              "from ..engine import driver as d\n"
              "d._copy\n")
    found = private_uses("ppfctl.simulation.simulate", across)
    assert [f.rsplit(": ", 1)[1] for f in found] == ["ppfctl.engine.driver._entry",
                                                     "ppfctl.engine.driver._copy"]
    inside = "from .radau import _radau_attempt\nfrom . import common as c\nc._copy\n"
    assert private_uses("ppfctl.engine.driver", inside) == []


def test_no_private_name_crosses_a_package():
    bad = [b for m in MODULES for b in private_uses(m)]
    assert not bad, "private names used outside their package:\n" + "\n".join(bad)


def test_modules_are_short_or_say_why():
    long = []
    for m, path in MODULES.items():
        text = path.read_text(encoding="utf-8")
        n = text.count("\n")
        doc = ast.get_docstring(ast.parse(text)) or ""
        if n > MAX_LINES and not any(line.startswith("Length:") for line in doc.splitlines()):
            long.append(f"{m}: {n} lines")
    assert not long, f"over {MAX_LINES} lines without a 'Length:' reason: {long}"


def test_every_package_says_why_it_exists():
    bare = [m for m, p in MODULES.items() if p.name == "__init__.py"
            and len(ast.get_docstring(ast.parse(p.read_text(encoding="utf-8"))) or "") < 80]
    assert not bare, f"packages without a docstring giving their reason: {bare}"


def readme_layout() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return text.split("## Layout", 1)[1].split("\n## ", 1)[0]


def test_readme_layout_matches_the_tree():
    layout = readme_layout()
    named = set(re.findall(r"`([a-z0-9_]+)/?`", layout))
    tree = set()
    for m, path in MODULES.items():
        parts = m.split(".")[1:]
        if parts[:2] == ["analysis", "symbolic"]:
            parts = parts[:2]  # "one module per part of the paper"
        tree |= {p for p in parts if not p.startswith("_")}
    missing = sorted(tree - named)
    assert not missing, f"README's Layout does not name: {missing}"
    stale = sorted(n for n in named - tree
                   if n not in {"tests", "benchmarks", "examples", "docs", "data", "ppfctl"})
    assert not stale, f"README's Layout names what the tree does not have: {stale}"


def _fresh(code: str) -> set[str]:
    """The top-level modules a fresh interpreter has loaded after running `code`."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys\n"
                          "print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))"],
                         capture_output=True, text=True, env=env, check=True, cwd=ROOT)
    return set(out.stdout.split())


def test_the_command_line_starts_without_numba_or_control():
    loaded = _fresh("from ppfctl.cli.app import build_parser\nbuild_parser()")
    assert "ppfctl" in loaded
    assert not {"numba", "control", "sympy"} & loaded, sorted({"numba", "control", "sympy"}
                                                              & loaded)


def test_numeric_verification_does_not_import_sympy():
    loaded = _fresh("import ppfctl.analysis.verify")
    assert "numpy" in loaded and "sympy" not in loaded


@pytest.mark.parametrize("name", ["simulate", "closed_loop", "sweep", "ControllerSpec"])
def test_public_names_resolve(name):
    import ppfctl

    assert name in ppfctl.__all__ and callable(getattr(ppfctl, name))


def test_numba_cache_key_covers_every_module(tmp_path):
    """An edit of a module without compiled code (its constants are frozen into
    the compiled callers) or deep in a subpackage changes the key."""
    from ppfctl.jit import _sources_digest

    (tmp_path / "sub" / "deeper").mkdir(parents=True)
    (tmp_path / "kernels.py").write_text("@jit\ndef f(x):\n    return x + OFFSET\n")
    (tmp_path / "sub" / "layout.py").write_text("OFFSET = 6\n")
    (tmp_path / "sub" / "deeper" / "codes.py").write_text("CODES = {}\n")
    keys = [_sources_digest(str(tmp_path))]
    (tmp_path / "sub" / "layout.py").write_text("OFFSET = 7\n")
    keys.append(_sources_digest(str(tmp_path)))
    (tmp_path / "sub" / "deeper" / "codes.py").write_text("CODES = {'zr': 6}\n")
    keys.append(_sources_digest(str(tmp_path)))
    (tmp_path / "sub" / "deeper" / "codes.py").rename(tmp_path / "sub" / "codes.py")
    keys.append(_sources_digest(str(tmp_path)))
    assert len(set(keys)) == 4
    assert _sources_digest(str(tmp_path)) == keys[-1]

