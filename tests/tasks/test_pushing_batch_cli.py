"""The batch runner through main(): every file listed, the verdict line, careless input."""

import pytest

from tasks.pushing.batch_cli import main

TINY = ["--n", "1", "--seed", "5", "--backend", "serial", "--duration", "4", "--N", "40",
        "--half-size", "0.2", "--no-progress"]  # fmt: skip


def test_a_one_push_batch_lists_every_file_it_wrote_and_ends_in_a_verdict(tmp_path, capsys):
    out = tmp_path / "ds"
    assert main([*TINY, "--out", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    listed = ["batch.json", "index.jsonl", "plan", "report", "summary.json"]
    assert sorted(p.name for p in out.iterdir()) == listed
    assert lines[-2] == f"wrote {out}/{{batch.json, index.jsonl, plan/, report/, summary.json}}"
    assert lines[-1].startswith("result: achieved (every push of 1 finished, ")


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--out", "/proc/nope/b"], "cannot write to /proc/nope/b"),
        (["--n", "x"], "invalid int value"),
        (["--backend", "nowhere"], "invalid choice"),
    ],
)
def test_careless_input_is_one_error_line_and_exit_2(args, words, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and words in err[0], err


def test_debug_shows_the_traceback_and_the_help_gives_units(capsys):
    from toolkit.errors import ToolkitError

    with pytest.raises(ToolkitError):
        main(["--n", "0", "--debug"])
    with pytest.raises(SystemExit):
        main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--debug" in text and "--out DIR" in text and "[s]" in text and "[m]" in text


@pytest.mark.slow
def test_the_default_command_runs_end_to_end(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = main([])
    last = capsys.readouterr().out.splitlines()[-1]
    assert (code == 0) == last.startswith("result: achieved") and code in (0, 1)
    names = sorted(p.name for p in (tmp_path / "out/batch/pushing").iterdir())
    assert names == ["batch.json", "index.jsonl", "plan", "report", "summary.json"]
