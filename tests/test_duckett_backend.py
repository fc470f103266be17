"""The duckett-ga loop: accuracy on a simulated loop, repeatability, diagnostics, variants."""

import numpy as np
import pytest
from pydantic import ValidationError

import backends  # noqa: F401  (registers the built-in backends)
from backends.duckett_ga import DuckettGABackend, DuckettGAConfig
from evaluation.ate import ate
from toolkit.registry import get_backend, make_backend
from toolkit.sim import SimulationConfig, simulate

#: Systematic odometry errors the ±2 % encoding can express: distance scale +1.5 % on both
#: wheels, rotation scale -2 % (wheelbase), almost no random noise.
CORRECTABLE = SimulationConfig(wheel_scale_error_left=0.015, wheel_scale_error_right=0.015,
                               wheelbase_error=0.02, heading_bias=0.0, wheel_noise=0.001)


@pytest.fixture(scope="module")
def loop():
    return simulate("office-loop", seed=3, config=CORRECTABLE)


def toy_fitness(log, config):
    """Squared distance of every pose to the reference: a cheap stand-in for the map fitness."""
    ref = log.reference.poses[:, :2]
    return lambda poses: np.sum((poses[..., :2] - ref) ** 2, axis=(1, 2))


def test_registered_with_its_needs():
    cls = get_backend("duckett-ga")
    assert cls is DuckettGABackend and cls.Config is DuckettGAConfig
    assert cls.needs == {"odometry", "scans"}
    assert make_backend("duckett-ga", {"population_size": 10}).config.population_size == 10


def test_faithful_defaults():
    c = DuckettGAConfig()
    assert (c.segment_length, c.distance_bound, c.rotation_bound) == (3.0, 0.02, 0.02)
    assert (c.resolution, c.beam_step, c.range_cut, c.weight) == (0.1, 5, 8.0, 0.3)
    assert (c.population_size, c.generations, c.lambda_max, c.lambda_min) == (50, 150, 1.5, 0.5)
    assert (c.crossover_probability, c.mutation_probability) == (0.85, 0.005)
    assert (c.elitism, c.init, c.local_refinement, c.rotation_mode, c.compactness) == (
        0, "uniform", False, "multiplicative", "bbox")


def test_config_rejects_inconsistent_values():
    with pytest.raises(ValidationError, match="lambda"):
        DuckettGAConfig(lambda_max=1.6)
    with pytest.raises(ValidationError, match="elitism"):
        DuckettGAConfig(population_size=4, elitism=4)
    with pytest.raises(ValidationError):
        DuckettGAConfig(populaton_size=4)


@pytest.mark.parametrize("seed", [0, 1])
def test_ga_reduces_ate_well_below_dead_reckoning(loop, seed):
    dr = ate(loop.reference, loop.dead_reckoning()).rmse
    est = DuckettGABackend(DuckettGAConfig(), toy_fitness).run(loop, np.random.default_rng(seed))
    # Dead reckoning ~0.36 m; the GA ~0.05-0.08 m. Flat selection (~0.15 m) or selection of
    # the weakest (~0.2 m) fail this.
    assert dr > 0.3
    assert ate(loop.reference, est.trajectory).rmse < 0.1
    assert est.diagnostics["final_fitness"] < 0.05 * est.diagnostics["odometry_fitness"]


def test_same_seed_same_result_and_seed_matters(loop):
    cfg = DuckettGAConfig(population_size=20, generations=15)
    a = DuckettGABackend(cfg, toy_fitness).run(loop, np.random.default_rng(7))
    b = DuckettGABackend(cfg, toy_fitness).run(loop, np.random.default_rng(7))
    c = DuckettGABackend(cfg, toy_fitness).run(loop, np.random.default_rng(8))
    np.testing.assert_array_equal(a.trajectory.poses, b.trajectory.poses)
    assert a.diagnostics["best_fitness"] == b.diagnostics["best_fitness"]
    assert not np.array_equal(a.trajectory.poses, c.trajectory.poses)


def test_diagnostics_and_progress(loop):
    calls = []
    cfg = DuckettGAConfig(population_size=10, generations=6)
    est = DuckettGABackend(cfg, toy_fitness).run(loop, np.random.default_rng(0),
                                                 lambda d, t: calls.append((d, t)))
    d = est.diagnostics
    assert calls == [(g, 6) for g in range(1, 7)]
    assert len(d["best_fitness"]) == len(d["median_fitness"]) == len(d["generation_seconds"]) == 6
    assert all(b <= m for b, m in zip(d["best_fitness"], d["median_fitness"]))
    assert d["evaluations"] == 60 and d["final_fitness"] == min(d["best_fitness"])
    assert len(d["best_chromosome"]) == 2 * d["segments"]
    assert np.all(np.abs(d["best_chromosome"]) <= 0.02)
    assert d["config"] == cfg.model_dump()
    assert len(est.trajectory) == len(loop)
    np.testing.assert_allclose(est.trajectory.poses[0], loop.initial_pose)


