"""scripts/benchmark_mjcf_corpus.py: bad arguments refused in one line; the page's tables."""

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "benchmark_mjcf_corpus.py"


def load():
    spec = importlib.util.spec_from_file_location("benchmark_mjcf_corpus", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_bad_corpus_benchmark_arguments_are_one_error_line_and_exit_2(capsys):
    assert load().main(["--states", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: --states must be >= 1 and --seed >= 0"]


def test_one_model_is_measured_and_a_refused_one_reported_by_name():
    mod = load()
    paths = dict(mod.corpus())
    row = mod.measure("suite/finger", paths["suite/finger"], states=2, seed=0)
    assert row["loaded"] and row["friction_dofs"] == 1
    assert max(row["errors"].values()) < 1e-10
    refused = mod.measure("suite/swimmer", paths["suite/swimmer"], states=1, seed=0)
    assert not refused["loaded"] and "ignore=('fluid',)" in refused["refused"]
    (_, loaded), (_, rejected) = mod.page_sections([row, refused], 2)
    assert "| suite/finger | 3 / 3 |" in loaded and "suite/swimmer" in rejected
