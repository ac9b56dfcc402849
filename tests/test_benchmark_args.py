"""Benchmark scripts refuse bad arguments with one error line and exit 2 before any work."""

import importlib.util
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def script(name: str):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize(
    ("name", "args", "words"),
    [
        ("benchmark_pushing", ["--repeats", "0"], "--repeats must be >= 1"),
        ("benchmark_pushing", ["--n-random", "-1"], "--n-random and --seed >= 0"),
        ("benchmark_pushing", ["--out", "/proc/x/b.json"], "cannot write to /proc/x"),
        ("benchmark_pushing", ["--seed", "a"], "argument --seed: invalid int value: 'a'"),
        ("benchmark_rbd", ["--n", "0"], "--n and --repeats must be >= 1"),
        ("benchmark_rbd", ["--repeats", "x"], "argument --repeats: invalid int value: 'x'"),
        ("benchmark_closed_loop", ["--compile"], "--compile needs --replan-solver interior"),
        ("benchmark_closed_loop", ["--replan-rate", "0"], "--replan-rate must be > 0"),
        ("benchmark_closed_loop", ["--every", "x"], "argument --every: invalid int value: 'x'"),
    ],
)
def test_bad_benchmark_arguments_are_one_line_and_exit_2(capsys, name, args, words):
    assert script(name).main(args) == 2
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and words in err[0]
    assert cap.out == ""
