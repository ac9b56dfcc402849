"""Belt-drive layouts from numbers: the default belt, refusals, the scene, the geometric guess."""

import math
from types import SimpleNamespace

import casadi as ca
import mujoco
import numpy as np
import pytest

import tasks.belt_drive as belt_drive
import tasks.belt_drive.cli as cli
from tasks.belt_drive.checks import carry_margin
from tasks.belt_drive.constraints import chords, hands
from tasks.belt_drive.geometry import belt_pulley_gap
from tasks.belt_drive.keypoints import (
    KEYPOINT_STEP,
    grasp_offset,
    keypoint_belt,
    release_spread,
    release_strand,
)
from tasks.belt_drive.path_guess import Frame, seat_extension, seated_keypoints
from tasks.belt_drive.scenarios import (
    belt_carry_margin,
    belt_span,
    default_belt_length,
    layout,
    mid_travel_belt_length,
)
from tasks.belt_drive.scene import compile_scene
from tasks.belt_drive.tuning import CARRY_ROOM, CHORD_POINTS, HAND_MARGIN, HANG_SPACINGS, PULL_BACK
from toolkit.errors import InfeasibleError, ProblemError

OFF_AXIS = (0.17, 0.06, 0.05, 0.025)
UNEVEN = (0.20, 0.0, 0.04, 0.03)


def test_default_belt_is_taut_round_both_pulleys_with_the_tensioner_at_mid_travel():
    scen = layout(*OFF_AXIS)
    d = math.hypot(scen.x2, scen.y2) + 0.5 * scen.tensioner_travel
    ra, rb = scen.r1 + scen.vertex_radius, scen.r2 + scen.vertex_radius
    # the open belt: two tangent lines and the two arcs, summed by hand
    beta = math.asin((ra - rb) / d)
    arcs = ra * (math.pi + 2 * beta) + rb * (math.pi - 2 * beta)
    assert scen.belt_length == pytest.approx(2 * d * math.cos(beta) + arcs, rel=1e-9)
    assert default_belt_length(*OFF_AXIS) == pytest.approx(scen.belt_length)
    assert scen.n_vertices % 10 == 0 and scen.spacing >= 0.011 - 1e-12
    assert scen.belt_mass / scen.belt_length == pytest.approx(0.1 / 0.88)


def test_generated_scene_puts_pulley_two_where_asked_with_the_slide_along_the_line_of_centres():
    scen = layout(*OFF_AXIS)
    model = compile_scene(scen)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.xpos[model.body("pulley2").id][:2], [scen.x2, scen.y2])
    axis = model.jnt_axis[model.joint("tensioner_slide").id]
    np.testing.assert_allclose(axis[:2], np.array(OFF_AXIS[:2]) / np.hypot(*OFF_AXIS[:2]))
    assert model.geom("pulley1_core").size[0] == pytest.approx(scen.r1)
    assert model.geom("pulley2_core").size[0] == pytest.approx(scen.r2)
    v = data.flexvert_xpos
    assert np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1).sum() == pytest.approx(
        scen.belt_length, rel=1e-3
    )


def test_a_belt_too_long_or_too_short_is_refused_with_the_length_it_would_need():
    lo, hi = belt_span(layout(*UNEVEN))
    mid = default_belt_length(*UNEVEN)
    with pytest.raises(ProblemError, match=rf"too long.*{lo:.3f}-{hi:.3f} m.*{mid:.3f} m"):
        layout(*UNEVEN, belt_length=hi + 0.05)
    with pytest.raises(ProblemError, match=rf"too short.*{lo:.3f}-{hi:.3f} m"):
        layout(*UNEVEN, belt_length=lo - 0.05)
    with pytest.raises(ProblemError, match="overlap"):
        layout(0.06, 0.0, 0.04, 0.03)


