"""The architecture holds: layers import one way only (lazy imports included), no import cycle, every
method is declared once in the registry, and no module outside it names a method."""
import ast
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

import mtlib
from mtlib import cache
from mtlib.methods import registry
from mtlib.methods.solution import Solution

ROOT = pathlib.Path(mtlib.__file__).resolve().parent
#: the layers, lowest first; a module may import from its own layer and the layers before it
LAYERS = ["io", "paths", "cache", "model", "symbolic", "analysis", "methods", "workflows", "interfaces"]
TOP = {"mtlib", "mtlib.__main__"}  # the package's face: it may import from any layer


def _modules():
    out = {}
    for f in ROOT.rglob("*.py"):
        parts = ("mtlib",) + f.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = f
    return out


def _imports(name, path, modules):
    """Every mtlib module ``name`` imports, at the top or inside a function."""
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            subs = [f"{target}.{a.name}" for a in node.names]
            # `from pkg import submodule` imports the submodule; the package itself only for other names
            cands = [s for s in subs if s in modules] or [target]
        elif isinstance(node, ast.Import):
            cands = [a.name for a in node.names]
        else:
            continue
        found |= {c for c in cands if c in modules and c != name}
    return found


def _layer(name):
    parts = name.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else None


def test_layers_import_one_way_only():
    modules = _modules()
    wrong = []
    for name, path in modules.items():
        if name in TOP:
            continue
        mine = _layer(name)
        assert mine is not None, f"{name} is in no layer: put it in one of {LAYERS}"
        for dep in _imports(name, path, modules):
            if dep != "mtlib" and _layer(dep) is not None and _layer(dep) > mine:
                wrong.append(f"{name} -> {dep}")
            if dep == "mtlib":
                wrong.append(f"{name} -> mtlib (the top-level package)")
    assert not wrong, "imports against the layer order: " + ", ".join(sorted(wrong))


def test_no_import_cycle_between_modules():
    modules = _modules()
    graph = {n: {d for d in _imports(n, p, modules)
                 # a package importing its own submodules (re-exports) and a module importing its package
                 # are not cycles of the design
                 if not (d.startswith(n + ".") or n.startswith(d + "."))} for n, p in modules.items()}
    state, cycles = {}, []

    def visit(n, path):
        state[n] = 1
        for d in graph[n]:
            if state.get(d) == 1:
                cycles.append(path[path.index(d):] + [d])
            elif not state.get(d):
                visit(d, path + [d])
        state[n] = 2

    for n in graph:
        if not state.get(n):
            visit(n, [n])
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_no_method_name_outside_its_declaration():
    """A method is named only where it is registered (and in the docs, tests, notebooks)."""
    names = registry.names()
    pattern = re.compile(r"""["'](%s)["']""" % "|".join(map(re.escape, names)))
    declaring = {registry.get(n).run.__module__ for n in names}
    offenders = []
    for name, path in _modules().items():
        if name in declaring or name == "mtlib.methods.registry":
            continue
        code = ast.parse(path.read_text())
        exported = {id(c) for node in ast.walk(code) if isinstance(node, ast.Assign)
                    and any(getattr(t, "id", None) == "__all__" for t in node.targets) for c in ast.walk(node.value)}
        for node in ast.walk(code):
            if id(node) not in exported and isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in names:
                offenders.append(f"{name}:{node.lineno} {node.value!r}")
    assert pattern  # the names are what the registry says
    assert not offenders, "method names outside the modules that register them: " + ", ".join(offenders)


def test_no_function_over_80_lines():
    """Over 80 lines of code (the docstring not counted: the public entry points carry numpydoc sections)."""
    long = []
    for name, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                body = node.body
                documented = isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant)
                doc = body[0].end_lineno - body[0].lineno + 1 if documented else 0
                n = node.end_lineno - node.lineno + 1 - doc
                if n > 80:
                    long.append(f"{name}.{node.name} ({n} lines)")
    assert not long, "functions over 80 lines: " + ", ".join(long)


# ------------------------------------------------------------------ the registry
@pytest.fixture
def toy_method():
    def run(params, *, tol=1e-4, **options):
        import numpy as np

        return Solution.straight(params, "toy", np.linspace(0, 1, 5), onset_load=99.0, message="a toy")

    m = registry.register(registry.Method(name="toy", run=run, summary="a toy method for the tests",
                                          supports=lambda p: "toy refuses phi > 10" if p.phi > 10 else None))
    yield m
    registry.unregister("toy")


def test_a_registered_method_is_seen_by_solve_and_refuses_with_its_reason(toy_method):
    s = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, method="toy")
    assert s.method == "toy" and s.info["onset_load"] == 99.0 and s.converged
    with pytest.raises(ValueError, match="toy refuses phi > 10"):
        mtlib.solve(phi=11, eps=0.1, eta=1.0, method="toy")
    assert "toy" in registry.names() and "toy" in mtlib.describe(mtlib.Params(phi=2.5, eps=0.1, eta=1.0))["methods"]


def test_a_registered_method_is_a_cli_choice_with_its_summary(toy_method, capsys):
    from mtlib.interfaces.cli import build_parser, main

    assert main(["solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--method", "toy", "--json"]) == 0
    assert '"method": "toy"' in capsys.readouterr().out
    assert "a toy method for the tests" in build_parser()._subparsers._group_actions[0].choices["solve"].format_help()


def test_an_unknown_method_lists_the_known_ones():
    with pytest.raises(ValueError, match=r"method='nope' is unknown; allowed: \['newton'"):
        mtlib.solve(phi=2.5, eps=0.1, eta=1.0, method="nope")


@pytest.mark.slow
def test_python_dash_m_mtlib_is_the_mtlib_command():
    out = subprocess.run([sys.executable, "-m", "mtlib", "solve", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "variational" in out.stdout and "envelope" in out.stdout


# ------------------------------------------------------------------ the cache key covers the deriving code
def test_cache_fingerprint_changes_when_a_derivation_file_is_moved_or_renamed(tmp_path):
    tree = tmp_path / "mtlib"
    shutil.copytree(ROOT, tree, ignore=shutil.ignore_patterns("__pycache__"))
    before = cache.source_fingerprint(tree)
    assert before == cache.source_fingerprint(ROOT)
    (tree / "symbolic" / "ansatz_energy.py").rename(tree / "symbolic" / "renamed.py")
    renamed = cache.source_fingerprint(tree)
    assert renamed != before
    (tree / "symbolic" / "sub").mkdir()
    (tree / "symbolic" / "renamed.py").rename(tree / "symbolic" / "sub" / "renamed.py")
    assert cache.source_fingerprint(tree) not in (before, renamed)
    (tree / "model" / "energy.py").write_text((tree / "model" / "energy.py").read_text() + "\n# edited\n")
    assert cache.source_fingerprint(tree) != before


def test_the_architecture_document_lists_every_module():
    doc = (ROOT.parent / "docs" / "architecture.md").read_text()
    missing = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*.py")
               if p.name != "__init__.py" and p.name not in doc]
    assert not missing, f"docs/architecture.md does not list: {missing}"


def test_no_private_name_is_imported_from_another_module():
    """A helper another module needs is public in the module that owns it (``from x import _helper`` couples two
    modules through a name the owner may change freely)."""
    wrong = []
    for path in ROOT.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module != "__future__" and not (node.module or "").startswith(
                    ("sympy", "numpy", "scipy")):
                wrong += [f"{path.relative_to(ROOT)}: {a.name}" for a in node.names
                          if a.name.startswith("_") and not a.name.startswith("__")]
    assert not wrong, wrong
