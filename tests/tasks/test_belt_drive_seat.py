"""Phase "seat": the belt seated by the tensioner, its pulley contacts taking the load."""

import casadi as ca
import numpy as np
import pytest

import tasks.belt_drive as belt_drive
from tasks.belt_drive.geometry import belt_pulley_gap
from tasks.belt_drive.keypoints import keypoint_belt, keypoint_path
from tasks.belt_drive.path_guess import Frame, seat_radii, seated_keypoints
from tasks.belt_drive.scenarios import layout
from tasks.belt_drive.seat import SEAT_TOL, polygon_extension, seat_forces

UNEVEN = (0.20, 0.0, 0.04, 0.03)


def test_seated_guess_is_a_polygon_as_long_as_the_belt_whose_chords_touch_the_pulleys():
    scen = layout(*UNEVEN)
    model = belt_drive.load_model(scen)
    belt = keypoint_belt(model)
    radii = seat_radii(model, belt)
    ext = polygon_extension(model, belt, radii)
    assert 0 < ext < scen.tensioner_travel
    kp = seated_keypoints(model, belt, ext, radii)
    chord = np.linalg.norm(np.roll(kp, -1, axis=0) - kp, axis=1)
    assert chord.sum() == pytest.approx(belt.segment_length.sum(), rel=1e-6)
    fr = Frame(model)
    centers = [model.pulleys[0].center, model.pulleys[1].center + ext * fr.eu]
    mid = 0.5 * (kp + np.roll(kp, -1, axis=0))
    gaps = [[float(belt_pulley_gap(m, model, p, center=c)) for m in mid]
            for p, c in zip(model.pulleys, centers, strict=True)]  # fmt: skip
    # no chord through a pulley, and on each pulley at least one chord (nearly) touching it
    # (14-vertex segments: on pulley 1 the nearest chord stands 6.5 mm off, the keypoints lying
    # at their shares of the belt, not where the chords would touch)
    assert min(map(min, gaps)) > -2e-3
    assert all(min(g) < 8e-3 for g in gaps)


def _normal_fun(model, pulley):
    x, c = ca.SX.sym("x", 3), ca.SX.sym("c", 2)
    g = belt_pulley_gap(x, model, pulley, center=c)
    return ca.Function("n", [x, c], [ca.gradient(g, x)])


@pytest.mark.slow
def test_seated_plan_ends_with_both_pulleys_taking_the_tensioner_force():
    """Recompute the seated belt's balance from the plan's last node, keypoint by keypoint."""
    scen = layout(*UNEVEN)
    model = belt_drive.load_model(scen)
    plan = belt_drive.plan(scen, model, seat=True)
    assert plan.phases == ["over", "wrap", "seat"]
    assert plan.status == "solved" and plan.stats["routing"]["status"] == "solved"
    assert plan.stats["routing"]["max_complementarity_residual"] <= 1e-6
    assert plan.stats["seat"]["max_complementarity_residual"] <= SEAT_TOL
    belt = keypoint_belt(model)
    W, K = belt.force_unit, belt.n
    P = keypoint_path(belt, plan)[-1]
    F_el = plan.y("f_el_seat", "seat")[-1] * W
    fz = plan.y("f_z_seat", "seat")[-1] * W
    fn = plan.y("f_n_seat", "seat")[-1].reshape(K, 2) * W  # every keypoint, once released
    fc = plan.y("f_c_seat", "seat")[-1].reshape(K, 2) * W  # segment midpoints
    slide = float(plan.x("slide")[-1, 0])
    fr = Frame(model)
    centers = [model.pulleys[0].center, model.pulleys[1].center + slide * fr.eu]
    normals = [_normal_fun(model, p) for p in model.pulleys]

    def unit(fun, x, c):
        n = np.asarray(fun(x, c)).ravel()
        return n / np.linalg.norm(n)

    net = np.zeros((K, 3))
    on_pulley = np.zeros((2, 3))  # the belt's force on each pulley
    for s in range(K):
        d = P[(s + 1) % K] - P[s]
        u = d / np.linalg.norm(d)
        net[s] += F_el[s] * u
        net[(s + 1) % K] -= F_el[s] * u
        mid = 0.5 * (P[s] + P[(s + 1) % K])
        for q in range(2):
            f = fc[s, q] * unit(normals[q], mid, centers[q])
            net[s] += 0.5 * f
            net[(s + 1) % K] += 0.5 * f
            on_pulley[q] -= f
    for j in range(K):
        net[j, 2] += fz[j] - belt.mass[j] * model.gravity
        for q in range(2):
            f = fn[j, q] * unit(normals[q], P[j], centers[q])
            net[j] += f
            on_pulley[q] -= f
    assert np.abs(net).max() <= 1e-6 * W
    # pulley 2 stands on its slide: the belt pulls it back as hard as the tensioner pushes
    F = scen.tensioner_force
    assert on_pulley[1, :2] @ fr.eu == pytest.approx(-F, abs=1e-6)
    # the table pushes only up: pulley 1 takes the same force the other way
    np.testing.assert_allclose(on_pulley[0, :2], -on_pulley[1, :2], atol=1e-6)
    rep = seat_forces(plan, model)
    np.testing.assert_allclose(
        rep["planned_contact_force_n"], np.linalg.norm(on_pulley[:, :2], axis=1), rtol=1e-6
    )
    assert max(rep["contact_force_error"]) <= 0.20
    assert 0 < slide < scen.tensioner_travel
