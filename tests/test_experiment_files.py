"""Every experiment file shipped in data/experiments/ loads and names registered backends."""

from pathlib import Path

import pytest

import backends  # noqa: F401  (registers the backends)
from toolkit.config.loading import load_experiment
from toolkit.registry import get_backend

EXPERIMENTS = sorted((Path(__file__).parents[1] / "data" / "experiments").glob("*.yaml"))


def test_there_are_experiment_files():
    assert len(EXPERIMENTS) >= 5


@pytest.mark.parametrize("path", EXPERIMENTS, ids=lambda p: p.name)
def test_experiment_file_loads(path):
    experiment = load_experiment(path)
    assert experiment.name and experiment.seeds and experiment.backends
    for spec in experiment.backends:  # grids are expanded at load: one value per field
        get_backend(spec.name).Config(**{**experiment.backend_defaults.get(spec.name, {}),
                                         **spec.params})
