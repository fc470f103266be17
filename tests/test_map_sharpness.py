"""scripts/map_sharpness.py: which runs it scores, and the noise calibration."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
from helpers import write_experiment

from toolkit.config.loading import load_experiment
from toolkit.datapath import resolve_data_path
from toolkit.runner.sweep import run_experiment

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "map_sharpness.py"
EXPERIMENT = """
name: sharp
seeds: [0, 1]
workers: 0
datasets: [{name: sim-a, source: simulated, world: office-loop, seed: 2,
            params: {step_distance: 1.0, step_angle: 0.5}}]
backends: [odometry]
"""


def _script():
    spec = importlib.util.spec_from_file_location("map_sharpness", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_equivalent_noise_interpolates_the_calibration_curve():
    noise = _script().equivalent_noise
    sigmas, figures = [0.0, 0.01, 0.02], [-4.0, -3.6, -3.0]
    assert noise(-3.8, sigmas, figures) == pytest.approx(0.005)
    assert noise(-3.3, sigmas, figures) == pytest.approx(0.015)
    assert noise(-4.1, sigmas, figures) is None and noise(-2.9, sigmas, figures) is None


def test_table_runs_are_the_finished_runs_by_log_and_backend_in_seed_order(tmp_path):
    experiment = load_experiment(write_experiment(tmp_path, EXPERIMENT), [])
    result = run_experiment(experiment, resolve_data_path(), show_progress=False)
    runs = _script().table_runs(result.output)
    assert list(runs) == [("sim-a", "odometry")]
    paths = runs[("sim-a", "odometry")]
    assert [p.name.split("-")[1] for p in paths] == ["0", "1"]
    assert all((p / "trajectory.tum").is_file() for p in paths)
