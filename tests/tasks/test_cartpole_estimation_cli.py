"""The estimation runner through main(): its files listed, the verdict line, bad input."""

import pytest

from tasks.cartpole.estimation_cli import main

TINY = ["--runs", "1", "--mujoco-runs", "1", "--sigmas", "1e-3", "--samples", "41",
        "--experiments", "1", "--backend", "serial"]  # fmt: skip


def test_a_tiny_campaign_writes_and_lists_results_and_box_plots_and_ends_in_a_verdict(
    tmp_path, capsys
):
    assert main([*TINY, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["estimation_boxplots.png",
                                                         "results.json"]  # fmt: skip
    assert out[-2].startswith(f"wrote {tmp_path}/{{results.json, estimation_boxplots.png}} in ")
    assert out[-1] == "result: achieved (2 runs, 2 solved, every run finished)"


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--out", "/proc/nope/e"], "cannot write to /proc/nope/e"),
        (["--runs", "x"], "invalid int value"),
        (["--dt", "0"], "--dt must be > 0"),
    ],
)
def test_careless_input_is_one_error_line_and_exit_2(args, words, capsys):
    assert main([*args, "--no-mujoco"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and words in err[0], err


def test_debug_shows_the_traceback_and_the_help_names_the_common_flags(capsys):
    from toolkit.errors import ToolkitError

    with pytest.raises(ToolkitError):
        main(["--dt", "0", "--debug"])
    with pytest.raises(SystemExit):
        main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--debug" in text and "--out DIR" in text and "[s]" in text and "[rad]" in text


@pytest.mark.slow
def test_the_default_command_runs_end_to_end(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main([]) == 0
    files = sorted(p.name for p in (tmp_path / "out/estimation").iterdir())
    assert files == ["estimation_boxplots.png", "results.json"]
    assert capsys.readouterr().out.splitlines()[-1].startswith("result: achieved (")
