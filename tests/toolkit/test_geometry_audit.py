"""Clearance audit of plans: between-node penetrations, slerped rotations, dense Coal sweeps."""

import json

import numpy as np
import pytest

from toolkit.errors import DataError, GeometryError
from toolkit.geometry import (
    CollisionBody,
    Obstacle,
    PoseTrack,
    audit_tracks,
    audit_trajectory,
    box,
    query,
    rot_z,
    sample_times,
    sphere,
)

WALL = Obstacle.planar_box("wall", [0.0, 0.0], [0.04, 1.0])


def test_audit_finds_a_penetration_that_happens_between_grid_nodes():
    # a ball jumps across a thin wall: clear at every node, through the wall in between
    times = np.array([0.0, 1.0, 2.0])
    x = np.array([-0.3, 0.3, 0.9])
    wall = (WALL.shape, WALL.position, WALL.rotation)
    node_d = [query(sphere(0.05), [xi, 0, 0], np.eye(3), *wall).distance for xi in x]
    assert min(node_d) > 0.2
    body = CollisionBody.planar_point("ball", sphere(0.05), nq=2)
    report = audit_trajectory([body], [WALL], times, np.c_[x, np.zeros(3)])
    pair = report.pairs[0]
    assert pair.min_distance == pytest.approx(-(0.02 + 0.05), abs=1e-12)  # centre in the wall
    assert pair.time == pytest.approx(0.5)
    assert not report.ok
    assert report.n_samples == 21 and report.sample_dt == pytest.approx(0.1)
    assert report.sample_dt <= report.plan_dt / 10 + 1e-12


def test_audit_of_a_slerped_rotation_catches_the_corner_sweeping_into_an_obstacle():
    # a 0.4 x 0.1 bar turns from +60 to -60 degrees next to the wall; near 0 degrees it hits it
    times = np.array([0.0, 1.0])
    pos = np.array([[0.19, 0.0, 0.0], [0.19, 0.0, 0.0]])
    rots = np.array([rot_z(np.pi / 3), rot_z(-np.pi / 3)])
    track = PoseTrack("bar", box([0.4, 0.1, 1.0]), times=times, positions=pos, rotations=rots)
    report = audit_tracks([track], [WALL], times, factor=20)
    ends = [
        query(track.shape, p, R, WALL.shape, WALL.position, WALL.rotation).distance
        for p, R in zip(pos, rots, strict=True)
    ]
    assert min(ends) > 0.02
    worst = report.pairs[0]
    # deepest at |yaw| = atan(0.05 / 0.2) = 14 deg, where the bar reaches hypot(0.2, 0.05)
    assert worst.min_distance == pytest.approx(0.19 - np.hypot(0.2, 0.05) - 0.02, abs=1e-3)
    assert abs(worst.time - 0.5) == pytest.approx(14.04 / 120, abs=0.03)


def test_audit_minimum_agrees_with_a_dense_coal_sweep_of_the_interpolated_trajectory():
    body = CollisionBody.planar_point("blk", box([0.1, 0.06, 0.5]), theta_index=2, nq=3)
    obstacles = [WALL, Obstacle.planar_box("sq", [0.4, 0.3], [0.1, 0.1], yaw=0.3)]
    times = np.linspace(0.0, 2.0, 6)
    q = np.c_[np.linspace(-0.4, 0.6, 6), 0.3 * np.sin(np.linspace(0, 3, 6)), np.linspace(0, 2, 6)]
    report = audit_trajectory([body], obstacles, times, q, factor=40)
    dense_t = np.linspace(0.0, 2.0, 4001)
    for pair, ob in zip(report.pairs, obstacles, strict=True):
        dense = []
        for t in dense_t:
            qi = [np.interp(t, times, q[:, j]) for j in range(3)]
            dense.append(query(body.shape, [qi[0], qi[1], 0], rot_z(qi[2]), ob.shape,
                               ob.position, ob.rotation).distance)  # fmt: skip
        assert pair.min_distance >= min(dense) - 1e-12
        assert pair.min_distance == pytest.approx(min(dense), abs=5e-3)
    d = json.loads(json.dumps(report.to_dict()))
    assert d["min_distance"] == report.min_distance and len(d["pairs"]) == 2


def test_sample_times_are_ten_times_finer_than_the_grid_and_coarser_factors_are_refused():
    grid = np.array([0.0, 0.1, 0.3, 0.35])
    s = sample_times(grid, 10)
    assert len(s) == 3 * 10 + 1 and np.all(np.isin(grid, s))
    assert np.max(np.diff(s)) == pytest.approx(0.02)
    with pytest.raises(GeometryError, match=">= 10"):
        sample_times(grid, 5)


def test_bad_trajectories_raise_data_errors_naming_the_problem():
    body = CollisionBody.planar_point("ball", sphere(0.05), nq=2)
    with pytest.raises(DataError, match="strictly increasing"):
        audit_trajectory([body], [WALL], [0.0, 1.0, 1.0], np.zeros((3, 2)))
    with pytest.raises(DataError, match="3 rows"):
        audit_trajectory([body], [WALL], [0.0, 1.0, 2.0], np.zeros((2, 2)))
    with pytest.raises(DataError, match="nq = 2"):
        audit_trajectory([body], [WALL], [0.0, 1.0], np.zeros((2, 3)))
    with pytest.raises(DataError, match=r"positions must be finite \(2, 3\)"):
        PoseTrack("t", sphere(0.1), times=[0, 1], positions=np.zeros((3, 3)))
    with pytest.raises(GeometryError, match="at least one body"):
        audit_tracks([], [WALL], [0.0, 1.0])
