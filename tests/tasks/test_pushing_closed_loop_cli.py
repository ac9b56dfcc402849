"""The closed-loop condition flags of plan_pushing: parsed, checked, named, recorded."""

import pytest

from tasks.pushing import Mismatch, closed_loop_defaults
from tasks.pushing.cli import DEFAULTS, closed_loop_options, main, parse
from tasks.pushing.request import request_record, variant_name
from tasks.pushing.scenarios import scenario


def test_condition_flags_reach_the_closed_loop_options_the_variant_and_the_record():
    args = parse(["--pose-noise", "0.002", "0.01745", "--latency", "0.1",
                  "--friction-scale", "0.8", "--mass-scale", "1.2", "--seed", "3"])  # fmt: skip
    opts, world = closed_loop_options(args)
    sensing = opts.sensing
    assert sensing.pose_noise == (0.002, 0.01745) and sensing.latency == 0.1
    assert (world.friction_scale, world.mass_scale, sensing.seed) == (0.8, 1.2, 3)
    assert opts.grid == closed_loop_defaults().grid  # the rest are the defaults
    name = variant_name(args, DEFAULTS)
    assert name == "corridor-noise_0.002_0.01745-latency_0.1-friction_0.8-mass_1.2-seed_3"
    rec = request_record(scenario("corridor"), args)
    assert rec["pose_noise"] == [0.002, 0.01745] and rec["latency"] == 0.1
    assert rec["friction_scale"] == 0.8 and rec["mass_scale"] == 1.2 and rec["seed"] == 3


def test_without_condition_flags_the_options_and_the_name_are_the_clean_ones():
    args = parse([])
    opts, world = closed_loop_options(args)
    assert opts == closed_loop_defaults() and world == Mismatch()
    assert variant_name(args, DEFAULTS) == "corridor"


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--pose-noise", "-0.001", "0"], "--pose-noise"),
        (["--pose-noise", "0.001", "nan"], "--pose-noise"),
        (["--latency", "-0.1"], "--latency"),
        (["--friction-scale", "0"], "--friction-scale"),
        (["--mass-scale", "inf"], "--mass-scale"),
        (["--seed", "-1"], "--seed"),
    ],
)
def test_bad_condition_flags_end_in_one_error_line_and_exit_2(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and words in err[0]
