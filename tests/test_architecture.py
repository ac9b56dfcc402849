"""The layout of ARCHITECTURE.md holds: a generic toolkit, tasks of one shape, small modules."""

import ast
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import pytest

import tasks
from toolkit.errors import ProblemError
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
    for n, _ in _imported(path):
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
def test_every_task_package_follows_the_contract_names_and_signatures(name):
    check_task(tasks.get(name))


def _module(**attrs) -> ModuleType:
    """A fake task package: a Scenario, one scenario and the given contract functions."""

    @dataclass(frozen=True)
    class Scenario:
        name: str = "one"

    mod = ModuleType("fake_task")
    mod.Scenario, mod.SCENARIOS = Scenario, {"one": Scenario()}

    def load_model(scenario): ...
    def build(scenario, model): ...
    def plan(scenario, model, *, max_iter=10): ...
    def validate(plan, scenario, model): ...

    for fn in (load_model, build, plan, validate):
        setattr(mod, fn.__name__, fn)
    for key, value in attrs.items():
        setattr(mod, key, value)
    return mod


def test_check_task_accepts_the_contract_with_keyword_only_settings_that_have_defaults():
    check_task(_module())


@pytest.mark.parametrize(
    ("fn", "words"),
    [
        (lambda scenario, model, dt=0.1: None, "dt beyond build(scenario, model) must be keyword"),
        (lambda scenario, model, *, dt: None, "keyword-only dt needs a default"),
        (lambda scenario, model, **kw: None, "**kw is not allowed"),
        (lambda scenario, model, *args: None, "*args is not allowed"),
        (lambda model, scenario: None, "does not start with the contract's build(scenario, model)"),
        (lambda scenario: None, "does not start with the contract's build(scenario, model)"),
    ],
)
def test_check_task_refuses_a_build_signature_off_the_contract_naming_the_fault(fn, words):
    with pytest.raises(ProblemError, match=re.escape(words)):
        check_task(_module(build=fn))


def test_check_task_names_every_malformed_function_at_once():
    with pytest.raises(ProblemError) as err:
        check_task(_module(load_model=lambda scenario, **kw: None, validate=lambda plan: None))
    assert "load_model" in str(err.value) and "validate" in str(err.value)


@pytest.mark.parametrize("path", sorted((ROOT / "scripts").glob("*.py")), ids=lambda p: p.name)
def test_scripts_rely_on_the_installed_package_not_on_sys_path(path):
    assert "sys.path.insert" not in path.read_text()


# ---------------------------------------------------------------- import graph
def _package_dirs() -> list[Path]:
    """The toolkit and each task package."""
    subs = sorted(p for p in (ROOT / "tasks").iterdir() if (p / "__init__.py").is_file())
    return [ROOT / "toolkit", *subs]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imported(path: Path) -> list[tuple[str, list[str]]]:
    """(module, names) of every import of a file: module level, deferred and TYPE_CHECKING.

    Relative imports are resolved against the file's package; ``import a.b`` gives
    ``("a.b", [])``.
    """
    me = _module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            out.append((module, [a.name for a in node.names]))
    return out


def _import_graph(package: Path) -> dict[str, set[str]]:
    """Module -> the modules of the same package it imports (``from m import sub``: m.sub)."""
    files = {_module_name(f): f for f in sorted(package.rglob("*.py"))}
    graph = {}
    for name, path in files.items():
        edges = set()
        for module, names in _imported(path):
            subs = [f"{module}.{n}" for n in names if f"{module}.{n}" in files]
            if subs:
                edges.update(subs)
            if module in files and (not names or len(subs) < len(names)):
                edges.add(module)
        graph[name] = edges - {name}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of a graph (a DFS finding a back edge), or None."""
    state: dict[str, int] = {}  # 1: on the DFS path, 2: done
    path: list[str] = []

    def visit(u: str) -> list[str] | None:
        state[u] = 1
        path.append(u)
        for v in sorted(graph.get(u, ())):
            if state.get(v) == 1:
                return path[path.index(v) :] + [v]
            if v not in state and (found := visit(v)):
                return found
        path.pop()
        state[u] = 2
        return None

    for u in sorted(graph):
        if u not in state and (found := visit(u)):
            return found
    return None


#: Import edges a cycle may still use, each with why it is there and who removes it.
ALLOWED_EDGES: set[tuple[str, str]] = set()


def test_the_import_cycle_finder_finds_a_cycle_and_accepts_a_tree():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_the_import_graph_resolves_relative_and_submodule_imports(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from pkg.a import f\n")
    (pkg / "a.py").write_text("def f():\n    from . import b\n    from .sub import c\n")
    (pkg / "b.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import pkg.a\n"
    )
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "c.py").write_text("from ..a import f\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    graph = _import_graph(pkg)
    assert graph == {
        "pkg": {"pkg.a"},
        "pkg.a": {"pkg.b", "pkg.sub.c"},
        "pkg.b": {"pkg.a"},
        "pkg.sub": set(),
        "pkg.sub.c": {"pkg.a"},
    }


@pytest.mark.parametrize("package", _package_dirs(), ids=lambda p: p.name)
def test_no_package_has_an_import_cycle_among_its_modules_deferred_imports_included(package):
    graph = _import_graph(package)
    allowed = {(a, b) for a, b in ALLOWED_EDGES if a in graph}
    for a, b in allowed:
        assert b in graph[a], f"allowed edge {a} -> {b} is gone: drop it from ALLOWED_EDGES"
        graph[a].discard(b)
    cycle = _cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def _all_names(package: str) -> set[str]:
    """The names in a task package's ``__all__`` (read from its __init__.py, not imported)."""
    init = ROOT / "tasks" / package / "__init__.py"
    for node in ast.parse(init.read_text()).body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets
        ):
            return set(ast.literal_eval(node.value))
    return set()


