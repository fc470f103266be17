"""The pso-ga backend: local search accuracy and repeatability, global search and detector."""

import json

import numpy as np
import pytest
from pydantic import ValidationError
from scipy.spatial import cKDTree

import backends  # noqa: F401  (registers the built-in backends)
import backends.pso_ga.backend as backend_module
from backends.pso_ga import PsoGaBackend, PsoGaConfig
from backends.pso_ga.backend import (WindowObjectives, ObstacleMap, derived_bounds, global_search,
                                    window_objectives_reference)
from evaluation.ate import ate
from toolkit import se2
from toolkit.grid import prepare_beams
from toolkit.registry import get_backend, make_backend
from toolkit.sim import SimulationConfig, simulate

#: Strong heading drift and wheel noise: the local search alone leaves the loop open.
DRIFT = SimulationConfig(wheel_noise=0.02, heading_bias=-0.01)


@pytest.fixture(scope="module")
def loop():
    return simulate("office-loop", seed=0, config=SimulationConfig())


@pytest.fixture(scope="module")
def local_run(loop):
    return PsoGaBackend(PsoGaConfig(global_search=False)).run(loop, np.random.default_rng(0))


def test_registered_with_its_needs():
    cls = get_backend("pso-ga")
    assert cls is PsoGaBackend and cls.Config is PsoGaConfig
    assert cls.needs == {"odometry", "scans"}
    assert make_backend("pso-ga", {"global_search": False}).config.global_search is False


def test_faithful_defaults():
    c = PsoGaConfig()
    assert (c.particles, c.c1, c.c2) == (10, 2.0, 2.0)
    assert (c.population, c.generations, c.offspring_per_parent, c.tournament_size) == (
        10, 100, 7, 5)
    assert (c.mutation_probability, c.crossover_probability, c.mutation_scale) == (0.05, 0.8, 0.1)
    assert (c.w1, c.w2, c.offspring_share, c.combine) == (0.5, 0.5, 0.8, "pareto")
    with pytest.raises(ValidationError):
        PsoGaConfig(particels=3)


def test_bounds_derive_from_the_odometry(loop):
    b = derived_bounds(loop.odometry, PsoGaConfig())
    step = np.median(np.hypot(loop.odometry[:, 0], loop.odometry[:, 1]))
    assert b[0] == b[1] == pytest.approx(0.1 * step)
    assert 0.01 <= b[2] < 0.1
    np.testing.assert_array_equal(derived_bounds(loop.odometry, PsoGaConfig(
        max_dx=0.1, max_dy=0.2, max_dtheta=0.3)), [0.1, 0.2, 0.3])


def test_local_search_reduces_ate_well_below_dead_reckoning(loop, local_run):
    dr = ate(loop.reference, loop.dead_reckoning()).rmse   # ~1.05 m
    est = ate(loop.reference, local_run.trajectory).rmse   # ~0.10 m
    assert est < 0.25 * dr
    assert len(local_run.diagnostics["local_scores"]) == len(loop) - 1
    json.dumps(local_run.diagnostics)


def test_same_seed_same_result(loop, local_run):
    again = PsoGaBackend(PsoGaConfig(global_search=False)).run(loop, np.random.default_rng(0))
    np.testing.assert_array_equal(again.trajectory.poses, local_run.trajectory.poses)


def test_eq2_local_score_runs_and_corrects(loop):
    est = PsoGaBackend(PsoGaConfig(global_search=False, local_score="eq2", iterations=5)).run(
        loop, np.random.default_rng(1))
    assert ate(loop.reference, est.trajectory).rmse < 0.4 * ate(
        loop.reference, loop.dead_reckoning()).rmse


def test_global_search_runs_on_detected_loops_and_forced():
    log = simulate("office-loop", seed=0, config=DRIFT)
    cfg = PsoGaConfig(generations=4, forced_interval=150)
    est = PsoGaBackend(cfg).run(log, np.random.default_rng(0))
    d = est.diagnostics
    assert d["loops"], "the drifted loop must be detected"
    assert any(r[2] for r in d["global_runs"]) and any(not r[2] for r in d["global_runs"])
    assert all(len(h) <= cfg.generations + 1 for h in d["global_fitness"])
    assert np.all(np.isfinite(est.trajectory.poses))
    json.dumps(d)
    assert ate(log.reference, est.trajectory).rmse < ate(log.reference, log.dead_reckoning()).rmse


