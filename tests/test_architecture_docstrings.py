"""The toolkit's prose is generic too: no docstring or comment of toolkit/ names a task thing."""

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# The same rule as tests/test_architecture.py's TASK_WORDS (tests/ is not a package, so the
# regex is copied rather than imported): keep the two in step.
TASK_WORDS = re.compile(r"slider|pusher|belt|pulley|cart_?pole", re.IGNORECASE)


def prose(source: str) -> list[tuple[int, str]]:
    """(line, text) of every comment and every bare string statement (docstrings included)."""
    out = []
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            out.append((tok.start[0], tok.string))
    for node in ast.walk(ast.parse(source)):
        if (
            isinstance(node, ast.Expr)
            and isinstance(node.value, ast.Constant)
            and isinstance(node.value.value, str)
        ):
            out.append((node.lineno, node.value.value))
    return out


def task_words(source: str) -> list[str]:
    """``line: word`` of each task word in the prose of a module's source."""
    return [
        f"{line}: {m.group(0)}" for line, text in prose(source) for m in TASK_WORDS.finditer(text)
    ]


def _cases() -> list:
    paths = sorted((ROOT / "toolkit").rglob("*.py"))
    return [pytest.param(p, id=p.relative_to(ROOT).as_posix()) for p in paths]


def test_the_prose_scanner_finds_task_words_in_comments_docstrings_and_attribute_docs():
    source = (
        '"""Module on the Slider."""\n'
        "X = 1  # a pulley here\n"
        '"""Attribute doc of a CartPole."""\n'
        "def f():\n"
        '    """Push with the pusher."""\n'
        '    return "belt"  # code strings are test_architecture\'s business\n'
    )
    assert [h.split(": ")[1] for h in task_words(source)] == [
        "pulley",
        "Slider",
        "CartPole",
        "pusher",
    ]


@pytest.mark.parametrize("path", _cases())
def test_no_toolkit_docstring_or_comment_names_a_task_thing(path):
    hits = task_words(path.read_text(encoding="utf-8"))
    assert not hits, f"{path.relative_to(ROOT)} names task things in its prose: {hits}"
