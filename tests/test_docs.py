"""Every reference the docs and docstrings make resolves.

* Sphinx roles in the docstrings of ``sgpgrid/`` and ``benchmarks/`` (``:mod:``, ``:func:``,
  ``:class:``, ``:data:``, ``:meth:``, ``:attr:``, ``:exc:``, with or without ``~``): the
  module imports and has the attribute, looked up as Sphinx does, from the enclosing class,
  then the module, then absolutely.
* File paths (``sgpgrid/...py``, ``docs/...md``, ``configs/...yaml`` ...) in those docstrings,
  in README.md and in docs/*.md exist; a backticked path such as ``store/blocks.py`` may be
  written from the package root; ``path.py: name`` names something the file defines.
* In README.md and docs/*.md: relative links reach a file; ``sgpgrid.X.Y`` names and
  ``from sgpgrid... import ...`` lines in code resolve; ``sgpgrid COMMAND --option`` lines name
  a command and options the CLI has; "model.md section N" and design.md's quoted section
  names exist (also when docstrings cite them).
"""

from __future__ import annotations

import ast
import importlib
import inspect
import re
import sys
from functools import cache
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # the benchmarks package is not installed
    sys.path.insert(0, str(ROOT))

SOURCES = sorted(
    p
    for package in ("sgpgrid", "benchmarks")
    for p in (ROOT / package).rglob("*.py")
    if "__pycache__" not in p.parts and "results" not in p.parts
)
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

ROLE = re.compile(r":(mod|func|class|data|meth|attr|exc|obj):`([^`]+)`")
PATH = re.compile(
    r"(?<![\w/.-])((?:sgpgrid|tests|benchmarks|docs|configs)/[\w/.-]*?[\w-]+"
    r"\.(?:py|md|yaml|yml|toml|png|csv|json))(?![\w/])"
)
CODE_PATH = re.compile(r"`+([\w.-]+(?:/[\w.-]+)+\.py)(?::\s*(\w+))?`+")
LINK = re.compile(r"\]\(([^)\s#]+)(?:#[^)]*)?\)")
SECTION = re.compile(
    r"model\.md,?\s+sections?\s+(\d+(?:\.\d+)*)((?:(?:,\s*|,?\s+and\s+|\s+to\s+)\d+(?:\.\d+)*)*)"
)
DESIGN_SECTION = re.compile(r"design\.md,?\s+\"([^\"]+)\"")
DOTTED = re.compile(r"(?<![\w.])sgpgrid(?:\.[A-Za-z_]\w*)+")
FROM_IMPORT = re.compile(r"^\s*from\s+(sgpgrid[\w.]*)\s+import\s+([\w, ]+)", re.M)
SPAN = re.compile(r"(`+)(.+?)\1", re.S)
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.M | re.S)
MISSING = object()


# -- resolving a dotted name ----------------------------------------------------------------------
def _import(name: str):
    """The module ``name``, or MISSING if it does not exist (an import error inside it is
    not hidden: it fails the test)."""
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as error:
        if error.name and (name == error.name or name.startswith(error.name + ".")):
            return MISSING
        raise


@cache
def _declared(cls: type) -> set[str]:
    """Attributes a class declares without a class attribute: annotations, slots, dataclass
    fields and ``self.NAME = ...`` in its methods (its bases' too)."""
    names: set[str] = set()
    for klass in inspect.getmro(cls):
        names |= set(vars(klass).get("__annotations__", {}))
        names |= set(getattr(klass, "__slots__", ()) or ())
        try:
            tree = ast.parse(inspect.getsource(klass).lstrip())
        except (OSError, TypeError, SyntaxError, IndentationError):
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
                if isinstance(node.value, ast.Name) and node.value.id == "self":
                    names.add(node.attr)
    return names


def _walk(obj, parts: list[str], prefix: str):
    """Follow ``parts`` from ``obj`` (whose dotted name is ``prefix``) by attribute, importing
    submodules on the way; MISSING if a part is not there, None for a declared attribute."""
    for part in parts:
        if obj is None:
            return MISSING
        name = f"{prefix}.{part}"
        try:
            obj = getattr(obj, part)
        except AttributeError:
            if isinstance(obj, ModuleType):
                obj = _import(name)
            elif isinstance(obj, type) and part in _declared(obj):
                obj = None
            else:
                return MISSING
            if obj is MISSING:
                return MISSING
        prefix = name
    return obj


