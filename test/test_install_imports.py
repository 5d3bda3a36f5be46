"""The installed package imports only what it declares: every import in ehaco_ros/ (at module,
class or function level) is the standard library, ehaco_ros itself, or a dependency declared
in package.xml, unless it sits in a ``try:`` whose ``except`` catches ImportError (an
optional extra, such as matplotlib for the CLI's --png). The lab (lab/ehaco_lab) is not
installed with the planner, so the planner may not import it.
"""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "ehaco_ros"

# rosdep keys whose Python module is not the key without its "python3-" prefix
ROSDEP_MODULES = {"python3-yaml": "yaml", "python3-pil": "PIL"}
# pip distribution names (setup.py) whose module differs from the name
PIP_MODULES = {"PyYAML": "yaml", "Pillow": "PIL"}
RUNTIME_TAGS = ("depend", "exec_depend", "run_depend")
IMPORT_ERRORS = {"ImportError", "ModuleNotFoundError", "Exception", "BaseException"}


def declared_modules(package_xml: str) -> set[str]:
    """Top-level module names of package.xml's run-time dependencies: a ROS package is its
    own module (rclpy, nav_msgs, ...), a rosdep key python3-X is module X (ROSDEP_MODULES
    where that is not so)."""
    root = ET.fromstring(package_xml)
    modules = set()
    for tag in RUNTIME_TAGS:
        for el in root.iter(tag):
            key = (el.text or "").strip()
            if key.startswith("python3-"):
                modules.add(ROSDEP_MODULES.get(key, key.removeprefix("python3-")))
            elif key:
                modules.add(key)
    return modules


def _catches_import_error(handler: ast.ExceptHandler) -> bool:
    if handler.type is None:  # a bare except
        return True
    names = handler.type.elts if isinstance(handler.type, ast.Tuple) else [handler.type]
    return any(isinstance(n, ast.Name) and n.id in IMPORT_ERRORS for n in names)


def _guarded_nodes(tree: ast.AST) -> set[int]:
    """ids of the nodes inside the body of a try that catches ImportError."""
    guarded: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Try) and any(_catches_import_error(h) for h in node.handlers):
            for stmt in node.body:
                guarded.update(id(n) for n in ast.walk(stmt))
    return guarded


def undeclared_imports(source: str, allowed: set[str], filename: str = "<source>") -> list[str]:
    """'file:line module' for every unguarded import of a module that is neither the standard
    library, ehaco_ros, nor in `allowed`."""
    tree = ast.parse(source, filename)
    guarded = _guarded_nodes(tree)
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names = [node.module or ""]
        else:  # a relative import is the package itself
            continue
        if id(node) in guarded:
            continue
        for name in names:
            top = name.split(".")[0]
            if top not in sys.stdlib_module_names and top != "ehaco_ros" and top not in allowed:
                bad.append(f"{filename}:{node.lineno} {name}")
    return bad


def test_every_import_of_the_installed_package_is_declared():
    allowed = declared_modules((REPO / "package.xml").read_text())
    files = sorted(PACKAGE.rglob("*.py"))
    assert len(files) > 10  # the package was found
    bad = [
        b
        for f in files
        for b in undeclared_imports(f.read_text(), allowed, str(f.relative_to(REPO)))
    ]
    assert not bad, "imports not declared in package.xml: " + ", ".join(bad)


def test_the_rosdep_keys_are_in_setup_py_install_requires():
    """The non-ROS dependencies of package.xml are setup.py's install_requires too (pip
    installs of the package get them; the ROS client libraries come from ROS itself)."""
    tree = ast.parse((REPO / "setup.py").read_text())
    requires = next(
        kw.value
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        for kw in node.keywords
        if kw.arg == "install_requires"
    )
    pip_modules = {PIP_MODULES.get(e.value, e.value) for e in requires.elts}
    root = ET.fromstring((REPO / "package.xml").read_text())
    rosdep = {
        ROSDEP_MODULES.get(k, k.removeprefix("python3-"))
        for tag in RUNTIME_TAGS
        for k in ((el.text or "").strip() for el in root.iter(tag))
        if k.startswith("python3-")
    }
    assert rosdep and rosdep <= pip_modules, rosdep - pip_modules


# --------------------------------------------------------------------------- the checker itself

PACKAGE_XML = """<package format="3"><name>p</name>
  <exec_depend>rclpy</exec_depend><depend>nav_msgs</depend>
  <exec_depend>python3-numpy</exec_depend><exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pil</exec_depend><test_depend>python3-pytest</test_depend>
</package>"""


def test_declared_modules_maps_ros_packages_and_rosdep_keys():
    assert declared_modules(PACKAGE_XML) == {"rclpy", "nav_msgs", "numpy", "yaml", "PIL"}


@pytest.mark.parametrize(
    "source, bad",
    [
        ("import scipy\n", ["<source>:1 scipy"]),
        ("import os, tqdm.auto\n", ["<source>:1 tqdm.auto"]),
        ("from ehaco_lab.oracle import grid_graph\n", ["<source>:1 ehaco_lab.oracle"]),
        ("def f():\n    import matplotlib.pyplot as plt\n", ["<source>:2 matplotlib.pyplot"]),
        ("class C:\n    from scipy import sparse\n", ["<source>:2 scipy"]),
        # a try that does not catch ImportError guards nothing
        ("try:\n    import scipy\nexcept ValueError:\n    pass\n", ["<source>:2 scipy"]),
        # the handler of an optional import is not itself guarded
        ("try:\n    import a\nexcept ImportError:\n    import b\n", ["<source>:4 b"]),
    ],
)
def test_the_checker_finds_undeclared_imports(source, bad):
    assert undeclared_imports(source, {"numpy"}) == bad


@pytest.mark.parametrize(
    "source",
    [
        "from __future__ import annotations\nimport os\nimport sys\nfrom pathlib import Path\n",
        "import numpy as np\nfrom ehaco_ros.core import plan\nfrom . import maps\n",
        "try:\n    import matplotlib\nexcept ImportError:\n    matplotlib = None\n",
        "def f():\n    try:\n        import scipy\n    except (OSError, ModuleNotFoundError):\n"
        "        return None\n",
    ],
)
def test_the_checker_accepts_stdlib_declared_and_guarded_imports(source):
    assert undeclared_imports(source, {"numpy"}) == []
