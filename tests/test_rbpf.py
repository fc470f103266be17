"""The rbpf backend end to end: accuracy on a simulated loop, repeatability, output contract."""

import json

import numpy as np
import pytest
from pydantic import ValidationError

import backends.rbpf  # noqa: F401  (registers "rbpf" and `bench rbpf`)
from backends.rbpf import RbpfBackend, RbpfConfig
from evaluation.ate import ate
from toolkit import se2
from toolkit.registry import available_benchmarks, get_backend, make_backend
from toolkit.sim import SimulationConfig, simulate

#: Wheel noise and a heading bias: dead reckoning drifts about 3.9 m ATE on the office loop.
DRIFT = SimulationConfig(wheel_noise=0.01, heading_bias=-0.005)
#: Small and fast: 8 particles, every 2nd beam.
FAST = dict(particles=8, beam_step=2)


@pytest.fixture(scope="module")
def loop():
    return simulate("office-loop", seed=0, config=DRIFT)


@pytest.fixture(scope="module")
def firefly_run(loop):
    return RbpfBackend(RbpfConfig(**FAST)).run(loop, np.random.default_rng(0))


def test_registered_with_its_needs_and_benchmark():
    cls = get_backend("rbpf")
    assert cls is RbpfBackend and cls.Config is RbpfConfig
    assert cls.needs == {"odometry", "scans"}
    assert make_backend("rbpf", {"optimiser": "none"}).config.optimiser == "none"
    assert "rbpf" in available_benchmarks()


def test_paper_defaults_and_unknown_fields_rejected():
    c = RbpfConfig()
    assert (c.particles, c.optimiser, c.iterations) == (20, "firefly", 10)
    assert (c.beta0, c.gamma, c.alpha) == (1.0, 1.0, 0.001)
    assert (c.resample_threshold, c.proposal) == (0.5, "improved")
    with pytest.raises(ValidationError):
        RbpfConfig(particels=3)
    with pytest.raises(ValidationError):
        RbpfConfig(optimiser="pso")


def test_firefly_filter_beats_odometry_on_the_loop(loop, firefly_run):
    odometry = ate(loop.reference, loop.dead_reckoning()).rmse
    err = ate(loop.reference, firefly_run.trajectory).rmse
    assert odometry > 3.0
    # measured 0.224 m at seed 0 (0.08-0.32 over seeds 0-4; 0.04-0.38 with motion_in_weight,
    # the default before session 8); dead reckoning 3.9 m
    assert err < 0.3


@pytest.mark.parametrize("optimiser", ["none", "gradient-descent", "ant-colony"])
def test_every_optimiser_tracks_the_first_200_steps(loop, optimiser):
    log = loop.head(200)
    est = RbpfBackend(RbpfConfig(optimiser=optimiser, **FAST)).run(log, np.random.default_rng(1))
    # measured 0.015-0.036 m against 0.36 m of dead reckoning
    assert ate(log.reference, est.trajectory).rmse < 0.06


def test_odometry_proposal_runs_and_beats_odometry(loop):
    log = loop.head(150)
    est = RbpfBackend(RbpfConfig(proposal="odometry", optimiser="none", particles=30,
                                 beam_step=2)).run(log, np.random.default_rng(0))
    assert ate(log.reference, est.trajectory).rmse < ate(log.reference,
                                                         log.dead_reckoning()).rmse


def test_same_seed_same_result_and_output_contract(loop):
    log = loop.head(60)
    config = RbpfConfig(**FAST)
    a = RbpfBackend(config).run(log, np.random.default_rng(7))
    b = RbpfBackend(config).run(log, np.random.default_rng(7))
    np.testing.assert_array_equal(a.trajectory.poses, b.trajectory.poses)
    assert a.diagnostics["n_eff"] == b.diagnostics["n_eff"]
    np.testing.assert_array_equal(a.trajectory.stamps, log.stamps)
    np.testing.assert_array_equal(a.trajectory.poses[0], log.initial_pose)
    c = RbpfBackend(config).run(log, np.random.default_rng(8))
    assert not np.array_equal(a.trajectory.poses, c.trajectory.poses)


def test_diagnostics_are_json_and_consistent(firefly_run, loop):
    d = firefly_run.diagnostics
    json.dumps(d, allow_nan=False)
    n = d["processed_steps"] - 1
    for key in ("steps", "n_eff", "distinct", "resampled", "overlap", "seconds", "evaluations"):
        assert len(d[key]) == n
    assert all(1.0 <= v <= 8.0 + 1e-9 for v in d["n_eff"])
    assert all(1 <= v <= 8 for v in d["distinct"])
    assert any(d["resampled"]) and all(v >= 0 for v in d["overlap"])
    assert set(d["evaluations"]) == {10 * 7}  # the firefly's budget every step
    assert firefly_run.grid_map.log_odds.max() > 0


def test_map_sharing_keeps_memory_well_below_n_grids(loop, firefly_run):
    d = firefly_run.diagnostics
    assert d["distinct_tiles"] < 0.1 * d["particles"] * d["grid_tiles"]
    assert d["distinct_tiles"] < d["referenced_tiles"]
    assert d["held_tile_mib"] < 0.5 * d["unshared_tile_mib"]
    # Resampling at every scan: the particles share all but the tiles they wrote since the
    # last resampling, each from its own pose (measured 0.53 of the references; 1 = no sharing).
    shared = RbpfBackend(RbpfConfig(resample_threshold=1.0, **FAST)).run(
        loop.head(200), np.random.default_rng(0)).diagnostics
    assert shared["distinct_tiles"] < 0.6 * shared["referenced_tiles"]


def test_update_thresholds_skip_scans_and_fill_in_by_odometry(loop):
    log = loop.head(80)
    est = RbpfBackend(RbpfConfig(linear_update=0.5, angular_update=0.3, **FAST)).run(
        log, np.random.default_rng(0))
    d = est.diagnostics
    assert 1 < d["processed_steps"] < 40 and len(est.trajectory) == len(log)
    steps = d["steps"]
    # between processed steps the estimate moves exactly by the odometry
    k = next(i for i in range(1, len(log) - 1) if i not in steps and i + 1 not in steps)
    np.testing.assert_allclose(se2.between(est.trajectory.poses[k], est.trajectory.poses[k + 1]),
                               log.odometry[k], atol=1e-9)


def test_gmapping_style_matching_without_the_correlative_seed_still_tracks(loop):
    log = loop.head(200)
    est = RbpfBackend(RbpfConfig(seed_search="none", match_start="sample", coarse_kernel=3,
                                 **FAST)).run(log, np.random.default_rng(1))
    assert ate(log.reference, est.trajectory).rmse < 0.06


def test_bench_rbpf_on_a_slice_of_intel_with_its_config_fields(shared_data, monkeypatch):
    from backends.rbpf.benchmark import bench_rbpf
    monkeypatch.setenv("SLAMKIT_DATA", str(shared_data))
    result = bench_rbpf(log="intel", particles=3, scans=12, optimiser="none", max_range=50)
    assert (result["scans"], result["particles"], result["max_range"]) == (12, 3, 50.0)
    assert result["ms_per_scan"] > 0 and result["peak_rss_mb"] >= result["rss_before_mb"] > 0
    assert 0 < result["distinct_tiles"] <= result["referenced_tiles"]
    assert 0 < result["held_tile_mib"] <= result["unshared_tile_mib"]
    assert bench_rbpf(log="intel", particles=3, scans=12, optimiser="none")["max_range"] == 20.0
