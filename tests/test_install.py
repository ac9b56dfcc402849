"""A non-editable install in a fresh virtual environment runs the main job from another folder."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_a_wheel_installed_in_a_fresh_venv_plans_and_validates_the_default_push(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    subprocess.run(
        [str(py), "-m", "pip", "install", "--quiet", str(ROOT)], check=True, env=env, cwd=tmp_path
    )
    where = subprocess.run(
        [str(py), "-c", "import tasks.models, toolkit; print(tasks.models.path('pusher_slider'))"],
        capture_output=True, text=True, check=True, env=env, cwd=tmp_path,
    )  # fmt: skip
    scene = Path(where.stdout.strip())
    assert str(venv) in str(scene) and scene.is_file(), "models must come from the installed copy"
    job = subprocess.run(
        [str(venv / "bin" / "contact-plan-pushing")],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600,
    )  # fmt: skip
    assert job.returncode == 0, job.stderr[-2000:]
    out = tmp_path / "out" / "pushing" / "corridor"
    report = json.loads((out / "report.json").read_text())
    assert report["status"] == "solved"
    assert report["closed_loop"]["final_position_error_m"] < 0.02
    for name in ("plan.npz", "playback.html", "plots.png"):
        assert (out / name).stat().st_size > 0
