"""The estimation box plots render without pyplot: a PNG with one panel per error."""

import numpy as np

from tasks.cartpole.outputs import estimation_boxplots
from tasks.cartpole.walls_data import ESTIMATED


def test_box_plots_are_written_without_touching_pyplot(tmp_path):
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    rng = np.random.default_rng(0)
    recs = [{"sigma": s, "solved": True, "nrmse": abs(rng.normal(s, 1e-3)),
             "nrmse_noise_floor": s, "rel_error": {p: abs(rng.normal(0, 0.05)) for p in ESTIMATED}}
            for s in (0.001, 0.01) for _ in range(4)]  # fmt: skip
    png = tmp_path / "box.png"
    estimation_boxplots(png, recs, recs[:4], [0.001, 0.01])
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 10_000
    assert plt.get_fignums() == before
