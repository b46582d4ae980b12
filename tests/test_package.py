"""The package's own rules: every ``__init__`` only re-exports (imports, or the lazy table of
:mod:`sgpgrid._lazy`), no re-exported name shadows a submodule, and importing compiles
nothing. (The import layers are checked by ``lint-imports`` in make lint; the top level's
names, laziness and Examples by tests/test_public_api.py.)"""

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
LAZY_NAMES = {"__getattr__", "__dir__", "__all__"}


def _package(init: Path) -> str:
    return ".".join(init.parent.relative_to(ROOT.parent).parts)


def _lazy_table(node: ast.stmt) -> dict[str, str] | None:
    """The table of ``__getattr__, __dir__, __all__ = attach(__name__, {...})``, else None."""
    if not (isinstance(node, ast.Assign) and isinstance(node.value, ast.Call)):
        return None
    targets = node.targets[0]
    if not isinstance(targets, ast.Tuple) or {t.id for t in targets.elts} != LAZY_NAMES:
        return None
    call = node.value
    if not (isinstance(call.func, ast.Name) and call.func.id == "attach"):
        return None
    return ast.literal_eval(call.args[1])


def _only_reexports(init: Path) -> list[str]:
    """What in ``init`` is not a docstring, an import, ``__all__`` or the lazy table."""
    problems = []
    for i, node in enumerate(ast.parse(init.read_text()).body):
        if i == 0 and isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            continue  # the docstring
        if isinstance(node, ast.Import | ast.ImportFrom) or _lazy_table(node) is not None:
            continue
        if isinstance(node, ast.Assign) and [getattr(t, "id", None) for t in node.targets] == [
            "__all__"
        ]:
            if all(isinstance(v, ast.Constant) for v in node.value.elts):
                continue
        problems.append(f"line {node.lineno}: {ast.unparse(node)[:60]}")
    return problems


@pytest.mark.parametrize("init", PACKAGES, ids=lambda p: str(p.relative_to(ROOT.parent)))
def test_init_files_only_reexport(init):
    problems = _only_reexports(init)
    assert not problems, f"{init}: define these in a module, not the __init__: {problems}"


def test_the_rule_sees_logic_in_an_init(tmp_path):
    bad = tmp_path / "__init__.py"
    bad.write_text('"""Doc."""\nimport os\nX = os.getcwd()\n\ndef f():\n    pass\n')
    assert [p.split(":")[0] for p in _only_reexports(bad)] == ["line 3", "line 5"]


@pytest.mark.parametrize("init", PACKAGES, ids=lambda p: str(p.relative_to(ROOT.parent)))
def test_lazy_tables_name_modules_of_their_package_that_define_the_name(init):
    name = _package(init)
    tables = [t for t in map(_lazy_table, ast.parse(init.read_text()).body) if t is not None]
    for table in tables:
        package = importlib.import_module(name)
        assert sorted(table) == package.__all__ == sorted(dir(package))
        for public, module in table.items():
            assert module.startswith("sgpgrid."), (public, module)
            value = getattr(importlib.import_module(module), public, None)
            if module == f"{name}.{public}":
                value = importlib.import_module(module)  # the entry of a submodule
            assert value is not None, f"{name}: {module} defines no {public!r}"
            assert getattr(package, public) is value


def _package_names():
    return [_package(init) for init in PACKAGES]


@pytest.mark.parametrize("name", _package_names())
def test_no_public_name_shadows_a_submodule(name):
    package = importlib.import_module(name)
    submodules = {info.name for info in pkgutil.iter_modules(package.__path__)}
    for public in getattr(package, "__all__", []):
        if public in submodules:
            assert getattr(package, public) is importlib.import_module(f"{name}.{public}"), (
                f"{name}.{public} is re-exported but names a submodule"
            )
    for info in pkgutil.iter_modules(package.__path__):
        if info.name == "__main__":
            continue  # importing it runs the command line
        module = importlib.import_module(f"{name}.{info.name}")
        attribute = getattr(package, info.name, module)
        assert attribute is module, f"{name}.{info.name} is {attribute!r}, not the submodule"


def test_importing_every_module_and_name_compiles_nothing():
    """Every module of the package imported and every top-level name resolved: no Numba
    dispatcher has a compiled signature (kernels compile on their first call)."""
    code = (
        "import gc, importlib, pkgutil, sgpgrid\n"
        "from numba.core.dispatcher import Dispatcher\n"
        "names = [m.name for m in pkgutil.walk_packages(sgpgrid.__path__, 'sgpgrid.')]\n"
        "for name in names:\n"
        "    if not name.endswith('__main__'):\n"
        "        importlib.import_module(name)\n"
        "for name in sgpgrid.__all__:\n"
        "    getattr(sgpgrid, name)\n"
        "dispatchers = [o for o in gc.get_objects() if isinstance(o, Dispatcher)]\n"
        "compiled = [d for d in dispatchers if d.signatures]\n"
        "assert len(dispatchers) > 50, len(dispatchers)\n"
        "assert not compiled, compiled\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_model_layer_imports_no_numba_until_a_kinematic_call():
    code = (
        "import sys\n"
        "from sgpgrid import Mechanism, errors, paper\n"
        "import sgpgrid.model, sgpgrid.analysis\n"
        "mech = Mechanism.from_dict(Mechanism.paper().to_dict())\n"
        "assert 'numba' not in sys.modules, 'numba before a kinematic call'\n"
        "mech.ik(paper.P1)\n"
        "assert 'numba' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