def resolve(target: str, module: str | None = None, classes: tuple[str, ...] = ()):
    """What a reference names, or MISSING: from each enclosing class (innermost first), then
    from ``module``, then as an absolute dotted name."""
    parts = target.split(".")
    starts = []
    if module is not None:
        starts += [(module, list(classes[:i])) for i in range(len(classes), -1, -1)]
    for mod, scope in starts:
        base = _import(mod)
        if base is MISSING:
            continue
        owner = _walk(base, scope, mod)
        if owner not in (MISSING, None):
            found = _walk(owner, parts, ".".join([mod, *scope]))
            if found is not MISSING:
                return found
    top = _import(parts[0]) if parts[0].isidentifier() else MISSING
    return MISSING if top is MISSING else _walk(top, parts[1:], parts[0])


def role_target(text: str) -> str:
    """``~a.b``, ``title <a.b>``, ``!a.b`` or ``a.b()`` -> ``a.b``."""
    inner = re.search(r"<([^>]+)>\s*$", text)
    target = inner.group(1) if inner else text
    return target.strip().lstrip("~!").removesuffix("()")


def check_role(role: str, text: str, module: str | None, classes=()) -> str | None:
    """None if the reference resolves, else what is wrong."""
    target = role_target(text)
    found = resolve(target, module, tuple(classes))
    if found is MISSING:
        return f":{role}:`{text}` does not resolve"
    if role == "mod" and not isinstance(found, ModuleType):
        return f":mod:`{text}` is not a module"
    return None


# -- collecting ------------------------------------------------------------------------------------
def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def docstrings(path: Path):
    """(line, enclosing classes, text) of every string statement: module, class, function
    and attribute docstrings."""
    found = []

    def visit(body, classes):
        for node in body:
            if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
                if isinstance(node.value.value, str):
                    found.append((node.lineno, classes, node.value.value))
            elif isinstance(node, ast.ClassDef):
                visit(node.body, (*classes, node.name))
            elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                visit(node.body, classes)
            elif isinstance(node, ast.If | ast.Try | ast.With):
                visit(node.body, classes)

    visit(ast.parse(path.read_text()).body, ())
    return found


def path_problem(path: str, name: str | None = None, package_relative=False) -> str | None:
    """None if ``path`` exists (from the repository root, or the package root when
    ``package_relative``) and defines ``name``."""
    candidates = [ROOT / path] + ([ROOT / "sgpgrid" / path] if package_relative else [])
    file = next((c for c in candidates if c.is_file()), None)
    if file is None:
        return f"{path} does not exist"
    if name and not re.search(
        rf"^\s*(def|class)\s+{name}\b|^\s*{name}\s*[:=]", file.read_text(), re.M
    ):
        return f"{path} does not define {name}"
    return None


@cache
def model_sections() -> set[str]:
    text = (ROOT / "docs" / "model.md").read_text()
    return {m.group(1) for m in re.finditer(r"^#{2,4}\s+(\d+(?:\.\d+)*)\.?\s", text, re.M)}


@cache
def design_sections() -> set[str]:
    text = (ROOT / "docs" / "design.md").read_text()
    return {m.group(1).strip() for m in re.finditer(r"^#{1,4}\s+(.+)$", text, re.M)}


def section_problems(text: str) -> list[str]:
    problems = []
    for m in SECTION.finditer(text):
        numbers = [m.group(1), *re.findall(r"\d+(?:\.\d+)*", m.group(2))]
        problems += [f"model.md has no section {n}" for n in numbers if n not in model_sections()]
    for m in DESIGN_SECTION.finditer(text):
        title = " ".join(m.group(1).split())
        if title not in design_sections():
            problems.append(f'design.md has no section "{title}"')
    return problems


def placeholder(path: str) -> bool:
    """A path with a metavariable (``results/NAME.md``, ``STORE/state``) names no file."""
    return re.search(r"(?:^|[/.])[A-Z][A-Z_]{2,}(?:[/.]|$)", path) is not None