def test_elitism_makes_best_fitness_monotone(loop):
    cfg = DuckettGAConfig(population_size=10, generations=20, elitism=1)
    d = DuckettGABackend(cfg, toy_fitness).run(loop, np.random.default_rng(0)).diagnostics
    assert np.all(np.diff(d["best_fitness"]) <= 0)


def test_odometry_init_contains_dead_reckoning(loop):
    cfg = DuckettGAConfig(population_size=10, generations=1, init="odometry")
    d = DuckettGABackend(cfg, toy_fitness).run(loop, np.random.default_rng(0)).diagnostics
    assert d["best_fitness"][0] <= d["odometry_fitness"]


def test_local_refinement_improves_and_respects_its_budget(loop):
    base = dict(population_size=10, generations=5)
    ga = DuckettGABackend(DuckettGAConfig(**base), toy_fitness)
    refined = DuckettGABackend(
        DuckettGAConfig(**base, local_refinement=True, refinement_evaluations=300), toy_fitness)
    a = ga.run(loop, np.random.default_rng(0)).diagnostics
    b = refined.run(loop, np.random.default_rng(0)).diagnostics
    assert b["evaluations"] == 50 + 300
    assert b["final_fitness"] < 0.7 * a["final_fitness"]
    assert np.all(np.diff(b["refinement_fitness"]) <= 0)


def test_additive_rotation_corrects_a_heading_drift():
    # A 0.4 % right-wheel excess turns the robot by 0.01 rad/m even on straight runs: only the
    # additive mode can undo it (DR ~3.2 m, multiplicative ~1.8 m, additive ~0.15 m).
    log = simulate("office-loop", seed=3, config=SimulationConfig(
        wheel_scale_error_left=0.0, wheel_scale_error_right=0.004, wheelbase_error=0.0,
        heading_bias=0.0, wheel_noise=0.001))
    cfg = dict(population_size=30, generations=60)
    mult = DuckettGABackend(DuckettGAConfig(**cfg), toy_fitness).run(
        log, np.random.default_rng(0))
    add = DuckettGABackend(DuckettGAConfig(**cfg, rotation_mode="additive"), toy_fitness).run(
        log, np.random.default_rng(0))
    assert ate(log.reference, add.trajectory).rmse < 0.5 * ate(log.reference, mult.trajectory).rmse


def test_needs_scans_for_the_map_fitness():
    from helpers import log_from_reference, random_walk
    from toolkit.errors import NotApplicableError

    with pytest.raises(NotApplicableError):
        DuckettGABackend().run(log_from_reference(random_walk(20)), np.random.default_rng(0))


def test_faithful_ga_on_the_map_fitness_beats_dead_reckoning(loop):
    # The paper's GA and fitness (50 x 150, F = MC1 + 0.3 MC2 on a 10 cm grid), ~6 s.
    # Seeds 0-2 reach 0.084-0.087 m against 0.36 m dead reckoning and F ~0.87 of the odometry's;
    # selecting the weakest (0.17-0.22 m), flat selection (0.18-0.22 m) or no crossover
    # (0.14-0.19 m) fail.
    est = DuckettGABackend().run(loop, np.random.default_rng(0))
    d = est.diagnostics
    assert ate(loop.reference, est.trajectory).rmse < 0.12
    assert d["final_fitness"] < 0.92 * d["odometry_fitness"]
    assert d["evaluations"] == 7500


def test_map_fitness_same_seed_same_result(loop):
    cfg = DuckettGAConfig(population_size=10, generations=5, compactness="occupied_cells")
    a = DuckettGABackend(cfg).run(loop, np.random.default_rng(3))
    b = DuckettGABackend(cfg).run(loop, np.random.default_rng(3))
    np.testing.assert_array_equal(a.trajectory.poses, b.trajectory.poses)
    assert a.diagnostics["best_fitness"] == b.diagnostics["best_fitness"]


def test_compactness_variant_uses_occupied_cells(loop):
    from backends.duckett_ga import grid_fitness
    from toolkit.grid import FitnessEvaluator, prepare_beams

    poses = np.stack([loop.dead_reckoning().poses, loop.reference.poses])
    direct = FitnessEvaluator(prepare_beams(loop.scans, beam_step=5, range_cut=8.0),
                              resolution=0.1, weight=0.3).evaluate(poses)
    bbox = grid_fitness(loop, DuckettGAConfig())(poses)
    cells = grid_fitness(loop, DuckettGAConfig(compactness="occupied_cells"))(poses)
    np.testing.assert_allclose(bbox, direct.f)
    np.testing.assert_allclose(cells, direct.mc1 + 0.3 * direct.n_occupied)