def test_global_search_returns_bounded_spread_errors(loop, local_run):
    poses = local_run.trajectory.poses
    inc = se2.between(poses[:-1], poses[1:])
    cfg = PsoGaConfig(generations=3, parts=4)
    beams = prepare_beams(loop.scans, beam_step=cfg.beam_step, range_cut=cfg.range_cut)
    gmap = ObstacleMap([beams.local[k][beams.hit[k]] for k in range(len(loop))], cfg.resolution)
    for k in range(len(loop)):
        gmap.place(k, poses[k])
    errors, history = global_search(inc, poses, 100, 180, gmap, cfg, np.random.default_rng(0),
                                    None, 0.0)
    assert errors.shape == (80, 3)
    assert np.shape(history) == (cfg.generations + 1, 2) and np.all(np.isfinite(history))
    # sigma = 0.25 * 20 steps, so no step gets more than its part's whole error
    assert np.all(np.abs(errors) <= [cfg.max_part_dx, cfg.max_part_dy, cfg.max_part_dtheta])


@pytest.fixture(scope="module")
def moderate():
    """Drift the local search leaves about 0.3 m ATE on; the loop closes at step ~496."""
    return simulate("office-loop", seed=0, config=SimulationConfig(wheel_noise=0.01,
                                                                   heading_bias=-0.005))


def test_loop_closure_global_search_beats_local_search_and_repeats(moderate):
    cfg = PsoGaConfig(generations=20)
    local = PsoGaBackend(PsoGaConfig(global_search=False)).run(moderate, np.random.default_rng(1))
    est = PsoGaBackend(cfg).run(moderate, np.random.default_rng(1))
    assert [r[:2] for r in est.diagnostics["global_runs"]] == [[496, 96]]
    assert est.diagnostics["loops"][0][1] < 10  # the start of the loop
    # measured: local 0.31 m, with the global search 0.16 m (rng 1; rng 0: 0.28 -> 0.27)
    assert ate(moderate.reference, est.trajectory).rmse < 0.8 * ate(
        moderate.reference, local.trajectory).rmse
    again = PsoGaBackend(cfg).run(moderate, np.random.default_rng(1))
    np.testing.assert_array_equal(again.trajectory.poses, est.trajectory.poses)


def test_incremental_old_map_matches_a_rebuild(loop, local_run):
    beams = prepare_beams(loop.scans, beam_step=2, range_cut=8.0)
    gmap = ObstacleMap([beams.local[k][beams.hit[k]] for k in range(60)], 0.05)
    for k in range(60):
        gmap.place(k, local_run.trajectory.poses[k])
    gmap.old_map(20)
    fine, _ = gmap.old_map(50)
    np.testing.assert_array_equal(fine, gmap.unique(0, 50)[0])
    gmap.place(10, local_run.trajectory.poses[10] + [0.5, 0.0, 0.0])  # invalidates the cache
    np.testing.assert_array_equal(gmap.old_map(50)[0], gmap.unique(0, 50)[0])


@pytest.mark.parametrize("margin, max_cells", [(3.0, 1 << 23), (-4.0, 1 << 23), (3.0, 0)])
def test_window_objectives_equal_the_definition(loop, local_run, monkeypatch, margin,
                                                max_cells):
    # the dense box of the kernel (whole window, mostly outside it, none) changes no count
    monkeypatch.setattr(backend_module, "BOX_MARGIN", margin)
    monkeypatch.setattr(backend_module, "BOX_MAX_CELLS", max_cells)
    poses = local_run.trajectory.poses
    beams = prepare_beams(loop.scans, beam_step=2, range_cut=8.0)
    gmap = ObstacleMap([beams.local[k][beams.hit[k]] for k in range(len(loop))], 0.05)
    for k in range(len(loop)):
        gmap.place(k, poses[k])
    s, k, old = 150, 230, 5
    rng = np.random.default_rng(4)
    cands = poses[None, s:k + 1] + rng.normal(0, [0.05, 0.05, 0.01], (6, k - s + 1, 3))
    old_walls = np.concatenate(gmap.world[:s])
    cands[0, :, :2] = old_walls[rng.choice(len(old_walls), k - s + 1)]  # path on old obstacles
    cands[1, :, :2] = se2.transform_points(cands[1, 0], gmap.hits_local[s])[:k - s + 1]  # own
    got = WindowObjectives(gmap, s, k, 0.5, 0.5, old)(cands)
    fixed, counts = gmap.unique(0, s)
    ref = np.concatenate(gmap.world[old - 2:old + 3])
    want = [window_objectives_reference(c, s, gmap, fixed, int(counts.sum()), 0.5, 0.5,
                                        (cKDTree(ref), k)) for c in cands]
    np.testing.assert_allclose(got, want, rtol=1e-12)
    assert len(np.unique(got[:, 0])) > 1 and np.all(got[:, 1] < 0)
    assert got[0, 1] < -0.5 * 10 and got[1, 1] < -0.5 * 10  # many path conflicts
