"""Problem and Phase print as one informative line (and never recurse into each other)."""

from toolkit.problem import Problem


def double_integrator(free: bool = False) -> Problem:
    prob = Problem("double_integrator")
    x = prob.state("x", 1, initial=0.0)
    v = prob.state("v", 2, initial=0.0)
    u = prob.control("u", 2, lb=-1, ub=1)
    if free:
        ph = prob.phase("move", N=20, duration=(0.5, 4.0))
    else:
        ph = prob.phase("move", N=50, duration=2.0)
    ph.ode(x, v[0])
    ph.ode(v, u)
    ph.running_cost(u[0] ** 2)
    prob.final_state(x, 1.0)
    return prob


def test_a_problem_repr_lists_its_blocks_with_sizes_and_its_phases():
    text = repr(double_integrator())
    assert text.startswith("Problem('double_integrator'; states: x[1], v[2]; controls: u[2]")
    assert "Phase('move', N=50, 2 s, implicit_euler, 2 dynamics block(s)" in text
    assert "1 terminal constraint(s)" in text and "\n" not in text


def test_a_free_phase_repr_gives_its_duration_bounds():
    prob = double_integrator(free=True)
    assert repr(prob.phases[0]).startswith("Phase('move', N=20, free duration in [0.5, 4] s")
