"""The package's own rules: __init__ files only re-export, no name shadows a submodule,
importing compiles nothing. (The import layers are checked by ``lint-imports`` in make lint.)"""

import ast
import importlib
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import sgpgrid

ROOT = Path(sgpgrid.__file__).parent
PACKAGES = sorted(p for p in ROOT.rglob("__init__.py") if "__pycache__" not in p.parts)


@pytest.mark.parametrize("init", PACKAGES, ids=lambda p: str(p.relative_to(ROOT.parent)))
def test_init_files_hold_no_logic(init):
    tree = ast.parse(init.read_text())
    for node in tree.body:
        assert not isinstance(node, ast.FunctionDef | ast.ClassDef | ast.AsyncFunctionDef), (
            f"{init}: {node.name} is defined in an __init__; define it in a module"
        )


def _package_names():
    for init in PACKAGES:
        parts = init.parent.relative_to(ROOT.parent).parts
        yield ".".join(parts)


@pytest.mark.parametrize("name", list(_package_names()))
def test_no_public_name_shadows_a_submodule(name):
    package = importlib.import_module(name)
    for info in pkgutil.iter_modules(package.__path__):
        if info.name == "__main__":
            continue  # importing it runs the command line
        module = importlib.import_module(f"{name}.{info.name}")
        attribute = getattr(package, info.name, module)
        assert attribute is module, f"{name}.{info.name} is {attribute!r}, not the submodule"


def test_importing_compiles_nothing():
    code = (
        "import numba.core.registry as r, sgpgrid, sgpgrid.workspace, sgpgrid.analysis, "
        "sgpgrid.planning, sgpgrid.app.cli, gc\n"
        "from numba.core.dispatcher import Dispatcher\n"
        "compiled = [o for o in gc.get_objects() if isinstance(o, Dispatcher) and o.signatures]\n"
        "assert not compiled, compiled\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
