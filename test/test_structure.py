"""The installed package's shape, read from its source with `ast`: no import cycle between
its modules, no module over 800 lines, no function over 80 lines but the numba kernels
of the core listed in `LONG_KERNELS` (each with why it stays whole), and numpydoc
Parameters (and Returns) on every public function of every module.
"""

from __future__ import annotations

import ast
from graphlib import CycleError, TopologicalSorter
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "ehaco_ros"
MAX_MODULE_LINES = 800
MAX_FUNCTION_LINES = 80
# The numba kernels of the core over MAX_FUNCTION_LINES ("module:function" under PACKAGE),
# each one compiled loop kept whole, and why
LONG_KERNELS = {
    "core/field/fill.py:geodesic_fill": "one bucket-queue loop; split, a call per cell",
    "core/field/band.py:geodesic_band": "one A* bucket loop; half of it is the docstring's proof",
    "core/merge.py:merge_paths": "one A* loop over the move graph; 41 of its lines are docs",
    "core/settle.py:settle_iteration": "Steps 6-8 in one call; each piece would take its 19 args",
    "core/settle.py:run_iterations": "a chunk's iterations in one call: the GIL taken once a chunk",
    "core/smoothing.py:_smooth_indices": "one string-pulling loop; split, a call per vertex",
    "core/walk.py:walk": "one ant's step loop; split, a call per step",
    "core/walk.py:walk_ants": "the loop over a batch of ants; split, a call per ant",
}