def text_problems(text: str) -> list[str]:
    """Paths and section citations in prose (docstrings and markdown alike)."""
    problems = [path_problem(p) for p in PATH.findall(text) if not placeholder(p)]
    for m in CODE_PATH.finditer(text):
        if not placeholder(m.group(1)):
            problems.append(path_problem(m.group(1), m.group(2), package_relative=True))
    return [p for p in problems if p] + section_problems(text)


# -- the command line ---------------------------------------------------------------------------
@cache
def cli_commands() -> dict[str, set[str]]:
    """Every ``sgpgrid`` command and its option strings."""
    import argparse

    from sgpgrid.app.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {
        name: {o for action in p._actions for o in action.option_strings}
        for name, p in sub.choices.items()
    }


def cli_problems(line: str) -> list[str]:
    """A ``sgpgrid COMMAND ...`` line: the command exists and takes each ``--option``
    (``sgpgrid evaluate|label STORE`` names two commands)."""
    words = line.split("#", 1)[0].split()
    if len(words) < 2 or words[0] != "sgpgrid" or words[1].startswith("-"):
        return []
    commands = cli_commands()
    problems = []
    for command in words[1].split("|"):
        if command not in commands:
            problems.append(f"`sgpgrid {command}`: no such command ({', '.join(commands)})")
            continue
        problems += [
            f"`sgpgrid {command}` has no option {w.split('=')[0]}"
            for w in words[2:]
            if w.startswith("--") and w.split("=")[0] not in commands[command]
        ]
    return problems


def code_problems(code: str) -> list[str]:
    """Names of sgpgrid in a piece of code (a span or a block) and its import lines."""
    problems = [f"{n} does not resolve" for n in DOTTED.findall(code) if resolve(n) is MISSING]
    for module, names in FROM_IMPORT.findall(code):
        for name in filter(None, (n.strip() for n in names.split(","))):
            if resolve(f"{module}.{name}") is MISSING:
                problems.append(f"from {module} import {name}: does not resolve")
    return problems


def markdown_problems(path: Path) -> list[str]:
    text = path.read_text()
    problems = text_problems(text)
    for target in LINK.findall(text):
        if not re.match(r"[a-z]+:", target) and not (path.parent / target).exists():
            problems.append(f"link {target} does not exist")
    for language, block in FENCE.findall(text):
        problems += code_problems(block)
        if language in ("sh", "bash", "console", ""):
            for line in block.splitlines():
                problems += cli_problems(line)
    prose = FENCE.sub("", text)
    for _, span in SPAN.findall(prose):
        problems += code_problems(span) + cli_problems(" ".join(span.split()))
    return problems


# -- the tests ----------------------------------------------------------------------------------
def _id(path: Path) -> str:
    return str(path.relative_to(ROOT))


@pytest.mark.parametrize("path", SOURCES, ids=_id)
def test_docstring_references_resolve(path):
    module = module_name(path)
    problems = []
    for line, classes, text in docstrings(path):
        for role, target in ROLE.findall(text):
            problem = check_role(role, target, module, classes)
            if problem:
                problems.append(f"{_id(path)}:{line}: {problem}")
        problems += [f"{_id(path)}:{line}: {p}" for p in text_problems(text)]
        for _, span in SPAN.findall(text):
            problems += [f"{_id(path)}:{line}: {p}" for p in cli_problems(" ".join(span.split()))]
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("path", DOCS, ids=_id)
def test_markdown_references_resolve(path):
    problems = markdown_problems(path)
    assert not problems, "\n".join(f"{_id(path)}: {p}" for p in problems)


# -- the checker itself can fail ----------------------------------------------------------------
def test_roles_resolve_as_sphinx_does():
    ws = "sgpgrid.workspace.workspace"
    assert check_role("class", "~sgpgrid.workspace.workspace.Workspace", None) is None
    assert check_role("mod", "sgpgrid.store.blocks", None) is None
    assert check_role("meth", "create", ws, ("Workspace",)) is None  # from the class
    assert check_role("attr", "grid", ws, ("Workspace",)) is None  # set in __init__
    assert check_role("func", "definition_hash", ws) is None  # from the module
    assert check_role("func", "title <sgpgrid.store.blocks.read_block>", None) is None
    assert check_role("func", "sgpgrid.store.blocks.no_such_function", None)
    assert check_role("mod", "sgpgrid.workspace.no_such_module", None)
    assert check_role("mod", "sgpgrid.workspace.workspace.Workspace", None)  # not a module
    assert check_role("meth", "no_such_method", ws, ("Workspace",))


