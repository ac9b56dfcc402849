"""The extended Kalman filter: it reduces the error of noisy poses with known truth, and late
measurements fused at their own time give what on-time fusion gives."""

import numpy as np
import pytest

from toolkit.control.filter import KalmanFilter, wrap
from toolkit.errors import DataError, ProblemError

DT = 0.01
SIGMA = np.array([0.002, 0.002, 0.0175])  # measurement noise [m, m, rad]


def unicycle(x, u):
    """Pose (x, y, θ) moved by speed v [m/s] and turn rate w [rad/s] over DT."""
    v, w = u
    th = x[2] + 0.5 * w * DT
    return np.array([x[0] + v * DT * np.cos(th), x[1] + v * DT * np.sin(th), x[2] + w * DT])


def run(n=600, seed=0):
    """Truth with small unmodelled wobble, noisy measurements of it, and the inputs."""
    rng = np.random.default_rng(seed)
    x = np.array([0.0, 0.0, 0.3])
    truth, meas, inputs = [x], [x + rng.standard_normal(3) * SIGMA], [None]
    for k in range(1, n):
        u = (0.05, 0.4 * np.sin(0.01 * k))
        x = unicycle(x, u) + rng.standard_normal(3) * [2e-5, 2e-5, 2e-4]
        truth.append(x)
        meas.append(x + rng.standard_normal(3) * SIGMA)
        inputs.append(u)
    return np.array(truth), np.array(meas), inputs


def make(x0, **kw):
    return KalmanFilter(x0, SIGMA**2, unicycle, [2e-5**2, 2e-5**2, 2e-4**2], SIGMA**2,
                        angles=(2,), **kw)  # fmt: skip


def test_the_filter_estimate_is_closer_to_the_truth_than_the_raw_measurements():
    truth, meas, inputs = run()
    kf = make(meas[0])
    est = [kf.x]
    for k in range(1, len(truth)):
        kf.predict(k * DT, inputs[k])
        est.append(kf.update(meas[k]))
    est = np.array(est)
    raw = np.sqrt(np.mean(np.sum((meas[:, :2] - truth[:, :2]) ** 2, 1)))
    rms = np.sqrt(np.mean(np.sum((est[:, :2] - truth[:, :2]) ** 2, 1)))
    raw_th = np.sqrt(np.mean(wrap(meas[:, 2] - truth[:, 2]) ** 2))
    rms_th = np.sqrt(np.mean(wrap(est[:, 2] - truth[:, 2]) ** 2))
    assert rms < 0.35 * raw and rms_th < 0.35 * raw_th, (rms, raw, rms_th, raw_th)
    # its covariance tells the size of its error
    sd = np.sqrt(np.diag(kf.P))
    assert 0.3 < np.sqrt(np.mean((est[-200:, 0] - truth[-200:, 0]) ** 2)) / sd[0] < 3


@pytest.mark.parametrize("replay, tol", [("exact", 1e-12), ("linear", 1e-6)])
def test_late_measurements_fused_at_their_time_match_on_time_fusion(replay, tol):
    truth, meas, inputs = run(n=300, seed=1)
    lag = 10  # measurements arrive 10 steps late
    on_time, late = make(meas[0]), make(meas[0], replay=replay, max_lag=0.5)
    for k in range(1, len(truth)):
        on_time.predict(k * DT, inputs[k])
        on_time.update(meas[k])
        late.predict(k * DT, inputs[k])
        if k - lag >= 1:  # measurement 0 is the prior of both
            late.update(meas[k - lag], t=(k - lag) * DT)
    for j in range(len(truth) - lag, len(truth)):  # the last ones arrive after the end
        late.update(meas[j], t=j * DT)
    np.testing.assert_allclose(late.x, on_time.x, atol=tol)
    np.testing.assert_allclose(late.P, on_time.P, atol=tol)


def test_a_measurement_older_than_the_kept_history_is_refused_and_counted():
    kf = make(np.zeros(3), max_lag=0.05)
    for k in range(1, 20):
        kf.predict(k * DT, (0.05, 0.0))
    before = kf.x
    np.testing.assert_array_equal(kf.update(np.ones(3), t=0.01), before)
    assert kf.rejected == 1


def test_heading_innovations_are_wrapped():
    kf = KalmanFilter([0.0, 0.0, np.pi - 0.01], np.ones(3), unicycle, np.zeros(3),
                      np.ones(3), angles=(2,))  # fmt: skip
    x = kf.update([0.0, 0.0, -np.pi + 0.01])  # 0.02 rad away across the cut, not 2π
    assert abs(wrap(x[2] - np.pi)) < 0.02


def test_bad_shapes_and_covariances_are_refused():
    with pytest.raises(ProblemError, match="H must"):
        KalmanFilter(np.zeros(3), 1.0, unicycle, 1.0, 1.0, H=np.eye(2))
    with pytest.raises(ProblemError, match="semi-definite"):
        KalmanFilter(np.zeros(3), -np.ones(3), unicycle, 1.0, 1.0)
    with pytest.raises(ProblemError, match="replay"):
        KalmanFilter(np.zeros(3), 1.0, unicycle, 1.0, 1.0, replay="cubic")
    with pytest.raises(DataError, match="finite"):
        KalmanFilter(np.zeros(3), 1.0, unicycle, 1.0, 1.0).update([np.nan, 0, 0])
