"""The package's shape, checked from its own files: who may import whom, no hidden imports, no cycles,
and a numpydoc Parameters / Returns section on every public function, class and method.

docs/architecture.md states the rules these tests keep.
"""

from __future__ import annotations

import ast
import dataclasses
import enum
import importlib
import inspect
import pkgutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

import shaketable

SRC = Path(shaketable.__file__).parent
PACKAGE = "shaketable"


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(SRC.rglob("*.py")):
        parts = path.relative_to(SRC.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _modules()


def _targets(module: str, node: ast.Import | ast.ImportFrom) -> list[str]:
    """The first-party modules an import statement loads (``from .x import y`` is ``x.y`` when that is a module)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name.split(".")[0] == PACKAGE]
    if node.level:
        package = module if MODULES[module].name == "__init__.py" else module.rsplit(".", 1)[0]
        base = package.split(".")[: len(package.split(".")) - node.level + 1]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module or ""
    if target.split(".")[0] != PACKAGE:
        return []
    return [f"{target}.{a.name}" if f"{target}.{a.name}" in MODULES else target for a in node.names]


def _imports(module: str) -> tuple[set[str], list[tuple[int, str]]]:
    """(modules imported when ``module`` is imported, [(line, module)] imported inside a function)."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    top: set[str] = set()
    local: list[tuple[int, str]] = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child.test):
                continue  # annotations only: never executed
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                for target in _targets(module, child):
                    (local.append((child.lineno, target)) if in_function else top.add(target))
            visit(child, in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)))

    visit(tree, False)
    return top, local


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _loads_numba(module: str) -> bool:
    """Whether importing ``module`` loads numba (a compiled kernel module)."""
    text = MODULES[module].read_text(encoding="utf-8")
    return module.startswith(f"{PACKAGE}._kernels.") and ("from numba" in text or "from ._jit import njit" in text)


# First-party modules a function may import when it runs: those that load numba (the compiled kernels);
# plotting, the one module that loads matplotlib (a result's ``.plot()`` hands off to it); the long-record path
# (block moments, the streamed estimate, its Dask helpers), which only a record of 1e6 samples or more, a file
# read a chunk at a time or a scheduler takes; and the verdict, which the CLI needs only when a limit is given.
# docs/architecture.md gives each one's reason; LAZY_IMPORTERS says who may import the last two inside a function.
LAZY_IMPORTERS = {
    f"{PACKAGE}.blocksums": {f"{PACKAGE}.estimators._base"},
    f"{PACKAGE}.longrecord": {f"{PACKAGE}.estimation"},
    f"{PACKAGE}._cluster": {f"{PACKAGE}.estimation"},
    f"{PACKAGE}.verdict": {f"{PACKAGE}.cli._common", f"{PACKAGE}.cli.estimate"},
}
LAZY = {m for m in MODULES if _loads_numba(m)} | {f"{PACKAGE}.plotting"} | set(LAZY_IMPORTERS)


def test_first_party_imports_are_at_module_level():
    hidden = [f"{MODULES[m].relative_to(SRC.parent)}:{line} imports {t}"
              for m in MODULES for line, t in _imports(m)[1] if t not in LAZY]
    assert not hidden, "function-local imports of first-party modules:\n" + "\n".join(hidden)


def test_lazy_paths_are_imported_only_where_declared():
    # The long-record path and the verdict are imported inside a function only by the modules that skip them on a
    # small record's way; anywhere else they are imported at the top like any module.
    stray = [f"{MODULES[m].relative_to(SRC.parent)}:{line} imports {t}"
             for m in MODULES for line, t in _imports(m)[1] if t in LAZY_IMPORTERS and m not in LAZY_IMPORTERS[t]]
    assert not stray, "function-local imports of the long-record path or the verdict outside their table:\n" + \
        "\n".join(stray)


def test_a_small_estimate_loads_neither_the_long_record_path_nor_the_verdict():
    # A fresh process, as `shaketable estimate rec.csv` runs: the default method and the least squares.
    code = ("import sys, contextlib, io; from shaketable.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    assert main(['estimate', sys.argv[1], '--f0', '5', '--seed', '1']) == 0\n"
            "    assert main(['estimate', sys.argv[1], '--f0', '5', '--method', 'ls']) == 0\n"
            "print(' '.join(sorted(m for m in sys.modules if m.startswith('shaketable'))))")
    t = np.arange(1000) / 1000.0
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "rec.csv"
        np.savetxt(path, np.column_stack([t, 4 * np.sin(2 * np.pi * 5 * t) + 0.3 * np.sin(2 * np.pi * 15 * t)]),
                   delimiter=",", header="time [s],accel [m/s^2]", comments="")
        out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True,
                             check=True).stdout.split()
    assert f"{PACKAGE}.estimation" in out and f"{PACKAGE}.io.csvfile" in out  # the test reached the estimate
    loaded = sorted(set(LAZY_IMPORTERS) & set(out))
    assert not loaded, f"a 1e3-sample CSV's estimate loaded {loaded}"