def _modules(root: Path = PACKAGE) -> dict[str, Path]:
    """Dotted module name -> file, for every .py under `root` (a package is its
    __init__)."""
    out = {}
    for f in sorted(root.rglob("*.py")):
        parts = f.relative_to(root.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def _top_level_imports(
    tree: ast.Module, type_hints: bool = False
) -> list[ast.Import | ast.ImportFrom]:
    """The imports run when the module is imported: module level, inside top-level
    if/try blocks, not inside functions or classes (a lazy import cannot close a cycle
    at import time) nor, unless `type_hints`, under ``if TYPE_CHECKING``."""
    found: list[ast.Import | ast.ImportFrom] = []
    stack = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            found.append(node)
        elif isinstance(node, ast.If):
            if type_hints or "TYPE_CHECKING" not in ast.unparse(node.test):
                stack += node.body + node.orelse
        elif isinstance(node, ast.Try):
            stack += node.body + node.orelse + node.finalbody
            for handler in node.handlers:
                stack += handler.body
    return found


def import_graph(root: Path = PACKAGE, type_hints: bool = False) -> dict[str, set[str]]:
    """Module -> the package's modules it imports at import time (with `type_hints`,
    also those it imports for type checking only). ``from pkg import name`` counts as
    importing pkg.name when that is a module, else pkg."""
    mods = _modules(root)
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in _top_level_imports(ast.parse(path.read_text()), type_hints):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                targets = [
                    f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names
                ]
            graph[name] |= {t for t in targets if t in mods and t != name}
    return graph


def _functions(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node


def _public_functions(tree: ast.Module):
    """(qualified name, node) of the public functions and methods (not inside a private
    class)."""
    stack = [("", n) for n in tree.body]
    while stack:
        prefix, node = stack.pop()
        if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            stack += [(f"{prefix}{node.name}.", n) for n in node.body]
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            if not node.name.startswith("_"):
                yield prefix + node.name, node


def _arguments(fn: ast.FunctionDef) -> list[str]:
    a = fn.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    names += [x.arg for x in (a.vararg, a.kwarg) if x is not None]
    return [n for n in names if n not in ("self", "cls")]


@pytest.mark.parametrize("type_hints", [False, True], ids=["at import", "with type hints"])
def test_no_import_cycle(type_hints):
    """No cycle at import time, nor one that imports for type checking would close (a
    module that names another's class in its hints depends on it as much)."""
    try:
        order = list(TopologicalSorter(import_graph(type_hints=type_hints)).static_order())
    except CycleError as e:
        pytest.fail(f"import cycle: {' -> '.join(e.args[1])}")
    assert "ehaco_ros.scheduler" in order and "ehaco_ros.scheduling.base" in order


def test_the_cycle_check_sees_a_cycle(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from pkg import b\n")
    (pkg / "b.py").write_text("def f():\n    from pkg import a\n")  # lazy: no cycle
    assert import_graph(pkg) == {"pkg": set(), "pkg.a": {"pkg.b"}, "pkg.b": set()}
    (pkg / "b.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import pkg.a\n"
    )
    assert import_graph(pkg)["pkg.b"] == set()
    assert import_graph(pkg, type_hints=True)["pkg.b"] == {"pkg.a"}
    (pkg / "b.py").write_text("from .a import x\n")
    with pytest.raises(CycleError):
        list(TopologicalSorter(import_graph(pkg)).static_order())


def test_no_module_over_800_lines():
    long = {
        str(f.relative_to(PACKAGE)): n
        for f in _modules().values()
        if (n := len(f.read_text().splitlines())) > MAX_MODULE_LINES
    }
    assert not long, long


def _numba_kernel(fn: ast.FunctionDef) -> bool:
    """Decorated with ``nb.njit``/``numba.njit`` (with or without arguments)."""
    return any("njit" in ast.unparse(d) for d in fn.decorator_list)


def long_functions(root: Path, exempt: dict[str, str]) -> tuple[dict[str, int], set[str]]:
    """The functions under `root` over MAX_FUNCTION_LINES ("module:function" -> lines)
    but the core's numba kernels named in `exempt`, and the names of `exempt` so
    excused (each of them a long numba kernel of the core)."""
    long, excused = {}, set()
    for f in _modules(root).values():
        rel = f.relative_to(root)
        for fn in _functions(ast.parse(f.read_text())):
            if (n := fn.end_lineno - fn.lineno + 1) <= MAX_FUNCTION_LINES:
                continue
            name = f"{rel.as_posix()}:{fn.name}"
            if name in exempt and rel.parts[0] == "core" and _numba_kernel(fn):
                excused.add(name)
            else:
                long[name] = n
    return long, excused


def test_no_function_over_80_lines_but_the_listed_numba_kernels():
    long, excused = long_functions(PACKAGE, LONG_KERNELS)
    assert not long, long
    assert excused == set(LONG_KERNELS), f"not long numba kernels: {set(LONG_KERNELS) - excused}"


def test_the_length_check_excuses_only_listed_long_kernels(tmp_path):
    body = "".join(f"    x{i} = {i}\n" for i in range(MAX_FUNCTION_LINES))
    (tmp_path / "core").mkdir()
    (tmp_path / "pipeline").mkdir()
    for d in ("core", "pipeline"):
        (tmp_path / d / "__init__.py").write_text("")
    kernel = f"@nb.njit(**JIT)\ndef k():\n{body}\n\ndef plain():\n{body}"
    (tmp_path / "core" / "m.py").write_text(kernel)
    (tmp_path / "pipeline" / "p.py").write_text(kernel)
    exempt = dict.fromkeys(["core/m.py:k", "core/m.py:plain", "pipeline/p.py:k"], "why")
    long, excused = long_functions(tmp_path, exempt)
    assert excused == {"core/m.py:k"}
    assert set(long) == {"core/m.py:plain", "pipeline/p.py:k", "pipeline/p.py:plain"}
    assert long_functions(tmp_path, {})[0].keys() >= {"core/m.py:k"}


def numpydoc_problems(source: str) -> list[str]:
    """What the public functions of `source` lack: a docstring, a Parameters section
    naming every argument, a Returns section when they return a value (not for
    properties)."""
    missing = []
    for name, fn in _public_functions(ast.parse(source)):
        doc = ast.get_docstring(fn) or ""
        if not doc:
            missing.append(f"{name}: no docstring")
            continue
        args = _arguments(fn)
        if args and "Parameters\n----------" not in doc:
            missing.append(f"{name}: no Parameters")
            continue
        named = set()
        for line in doc.partition("Parameters\n----------")[2].splitlines():
            if set(line) == {"-"}:  # the next section's underline
                break
            if line and not line.startswith(" "):
                named |= {w.strip().lstrip("*") for w in line.partition(" : ")[0].split(",")}
        missing += [f"{name}: {a} not in Parameters" for a in args if a not in named]
        returns = fn.returns is not None and ast.unparse(fn.returns) not in ("None", "NoReturn")
        is_property = any("property" in ast.unparse(d) for d in fn.decorator_list)
        if returns and not is_property and "Returns\n-------" not in doc:
            missing.append(f"{name}: no Returns")
    return missing


@pytest.mark.parametrize("path", _modules().values(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_public_functions_have_numpydoc(path):
    assert not numpydoc_problems(path.read_text())


def test_the_numpydoc_check_sees_what_is_missing():
    source = '''
def f(a: int, b: int) -> int:
    """Sum.

    Parameters
    ----------
    a : int
    """


class K:
    def m(self) -> int:
        """No Returns."""

    @property
    def p(self) -> int:
        """A property needs no Returns."""

    def _private(self, x):
        pass


def g(x, y):
    """Both.

    Parameters
    ----------
    x, y : float
        Metres.
    """
'''
    assert sorted(numpydoc_problems(source)) == [
        "K.m: no Returns",
        "f: b not in Parameters",
        "f: no Returns",
    ]
