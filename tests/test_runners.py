"""Every runner keeps one convention: --help, --debug, --out, one error line and exit 2."""

import importlib
import io
import time
from pathlib import Path

import pytest
import tomllib

from toolkit.cli import Elapsed, files_line, metres, result_line, seconds
from toolkit.errors import ToolkitError

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
"""Console command -> "module:function" of every runner (pyproject's [project.scripts])."""


NOT_YET: dict[str, str] = {}
"""Runners that do not follow the convention yet (a strict xfail: fixing one fails the test
until its entry here is removed)."""


def _runners() -> list:
    return [pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=NOT_YET[c]))
            if c in NOT_YET else c for c in sorted(COMMANDS)]  # fmt: skip


def _main(command: str):
    module, func = COMMANDS[command].split(":")
    return getattr(importlib.import_module(module), func)


@pytest.fixture(scope="module")
def saved_plan(tmp_path_factory) -> Path:
    """A small pushing plan on disk (playback's input)."""
    out = tmp_path_factory.mktemp("plan")
    args = ["--scenario", "straight", "--goal", "0.1", "0", "0", "--N", "10", "--no-sim",
            "--no-html", "--out", str(out)]  # fmt: skip
    assert _main("contact-plan-pushing")(args) == 0
    return out / "plan.npz"


def _prefix(command: str, plan: Path) -> list[str]:
    return [str(plan)] if command == "contact-playback" else []


def _one_error_line(capsys) -> str:
    err = [e for e in capsys.readouterr().err.splitlines()
           if e.strip() and not e.startswith("WARNING: Attaching")]  # fmt: skip
    assert len(err) == 1, err
    assert err[0].startswith("error: ") and "Traceback" not in err[0]
    return err[0]


def test_every_console_command_names_a_runner_main_and_its_script_calls_it():
    assert len(COMMANDS) >= 7
    for command, target in COMMANDS.items():
        module, func = target.split(":")
        assert callable(_main(command)), command
        scripts = [p for p in (ROOT / "scripts").glob("*.py")
                   if f"from {module} import {func}" in p.read_text()]  # fmt: skip
        assert scripts, f"{command}: no scripts/*.py runs {target}"


@pytest.mark.parametrize("command", _runners())
def test_every_runners_help_names_the_common_flags(command, capsys):
    with pytest.raises(SystemExit) as exc:
        _main(command)(["--help"])
    assert exc.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--debug" in text and "--out DIR" in text, command


@pytest.mark.parametrize("command", _runners())
def test_an_unwritable_out_folder_is_one_error_line_and_exit_2(command, saved_plan, capsys):
    assert _main(command)([*_prefix(command, saved_plan), "--out", "/proc/nope/x"]) == 2
    assert "cannot write to /proc/nope/x" in _one_error_line(capsys)


@pytest.mark.parametrize("command", _runners())
def test_an_unknown_flag_is_one_error_line_and_exit_2(command, saved_plan, capsys):
    assert _main(command)([*_prefix(command, saved_plan), "--no-such-flag"]) == 2
    assert "unrecognized arguments: --no-such-flag" in _one_error_line(capsys)


@pytest.mark.parametrize("command", _runners())
def test_debug_turns_the_error_line_into_the_traceback(command, saved_plan):
    with pytest.raises(ToolkitError):
        _main(command)([*_prefix(command, saved_plan), "--out", "/proc/nope/x", "--debug"])


def test_the_shared_lines_give_the_verdict_the_files_and_units():
    assert result_line(0, "solved") == "result: achieved (solved)"
    assert result_line(1, "off target") == "result: not achieved (off target)"
    assert files_line(Path("out/x"), ["a.npz", "b.json", "a.npz"]) == "wrote out/x/{a.npz, b.json}"
    assert files_line(Path("out/x"), ["a.npz"]) == "wrote out/x/a.npz"
    assert (seconds(0.084), seconds(1.25), seconds(25.31)) == ("84 ms", "1.25 s", "25.3 s")
    assert (metres(0.0032), metres(0.124), metres(1.5)) == ("3.2 mm", "12.40 cm", "1.500 m")


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_elapsed_line_counts_on_a_terminal_only_and_is_erased_at_the_end(capsys):
    tty = _Terminal()
    with Elapsed("MuJoCo runs", stream=tty, period=0.05) as line:
        time.sleep(0.2)
        line.write("a line above it")
    text = tty.getvalue()
    assert "MuJoCo runs: 00:00 elapsed" in text and text.endswith("\r")  # erased at the end
    assert "a line above it" in capsys.readouterr().out
    pipe = io.StringIO()
    with Elapsed("MuJoCo runs", stream=pipe) as line:
        line.write("printed as it is")
    assert pipe.getvalue() == "" and capsys.readouterr().out == "printed as it is\n"
