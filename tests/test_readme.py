"""The README's code runs as written: its Python blocks are executed, its commands exist."""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
BLOCKS = re.findall(r"```(\w*)\n(.*?)```", README, re.S)
PYTHON = [code for lang, code in BLOCKS if lang == "python"]
BASH = [code for lang, code in BLOCKS if lang == "bash"]


def test_the_readme_has_a_tour_and_the_two_setup_commands():
    assert len(PYTHON) >= 3
    first = BASH[0].strip().splitlines()
    assert first[0].startswith("pip install") and "scripts/plan_pushing.py" in first[0]
    assert first[1] == "python -m pytest -q"


@pytest.mark.parametrize("index", range(len(PYTHON)))
def test_each_python_block_runs_in_a_fresh_interpreter_from_another_directory(index, tmp_path):
    script = tmp_path / f"readme_block_{index}.py"  # as a user runs it: saved to a file
    script.write_text(PYTHON[index], encoding="utf-8")
    run = subprocess.run(
        [sys.executable, script.name],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]


def test_the_ci_script_runs_the_readmes_test_command():
    ci = (ROOT / ".ci" / "run").read_text()
    assert BASH[0].strip().splitlines()[1] in ci


def _commands() -> list[list[str]]:
    out = []
    for block in BASH:
        for line in block.splitlines():
            line = line.split("#")[0].strip()
            for part in line.split("&&"):
                words = shlex.split(part)
                if len(words) >= 2 and words[0] == "python" and words[1].startswith("scripts/"):
                    out.append(words[1:])
    return out


@pytest.mark.parametrize("words", _commands(), ids=lambda w: " ".join(w))
def test_each_script_the_readme_runs_exists_and_takes_its_arguments(words):
    run = subprocess.run(
        [sys.executable, *words[:1], "--help"],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    for flag in (w for w in words[1:] if w.startswith("--")):
        assert flag in run.stdout, f"{words[0]} has no option {flag}"


def test_the_quick_start_of_help_toolkit_runs_and_solves():
    import textwrap

    import toolkit

    block = toolkit.__doc__.split("Quick start::")[1].split("\nContact is")[0]
    code = textwrap.dedent(block)
    run = subprocess.run([sys.executable, "-W", "error::FutureWarning", "-c", code],
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    assert "solved" in run.stdout