def test_paths_sections_and_commands_can_fail():
    assert text_problems("see sgpgrid/store/blocks.py and docs/model.md section 4.3") == []
    assert text_problems("`store/blocks.py: read_block`") == []  # from the package root
    assert text_problems("sgpgrid/workspace/integrity.py") == [
        "sgpgrid/workspace/integrity.py does not exist"
    ]
    assert text_problems("benchmarks/results/NAME.md, `STORE/state.py`") == []  # metavariables
    assert text_problems("`store/blocks.py: no_such_name`") == [
        "store/blocks.py does not define no_such_name"
    ]
    assert text_problems("docs/model.md sections 4 and 99") == ["model.md has no section 99"]
    assert text_problems('docs/design.md, "No such section"') == [
        'design.md has no section "No such section"'
    ]
    assert cli_problems("sgpgrid verify STORE") == []
    assert cli_problems("sgpgrid no-such-command STORE")
    assert cli_problems("sgpgrid label|no-such-command STORE") == [
        "`sgpgrid no-such-command`: no such command (" + ", ".join(cli_commands()) + ")"
    ]
    assert cli_problems("sgpgrid verify --no-such-option STORE") == [
        "`sgpgrid verify` has no option --no-such-option"
    ]
    assert code_problems("ws = sgpgrid.open_workspace(store)") == []
    assert code_problems("sgpgrid.no_such_name(ws)") == ["sgpgrid.no_such_name does not resolve"]
    assert code_problems("from sgpgrid import paper, no_such_name") == [
        "from sgpgrid import no_such_name: does not resolve"
    ]


# -- the layers table and the test layout of docs/design.md -----------------------------------
LAYERS = ("app", "analysis", "planning", "stages", "workspace", "store", "model", "base")


def layers_table() -> dict[str, str]:
    """The module column of design.md's layers table, by layer."""
    text = (ROOT / "docs" / "design.md").read_text()
    block = text.split("## Layers", 1)[1].split("\n\n    ", 1)[1].split("\n\n", 1)[0]
    lines = ["    " + block.splitlines()[0], *block.splitlines()[1:]]
    first = re.split(r"\s{3,}", lines[0].strip())
    column = lines[0].index(first[-1])  # where the description column starts
    table, layer = {}, None
    for line in lines:
        left = line[:column]
        words = left.split()
        if words and words[0] in LAYERS:
            layer = words[0]
            left = left.replace(layer, "", 1)
        table[layer] = table.get(layer, "") + " " + left
    return table


def package_modules() -> dict[str, list[str]]:
    """Every module of sgpgrid by layer, as the table names it (``label/passes`` as
    ``passes``; kernels, ``__init__`` and ``__main__`` left out)."""
    package = ROOT / "sgpgrid"
    found = {
        "base": [p.stem for p in package.glob("*.py") if p.stem not in ("__init__", "__main__")]
    }
    for layer in LAYERS[:-1]:
        found[layer] = sorted(
            p.stem
            for p in (package / layer).rglob("*.py")
            if p.stem != "__init__" and "_kernels" not in p.parts and "__pycache__" not in p.parts
        )
    return found


def test_design_layers_table_names_every_module():
    table = layers_table()
    assert set(table) == set(LAYERS), f"layers in the table: {sorted(table)}"
    missing = [
        f"{layer}: {module}"
        for layer, modules in package_modules().items()
        for module in modules
        if not re.search(rf"(?<![\w/]){re.escape(module)}\b", table[layer])
    ]
    assert not missing, "docs/design.md's layers table lacks " + ", ".join(missing)


def test_design_names_every_test_directory():
    text = (ROOT / "docs" / "design.md").read_text().split("## Tests", 1)[1]
    directories = sorted(
        p.name for p in (ROOT / "tests").iterdir() if p.is_dir() and any(p.glob("test_*.py"))
    )
    assert [d for d in directories if f"tests/{d}/" not in text] == []
    assert len(directories) >= 7  # model, store, workspace, stages, analysis, planning, app