def test_no_import_cycle():
    graph = {m: {t for t in _imports(m)[0] if t in MODULES and t != m} for m in MODULES}
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def walk(m: str, path: list[str]) -> None:
        state[m] = 1
        for t in sorted(graph[m]):
            if state.get(t) == 1:
                cycles.append(path[path.index(t):] + [t] if t in path else [m, t])
            elif t not in state:
                walk(t, path + [t])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            walk(m, [m])
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def _reach(module: str) -> set[str]:
    """Every first-party module ``module`` imports, directly or not, at module level or in a function;
    plotting, which sits above everything and which a result's ``.plot()`` hands off to, and the package's
    own ``__init__`` (the public facade) are not followed."""
    seen: set[str] = set()
    todo = [module]
    while todo:
        m = todo.pop()
        top, local = _imports(m)
        for t in top | {t for _, t in local}:
            if t in MODULES and t not in seen:
                seen.add(t)
                if t not in (PACKAGE, f"{PACKAGE}.plotting"):
                    todo.append(t)
    return seen


# (layer, what it must never reach): the table does not know who estimates it, the readers know nothing of
# analysis, the mathematics knows neither files nor the command line, nothing below the CLI imports it.
FORBIDDEN = [
    ("plant", ("estimators", "estimation", "tracking", "cancellation", "io", "cli", "batch", "report")),
    ("io", ("estimators", "estimation", "tracking", "plant", "cancellation", "cli", "batch", "report")),
    ("harmonics", ("estimators", "estimation", "io", "plant", "cli")),
    ("distortion", ("estimators", "estimation", "io", "plant", "cli")),
    ("_kernels", ("estimators", "estimation", "io", "plant", "tracking", "cli")),
    ("estimators", ("estimation", "io", "plant", "tracking", "cli", "batch", "report")),
    ("tracking", ("plant", "cancellation", "cli", "batch", "report")),
]


@pytest.mark.parametrize("layer, forbidden", FORBIDDEN, ids=[layer for layer, _ in FORBIDDEN])
def test_layers(layer, forbidden):
    inside = [m for m in MODULES if m == f"{PACKAGE}.{layer}" or m.startswith(f"{PACKAGE}.{layer}.")]
    assert inside, layer
    bad = sorted({f"{m} -> {t}" for m in inside for t in _reach(m)
                  if any(t == f"{PACKAGE}.{f}" or t.startswith(f"{PACKAGE}.{f}.") for f in forbidden)})
    assert not bad, f"{layer} reaches what it must not:\n" + "\n".join(bad)


def test_only_the_cli_imports_the_cli():
    bad = [m for m in MODULES if not m.startswith(f"{PACKAGE}.cli") and m != f"{PACKAGE}.__main__"
           and any(t.startswith(f"{PACKAGE}.cli") for t in _imports(m)[0] | {t for _, t in _imports(m)[1]})]
    assert not bad


# --- numpydoc sections on the public API -------------------------------------------------------------------
CHECKS = {"GL08", "PR01", "PR02", "RT01"}


def _public_modules() -> list[str]:
    return [m for m in MODULES if not any(part.startswith("_") for part in m.split(".")[1:])]


def _public_objects():
    """(qualified name, object) of every public function, class and method defined in a public module."""
    for name in _public_modules():
        module = importlib.import_module(name)
        for attr, obj in vars(module).items():
            if attr.startswith("_") or getattr(obj, "__module__", None) != name:
                continue
            if inspect.isfunction(obj):
                yield f"{name}.{attr}", obj
            elif inspect.isclass(obj):
                yield f"{name}.{attr}", obj
                for meth, member in vars(obj).items():
                    if meth.startswith("_"):
                        continue
                    if inspect.isfunction(member) or isinstance(member, (staticmethod, classmethod, property)):
                        yield f"{name}.{attr}.{meth}", member


def test_public_api_has_numpydoc_sections():
    validate = pytest.importorskip("numpydoc.validate")
    missing = []
    docscrape = pytest.importorskip("numpydoc.docscrape")
    for qualname, obj in _public_objects():
        result = validate.validate(qualname)
        for code, message in result["errors"]:
            if code == "PR01" and dataclasses.is_dataclass(obj):
                # A result type documents its fields as Attributes (or Parameters): either is enough.
                doc = docscrape.NumpyDocString(inspect.getdoc(obj) or "")
                named = {n.strip() for p in doc["Attributes"] + doc["Parameters"] for n in p.name.split(",")}
                if {f.name for f in dataclasses.fields(obj) if f.init} <= named:
                    continue
            if code == "PR01" and inspect.isclass(obj) and issubclass(obj, enum.Enum):
                continue  # an enumeration's "parameters" are Enum's own constructor's; its members are the API
            if code in CHECKS:
                missing.append(f"{qualname}: {code} {message}")
    assert not missing, f"{len(missing)} public docstrings lack a section:\n" + "\n".join(missing)


def test_every_module_is_seen():
    """The checks above walk the source tree; the tree and the importable package agree."""
    found = {m.name for m in pkgutil.walk_packages(shaketable.__path__, f"{PACKAGE}.")}
    assert found <= set(MODULES)