def test_runner_refuses_a_too_long_belt_before_any_solve_with_one_error_line(tmp_path, capsys):
    argv = ["--x2", "0.2", "--r1", "0.04", "--r2", "0.03", "--belt-length", "2.0"]
    assert cli.main(argv + ["--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    mid = default_belt_length(0.2, 0.0, 0.04, 0.03)
    assert err.startswith("error: ") and err.count("\n") == 1 and f"{mid:.3f} m" in err
    assert not (tmp_path / "x").exists()
    assert cli.main(["--layout", "near", "--x2", "0.2"]) == 2
    assert "not both" in capsys.readouterr().err


def test_variant_layout_writes_to_its_own_folder_not_over_the_default():
    args = cli.parse(["--x2", "0.2", "--r1", "0.04", "--r2", "0.03"])
    scen = cli.scenario_from(args)
    assert scen.name == "x200_y0_r40_30_L812mm" and scen.name != "nominal"
    assert cli.scenario_from(cli.parse([])).name == "nominal"


@pytest.mark.parametrize("numbers", [OFF_AXIS, UNEVEN])
def test_geometric_guess_keeps_the_belt_unstretched_out_of_the_pulleys_and_ends_at_the_release(
    numbers,
):
    scen = layout(*numbers)
    model = belt_drive.load_model(scen)
    belt = keypoint_belt(model)
    task = belt_drive.build(scen, model)
    ph = task.guess["phases"]
    keys, hands = [], []
    for name in ("over", "wrap"):
        g = ph[name]
        P = np.zeros((len(g["p"]), belt.n, 3))
        P[:, belt.free] = g["p"].reshape(len(g["p"]), -1, 3)
        P[:, 0], P[:, belt.hand_b] = g["hand_a"], g["hand_b"]
        keys.append(P)
        hands.append(np.stack([g["hand_a"], g["hand_b"]], 1))
    P, H = np.concatenate(keys), np.concatenate(hands)
    # starts on the belt at rest: the hands on their grasped vertices
    np.testing.assert_allclose(H[0], model.rest_vertices[list(belt.grasp_vertices)], atol=1e-9)
    # no segment longer than its rest length (+2 cm where the chains dragged from both
    # hands meet: on UNEVEN the guess carries the loop 5 cm past pulley 2, near the belt's
    # reach; 15.7 mm there on the 0.2 s grid, 13.5 mm on 0.04 s, which the plan takes back)
    stretch = np.linalg.norm(np.roll(P, -1, axis=1) - P, axis=2) - belt.segment_length
    assert stretch.max() < 0.02
    # free keypoints never inside a pulley's rounded core
    gaps = [float(belt_pulley_gap(p, model, pul)) for p in P[:, belt.free].reshape(-1, 3)
            for pul in model.pulleys]  # fmt: skip
    assert min(gaps) > -1e-3
    # ends at the release: hands low on either side of pulley 2, beside its axis
    fr = Frame(model)
    rel = fr.local(H[-1]) - np.r_[fr.D, 0.0, 0.0]
    assert np.all(rel[:, 2] < 0.02) and rel[0, 1] > 0.02 and rel[1, 1] < -0.02
    assert np.all(np.abs(rel[:, 0]) < 0.01)
    # the strand's middle ends beyond pulley 2's axis; it got there over the flange
    mid = fr.local(P[:, -1])
    assert mid[-1, 0] > fr.D + model.pulleys[1].radius
    assert grasp_offset(model) == belt.grasp_vertices[0]


def test_seated_guess_lies_on_the_open_belt_with_pulley_two_where_the_belt_is_taut():
    scen = layout(*OFF_AXIS)
    model = belt_drive.load_model(scen)
    belt = keypoint_belt(model)
    ext = seat_extension(model)
    assert 0 < ext < scen.tensioner_travel
    fr = Frame(model)
    assert model.taut_length(fr.D + ext) == pytest.approx(model.keypoints.belt_length, rel=1e-9)
    seated = fr.local(seated_keypoints(model, belt, ext))
    rv = model.vertex_radius
    ra, rb = model.pulleys[0].radius + rv, model.pulleys[1].radius + rv
    c2 = np.array([fr.D + ext, 0.0])
    np.testing.assert_allclose(seated[-1, :2], c2 + [rb, 0.0], atol=1e-9)
    for q in seated[:, :2]:
        d1, d2 = np.linalg.norm(q), np.linalg.norm(q - c2)
        # on an arc, or on a tangent line (between the pulleys, |w| between the radii)
        on_arc = min(abs(d1 - ra), abs(d2 - rb)) < 1e-3
        on_line = 0 <= q[0] <= c2[0] and min(rb, ra) - 1e-3 <= abs(q[1]) <= max(ra, rb) + 1e-3
        assert on_arc or on_line, q
    task = belt_drive.build_stage(scen, model, belt_drive.RoutingStage(seat=True))
    assert [ph.name for ph in task.problem.phases] == ["over", "wrap", "seat"]
    assert task.guess["phases"]["seat"]["slide"][-1, 0] == pytest.approx(ext)


def test_belt_lies_round_pulley_one_with_vertex_zero_towards_pulley_two_in_any_direction():
    for numbers in (OFF_AXIS, UNEVEN):
        scen = layout(*numbers)
        model = compile_scene(scen)
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        v = data.flexvert_xpos
        eu = np.array(numbers[:2]) / np.hypot(*numbers[:2])
        # vertex 0 on the line of centres, just outside pulley 1's flange, the ring behind it
        np.testing.assert_allclose(v[0, :2] @ np.array([-eu[1], eu[0]]), 0.0, atol=1e-6)
        gap = v[0, :2] @ eu - (scen.r1 + scen.flange_extra + scen.vertex_radius)
        assert 0 < gap < 0.01
        assert np.all(v[1:, :2] @ eu < v[0, :2] @ eu)
        np.testing.assert_allclose(v[:, :2].mean(axis=0), scen.ring_center, atol=1e-6)


def test_grasped_strand_is_the_shortest_that_reaches_round_pulley_two():
    model = belt_drive.load_model(layout(*UNEVEN))
    belt = keypoint_belt(model)
    k = belt.grasp_vertices[0]
    p2, rv = model.pulleys[1], model.vertex_radius
    need = max(
        2 * math.hypot(release_spread(model), p2.radius + rv),
        release_strand(p2.radius, p2.flange_radius, model.hand_radius, rv),
    )
    strand = belt.segment_length[belt.hand_b :].sum()
    assert strand >= need > strand * (k - 1) / k
    assert belt.grasp_vertices == (k, model.n_vertices - k)
    # the long side in segments of about KEYPOINT_STEP vertices, closed round the belt
    long = np.diff(belt.vertices[: belt.hand_b + 1])
    assert long.max() - long.min() <= 1 and abs(long.mean() - KEYPOINT_STEP) < 1
    assert belt.segment_length.sum() == pytest.approx(model.keypoints.belt_length)


def test_chord_rows_keep_the_long_sides_segment_midpoints_out_of_both_pulleys():
    model = belt_drive.load_model(layout(*UNEVEN))
    belt = keypoint_belt(model)
    rows = {}

    class Phase:
        def constraint(self, expr, lb, ub):
            rows.update(expr=np.asarray(ca.DM(expr)).ravel(), lb=lb, ub=ub)

    def with_keys(P):
        var = SimpleNamespace(belt=belt, pos=lambda j: ca.DM(P[j]))
        chords(Phase(), model, var)
        return rows["expr"]

    # the belt at rest round pulley 1: the rows are the midpoints' gaps to both pulleys, > 0
    P = model.rest_vertices[belt.vertices]
    g = with_keys(P)
    assert g.shape == (2 * belt.hand_b,) and rows["lb"] == 0 and np.isinf(rows["ub"])
    mids = 0.5 * (P[: belt.hand_b] + P[1 : belt.hand_b + 1])
    want = [float(belt_pulley_gap(m, model, p)) for m in mids for p in model.pulleys]
    np.testing.assert_allclose(g, want, rtol=1e-12)
    assert g.min() > 0
    # keypoints 1 and 2 either side of pulley 1, both outside it: their chord is refused
    r = model.pulleys[0].radius + model.vertex_radius
    P = P.copy()
    P[1], P[2] = [-0.2 * r, 1.2 * r, 0.005], [-0.2 * r, -1.2 * r, 0.005]
    assert min(float(belt_pulley_gap(P[j], model, model.pulleys[0])) for j in (1, 2)) > 0
    assert with_keys(P)[2] < -0.5 * r  # segment 1 against pulley 1


@pytest.mark.slow
@pytest.mark.parametrize(
    "numbers",
    [OFF_AXIS, UNEVEN],
    ids=["off_axis", "r1_not_2r2"],
)
def test_a_layout_that_is_not_built_in_plans_from_geometry_and_routes_the_belt(numbers):
    scen = layout(*numbers)
    model = belt_drive.load_model(scen)
    plan = belt_drive.plan(scen, model)
    assert plan.status == "solved" and plan.meta["guess"] == "geometry"
    assert plan.stats["max_complementarity_residual"] <= 1e-6
    rep = belt_drive.validate(plan, scen, model)
    assert rep["on_both_pulleys"] and min(rep["wrap_angle_deg"]) >= 120.0
    assert abs(rep["transmission_ratio"] / (scen.r1 / scen.r2) - 1) <= 0.10
    assert rep["max_length_stretch"] <= 0.05 and rep["success"], rep


def test_a_belt_too_short_to_carry_over_a_large_pulley_two_is_refused_before_any_solve():
    big = (0.238, -0.029, 0.05, 0.049)  # benchmark layout 7 (seed 0): Ipopt infeasible
    model = belt_drive.load_model(layout(*big, belt_length=mid_travel_belt_length(*big)))
    belt = keypoint_belt(model)
    margin = carry_margin(model, belt)
    assert margin < 0
    need = model.keypoints.belt_length - margin
    with pytest.raises(InfeasibleError, match=rf"more belt .* about {need:.3f} m"):
        belt_drive.build(model.scenario, model)
    for numbers in (OFF_AXIS, UNEVEN):  # both route in MuJoCo (the slow test below)
        m = belt_drive.load_model(layout(*numbers))
        assert carry_margin(m, keypoint_belt(m)) > 0


def test_default_belt_of_a_large_pulley_two_is_long_enough_to_carry_and_the_tensioner_seats_it():
    big = (0.238, -0.029, 0.05, 0.049)
    scen = layout(*big)
    lo, hi = belt_span(scen)
    assert mid_travel_belt_length(*big) + 0.05 < scen.belt_length < hi
    model = belt_drive.load_model(scen)
    belt = keypoint_belt(model)
    # the planner's own check (on the identified belt) agrees with the sizing within 1 mm
    margin = carry_margin(model, belt)
    assert margin == pytest.approx(belt_carry_margin(*big, scen.belt_length), abs=1e-3)
    assert margin >= CARRY_ROOM - 1e-3
    assert 0.5 * scen.tensioner_travel < seat_extension(model) < scen.tensioner_travel
    for numbers in (OFF_AXIS, UNEVEN):  # a belt that can be carried stays the mid-travel one
        assert default_belt_length(*numbers) == mid_travel_belt_length(*numbers)


def test_no_layout_in_the_issues_range_is_refused_with_its_default_belt():
    rng = np.random.default_rng(7)
    lays = []
    while len(lays) < 300:  # pulley 2 at 0.15-0.30 m within +-30 deg, radii 0.02-0.05 m
        d, a = rng.uniform(0.15, 0.30), math.radians(rng.uniform(-30.0, 30.0))
        r1, r2 = rng.uniform(0.02, 0.05, size=2)
        try:
            lays.append(layout(d * math.cos(a), d * math.sin(a), r1, r2))
        except ProblemError as err:  # only pulleys overlapping at the short end
            assert "overlap" in str(err)
    margins = [belt_carry_margin(s.x2, s.y2, s.r1, s.r2, s.belt_length) for s in lays]
    assert min(margins) >= 2e-3
    for i in np.argsort(margins)[:4]:  # the tightest: the planner's own checks pass
        model = belt_drive.load_model(lays[i])
        stage = belt_drive.RoutingStage(max_iter=1)
        belt_drive.build_stage(lays[i], model, stage)  # check_reach and check_carry first
        assert carry_margin(model, keypoint_belt(model)) == pytest.approx(margins[i], abs=1e-3)


@pytest.mark.parametrize("r2", [0.025, 0.039, 0.049])
def test_release_strand_is_the_shortest_whose_chords_clear_pulley_two_from_the_hands(r2):
    model = belt_drive.load_model(layout(0.2, 0.0, 0.04, r2, belt_length=None))
    p2, rv = model.pulleys[1], model.vertex_radius
    rho = p2.flange_radius + model.hand_radius + HAND_MARGIN
    hand = np.r_[p2.center + [PULL_BACK, math.sqrt(rho**2 - PULL_BACK**2)], model.table_z]

    def worst_gap(strand):  # the middle on the line of centres, the chord half the strand
        reach = math.sqrt((0.5 * strand) ** 2 - (hand[1] - p2.center[1]) ** 2)
        mid = np.r_[hand[0] + reach, p2.center[1], model.table_z]
        return min(float(belt_pulley_gap((1 - f) * hand + f * mid, model, p2))
                   for f in CHORD_POINTS)  # fmt: skip

    need = release_strand(p2.radius, p2.flange_radius, model.hand_radius, rv)
    assert abs(worst_gap(need)) < 1e-4 and worst_gap(0.97 * need) < -5e-4
    belt = keypoint_belt(model)
    assert belt.segment_length[belt.hand_b :].sum() >= need


def test_a_hand_over_pulley_two_keeps_the_belt_hanging_from_it_above_the_flange():
    model = belt_drive.load_model(layout(*OFF_AXIS))
    rows = []

    class Phase:
        def constraint(self, expr, lb, ub):
            rows.append(np.asarray(ca.DM(expr)).ravel())

    def gaps(pulley, dz):  # hand a over the pulley's axis, dz above its flange; hand b away
        p = np.r_[pulley.center, model.table_z + pulley.flange_top + dz]
        rows.clear()
        var = SimpleNamespace(hand_a=ca.DM(p), hand_b=ca.DM([9.0, 9.0, 0.1]),
                              vel_a=ca.DM.zeros(3), vel_b=ca.DM.zeros(3))  # fmt: skip
        hands(Phase(), model, var)
        return float(rows[2 * model.pulleys.index(pulley)][0])  # hand a against that pulley

    p1, p2 = model.pulleys
    hang = HAND_MARGIN + model.vertex_radius + HANG_SPACINGS * model.spacing
    clear = model.hand_radius + HAND_MARGIN
    assert hang > clear + 0.01  # the belt hangs lower than the hand's own sphere reaches
    # 17 mm over pulley 2 (the off-axis plan that left the belt on its flange): refused
    assert gaps(p2, 0.017) < 0 and gaps(p2, hang + 0.002) > 0
    assert gaps(p2, hang - 0.002) < 0
    # pulley 1 keeps the hand's own clearance (the hands start at the belt round it)
    assert gaps(p1, clear + 0.002) > 0 > gaps(p1, clear - 0.002)
