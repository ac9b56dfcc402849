"""The layout of ARCHITECTURE.md holds: a generic toolkit, tasks of one shape, small modules."""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

import tasks
from toolkit.task import check_task

ROOT = Path(__file__).resolve().parents[1]
TASK_WORDS = re.compile(r"slider|pusher|belt|pulley|cart_?pole", re.IGNORECASE)


def _py_files(*dirs: str) -> list[Path]:
    return sorted(p for d in dirs for p in (ROOT / d).rglob("*.py"))


def _docstring_nodes(tree: ast.AST) -> set[int]:
    """ids of the Constant nodes that are docstrings (module, class, function)."""
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                ids.add(id(body[0].value))
    return ids


def _code_words(path: Path) -> list[str]:
    """Identifiers and string literals of a module, docstrings and comments left out."""
    tree = ast.parse(path.read_text())
    docs = _docstring_nodes(tree)
    words = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            words.append(node.id)
        elif isinstance(node, ast.Attribute):
            words.append(node.attr)
        elif isinstance(node, ast.FunctionDef | ast.ClassDef | ast.AsyncFunctionDef):
            words.append(node.name)
        elif isinstance(node, ast.arg):
            words.append(node.arg)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            if id(node) not in docs:
                words.append(node.value)
        elif isinstance(node, ast.alias):
            words.append(node.name)
    return words


@pytest.mark.parametrize("path", _py_files("toolkit"), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_toolkit_module_names_a_task_in_its_code(path):
    hits = sorted({w for w in _code_words(path) if TASK_WORDS.search(w)})
    assert not hits, f"{path.relative_to(ROOT)} names task things in code: {hits}"


@pytest.mark.parametrize("path", _py_files("toolkit"), ids=lambda p: str(p.relative_to(ROOT)))
def test_the_toolkit_never_imports_tasks_or_scripts(path):
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module]
        for n in names:
            assert n.split(".")[0] not in ("tasks", "scripts"), f"{path.name} imports {n}"


@pytest.mark.parametrize(
    "path", _py_files("toolkit", "tasks"), ids=lambda p: str(p.relative_to(ROOT))
)
def test_modules_stay_under_450_lines_and_functions_under_80(path):
    src = path.read_text()
    assert src.count("\n") <= 450, f"{path.relative_to(ROOT)}: {src.count(chr(10))} lines"
    for node in ast.walk(ast.parse(src)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            n = node.end_lineno - node.lineno + 1
            assert n <= 80, f"{path.relative_to(ROOT)}:{node.lineno} {node.name}: {n} lines"


def test_importing_the_toolkit_loads_neither_meshcat_nor_matplotlib():
    code = (
        "import sys, toolkit, toolkit.solve, toolkit.robot, toolkit.geometry, toolkit.sim, "
        "toolkit.control, toolkit.estimation, toolkit.task\n"
        "print('meshcat' in sys.modules, 'matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_the_top_level_api_is_small_and_every_name_resolves():
    import toolkit

    assert 10 <= len(toolkit.__all__) <= 20
    for name in toolkit.__all__:
        assert getattr(toolkit, name) is not None


@pytest.mark.parametrize("name", tasks.TASKS)
def test_every_task_package_follows_the_contract(name):
    check_task(tasks.get(name))


@pytest.mark.parametrize("path", sorted((ROOT / "scripts").glob("*.py")), ids=lambda p: p.name)
def test_scripts_rely_on_the_installed_package_not_on_sys_path(path):
    assert "sys.path.insert" not in path.read_text()