def _cross_task_faults(path: Path) -> list[str]:
    """Imports of a task module that reach into another task package past its public names."""
    own = path.relative_to(ROOT / "tasks").parts[0]
    task_names = {p.name for p in _package_dirs()[1:]}
    faults = []
    for module, names in _imported(path):
        parts = module.split(".")
        if parts[0] != "tasks":
            continue
        if len(parts) == 1:  # from tasks import get / scenario / TASKS
            faults += [f"from tasks import {n}" for n in names if n in task_names - {own}]
        elif parts[1] in (own, "models"):
            continue
        elif len(parts) > 2 or not names:
            faults.append(f"{module} (import names from tasks.{parts[1]} instead)")
        else:
            public = _all_names(parts[1])
            faults += [f"{module}.{n} (not in its __all__)" for n in names if n not in public]
    return faults


@pytest.mark.parametrize("path", _py_files("tasks"), ids=lambda p: str(p.relative_to(ROOT)))
def test_a_task_imports_another_task_only_through_its_package_public_names(path):
    faults = _cross_task_faults(path)
    assert not faults, f"{path.relative_to(ROOT)} imports {faults}"


def test_the_cross_task_check_refuses_submodules_and_private_names(tmp_path, monkeypatch):
    for name, init in (("a", ""), ("b", '__all__ = ["X"]\n')):
        (tmp_path / "tasks" / name).mkdir(parents=True)
        (tmp_path / "tasks" / name / "__init__.py").write_text(init)
    mod = tmp_path / "tasks" / "a" / "m.py"
    mod.write_text(
        "import tasks\nfrom tasks import get\nfrom tasks.models import path\n"
        "from tasks.a import y\n"
        "from tasks.b import X\nfrom tasks.b import Y\nfrom tasks.b.sub import X\n"
        "def f():\n    import tasks.b\n    from tasks import b\n"
    )
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    assert _cross_task_faults(mod) == [
        "tasks.b.Y (not in its __all__)",
        "tasks.b.sub (import names from tasks.b instead)",
        "tasks.b (import names from tasks.b instead)",
        "from tasks import b",
    ]


def test_task_packages_that_build_on_each_other_form_no_cycle():
    task_names = {p.name for p in _package_dirs()[1:]}
    graph = {name: set() for name in task_names}
    for path in _py_files("tasks"):
        own = path.relative_to(ROOT / "tasks").parts
        if len(own) < 2:
            continue
        for module, names in _imported(path):
            parts = module.split(".")
            used = {parts[1]} if parts[0] == "tasks" and len(parts) > 1 else set()
            if parts == ["tasks"]:
                used = set(names)
            graph[own[0]] |= (used & task_names) - {own[0]}
    assert "pushing" in graph["arm_pushing"]  # the graph sees the arm built on the pusher
    cycle = _cycle(graph)
    assert cycle is None, "task packages import each other: " + " -> ".join(cycle)


@pytest.mark.parametrize("path", _py_files("toolkit/sim"), ids=lambda p: str(p.relative_to(ROOT)))
def test_the_simulator_only_rolls_out_it_neither_plans_nor_builds_controllers(path):
    for n, _ in _imported(path):
        assert not n.startswith(("toolkit.solve", "toolkit.control")), f"{path.name}: {n}"
