"""The pose measurement model: seeded Gaussian noise, latency, frame period, refusals."""

import numpy as np
import pytest

from toolkit.control.measurement import PoseMeasurement
from toolkit.errors import ProblemError

TICK = 0.01


def feed(sensor, n, truth=lambda t: np.array([t, -t, 0.5 * t])):
    got = []
    for k in range(n):
        t = k * TICK
        sensor.observe(t, truth(t))
        got += [(t, m) for m in sensor.receive(t)]
    return got


def test_noise_has_the_given_standard_deviations_and_zero_mean():
    sensor = PoseMeasurement((0.002, 0.002, 0.0175), seed=3)
    got = feed(sensor, 4000)
    err = np.array([m.value - m.truth for _, m in got])
    np.testing.assert_allclose(err.std(axis=0), [0.002, 0.002, 0.0175], rtol=0.05)
    assert np.all(np.abs(err.mean(axis=0)) < 4 * np.array([0.002, 0.002, 0.0175]) / 60)


def test_the_same_seed_gives_the_same_noise_and_another_seed_other_noise():
    a = [m.value for _, m in feed(PoseMeasurement((0.01, 0.01, 0.1), seed=7), 50)]
    b = [m.value for _, m in feed(PoseMeasurement((0.01, 0.01, 0.1), seed=7), 50)]
    c = [m.value for _, m in feed(PoseMeasurement((0.01, 0.01, 0.1), seed=8), 50)]
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_a_frame_arrives_latency_seconds_after_it_was_taken_and_shows_that_time():
    sensor = PoseMeasurement((0.0, 0.0, 0.0), latency=0.1)
    got = feed(sensor, 100)
    assert got[0][0] == pytest.approx(0.1)  # nothing before the first frame's arrival
    for t_rx, m in got:
        assert t_rx == pytest.approx(m.t + 0.1)
        np.testing.assert_array_equal(m.value, [m.t, -m.t, 0.5 * m.t])  # the old pose, exact
    assert len(got) == 90  # frames of 0.00 ... 0.89 s


def test_frames_are_taken_at_the_frame_period():
    sensor = PoseMeasurement((0.0, 0.0, 0.0), period=0.03)
    got = feed(sensor, 31)
    np.testing.assert_allclose([m.t for _, m in got], np.arange(0, 0.31, 0.03), atol=1e-12)


def test_bad_noise_latency_period_and_pose_size_are_refused():
    with pytest.raises(ProblemError, match="sigma"):
        PoseMeasurement((-1.0, 0.0, 0.0))
    with pytest.raises(ProblemError, match="latency"):
        PoseMeasurement((0.0, 0.0, 0.0), latency=float("nan"))
    with pytest.raises(ProblemError, match="period"):
        PoseMeasurement((0.0, 0.0, 0.0), period=0.0)
    with pytest.raises(ProblemError, match="entries"):
        PoseMeasurement((0.0, 0.0, 0.0)).observe(0.0, [1.0, 2.0])
