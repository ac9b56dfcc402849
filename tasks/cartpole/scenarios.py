"""Cart-pole scenarios: the benchmark settings of docs/model_and_physics.md#benchmark-systems."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Scenario:
    """One cart-pole problem: from rest hanging at x = 0 to upright at x = 0, at rest.

    Attributes:
        name: problem name.
        model: MJCF file under ``models/cartpole/`` (masses, lengths, walls, force limit).
        N: number of intervals.
        dt: step of a fixed-duration problem [s] (duration N·dt).
        x_max: bound on the cart position [m] (a planning choice: the rail in the MJCF is
            unlimited).
        min_time: free duration within ``t_bounds``, objective T + effort_weight ∫u² dt.
        t_bounds: duration bounds [s] (min_time only).
        t_guess: duration guess [s] (min_time only).
        effort_weight: weight of the effort ∫u² dt.
        walls: the pole tip meets the model's soft walls (complementarity pairs).
    """

    name: str
    model: str = "scene.xml"
    N: int = 100
    dt: float = 0.033
    x_max: float = 2.0
    min_time: bool = False
    t_bounds: tuple[float, float] = (0.3, 10.0)
    t_guess: float = 3.3
    effort_weight: float = 1.0
    walls: bool = False


#: The built-in scenarios (benchmark names ``cartpole_<key>``). The cart travel between the
#: walls is bounded by the walls (lcs) or by 2d (light: with |x| <= d the swing-up between
#: walls 0.15 m away is infeasible).
SCENARIOS = {
    "swing_up": Scenario("cartpole_swing_up"),
    "min_time": Scenario("cartpole_min_time", min_time=True, effort_weight=1e-3),
    "soft_walls_lcs": Scenario(
        "cartpole_soft_walls_lcs", model="walls_lcs.xml", x_max=0.35, walls=True
    ),
    "soft_walls_light": Scenario(
        "cartpole_soft_walls_light", model="walls_light.xml", x_max=0.3, walls=True
    ),
}
