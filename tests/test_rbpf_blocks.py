"""Building blocks of the rbpf backend against their definitions: resampling, optimisers,
motion models, copy-on-write maps and the scan likelihood."""

import numpy as np
import pytest

from backends.rbpf import motion, optimisers
from toolkit import resampling
from backends.rbpf.config import RbpfConfig
from backends.rbpf.filter import weight_gain
from backends.rbpf.likelihood import ScanModel
from backends.rbpf.maps import TileMaps
from toolkit import se2
from toolkit.grid.logodds import log_odds_grid
from toolkit.grid.beams import Beams

WEIGHTS = np.array([0.05, 0.4, 0.1, 0.3, 0.15])


# --- resampling ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(resampling.SCHEMES))
def test_scheme_shape_determinism_and_expected_copies(name):
    scheme = resampling.SCHEMES[name]
    a = scheme(WEIGHTS, np.random.default_rng(3))
    assert a.shape == (5,) and np.all(np.diff(a) >= 0) and a.min() >= 0 and a.max() < 5
    assert np.array_equal(a, scheme(WEIGHTS, np.random.default_rng(3)))
    rng = np.random.default_rng(0)
    counts = np.array([np.bincount(scheme(WEIGHTS, rng), minlength=5) for _ in range(4000)])
    assert np.all(counts.sum(axis=1) == 5)
    np.testing.assert_allclose(counts.mean(axis=0), 5 * WEIGHTS, atol=0.06)


def test_systematic_and_residual_copies_are_floor_or_ceil():
    rng = np.random.default_rng(1)
    for name in ("systematic", "residual"):
        for _ in range(200):
            c = np.bincount(resampling.SCHEMES[name](WEIGHTS, rng), minlength=5)
            assert np.all(c >= np.floor(5 * WEIGHTS))
            if name == "systematic":
                assert np.all(c <= np.ceil(5 * WEIGHTS))


def test_multinomial_copies_are_binomial():
    rng = np.random.default_rng(2)
    counts = np.array([np.bincount(resampling.multinomial(WEIGHTS, rng), minlength=5)
                       for _ in range(4000)])
    np.testing.assert_allclose(counts.var(axis=0), 5 * WEIGHTS * (1 - WEIGHTS), rtol=0.12)


def test_effective_sample_size_formula():
    assert resampling.effective_sample_size(np.full(8, 1 / 8)) == pytest.approx(8)
    assert resampling.effective_sample_size(np.eye(4)[2]) == pytest.approx(1)
    assert resampling.effective_sample_size(WEIGHTS) == pytest.approx(1 / np.sum(WEIGHTS**2))
    w = resampling.normalise_log_weights(np.log(WEIGHTS) + 1000.0)
    np.testing.assert_allclose(w, WEIGHTS)


def test_selective_resampling_threshold():
    rng = np.random.default_rng(0)
    w = np.array([0.7, 0.1, 0.1, 0.1])  # N_eff = 1 / 0.52 = 1.923
    idx, n_eff = resampling.selective_resample(w, rng, threshold=0.5)
    assert idx is not None and n_eff == pytest.approx(1 / 0.52)
    idx, _ = resampling.selective_resample(w, rng, threshold=1.9 / 4)
    assert idx is None


# --- optimisers ---------------------------------------------------------------------------

def _swarm(n=6, seed=0):
    rng = np.random.default_rng(seed)
    poses = rng.normal(0, 0.2, (n, 3))
    return optimisers.Swarm(poses, rng.normal(0, 1, n), np.zeros(n))


def test_firefly_moves_toward_pbest_by_beta_times_difference():
    s = _swarm()
    best = 2
    moved = optimisers.firefly_step(s.poses, best, beta0=0.8, gamma=1.5, alpha=0.0,
                                    rng=np.random.default_rng(0))
    diff = s.poses[best] - s.poses
    diff[:, 2] = se2.wrap_angle(diff[:, 2])
    beta = 0.8 * np.exp(-1.5 * np.sum(diff**2, axis=1))
    np.testing.assert_allclose(moved, s.poses + beta[:, None] * diff, atol=1e-12)
    np.testing.assert_array_equal(moved[best], s.poses[best])


def test_firefly_alpha_step_is_uniform_in_half_alpha():
    poses = np.zeros((2000, 3))
    moved = optimisers.firefly_step(poses, 0, 1.0, 1.0, 0.01, np.random.default_rng(0))
    noise = moved[1:]
    assert np.all(np.abs(noise) <= 0.005) and noise.std() == pytest.approx(0.01 / 12**0.5, 0.05)


def test_firefly_brightness_is_weight_and_reweights():
    s = _swarm()
    best = int(np.argmax(s.log_weights))
    target = s.poses[best].copy()

    def score(poses, owners):  # a likelihood peaked at pbest's pose
        return -np.sum((poses - target) ** 2, axis=1)

    s.log_likelihood = score(s.poses, np.arange(6))
    before = s.log_weights.copy()
    out = optimisers.firefly(s, score, np.random.default_rng(0), iterations=1, alpha=0.0)
    assert out.evaluations == 5
    np.testing.assert_array_equal(out.poses[best], target)
    assert np.all(out.log_weights >= before - 1e-12)  # every move closed in on the peak
    np.testing.assert_allclose(out.log_likelihood, score(out.poses, np.arange(6)))


def _quadratic(poses, owners):
    return -10 * ((poses[:, 0] - 0.1) ** 2 + (poses[:, 1] + 0.05) ** 2 + 4 * poses[:, 2] ** 2)


def test_gradient_descent_decreases_a_smooth_cost():
    s = _swarm(n=5)
    s.log_likelihood = _quadratic(s.poses, np.arange(5))
    before = -s.log_likelihood.copy()
    out = optimisers.gradient_descent(s, _quadratic, budget=200, step=0.05, theta_scale=1.0)
    after = -_quadratic(out.poses, np.arange(5))
    assert np.all(after < before) and np.all(after < 0.1 * before)
    np.testing.assert_allclose(-out.log_likelihood, after)


def test_gradient_descent_round_is_the_forward_difference_step_on_each_own_map():
    s = _swarm(n=4)
    centres = np.array([[0.3, 0.0, 0.1], [-0.2, 0.4, 0.0], [0.0, -0.3, -0.2], [0.5, 0.5, 0.3]])
    weights = np.array([1.0, 2.0, 3.0])

    def score(poses, owners):  # each particle's "map" peaks at its own centre
        return -np.sum(weights * (poses - centres[owners]) ** 2, axis=1)

    s.log_likelihood = score(s.poses, np.arange(4))
    x, f0 = s.poses.copy(), -s.log_likelihood.copy()
    step, theta_scale, delta = 0.01, 0.5, 0.002
    out = optimisers.gradient_descent(s, score, budget=16, step=step, theta_scale=theta_scale,
                                      delta=delta)
    scale = np.array([1.0, 1.0, theta_scale])
    grad = np.empty((4, 3))
    for axis in range(3):
        probe = x.copy()
        probe[:, axis] += delta * scale[axis]
        grad[:, axis] = (-score(probe, np.arange(4)) - f0) / (delta * scale[axis])
    norm = np.linalg.norm(grad * scale, axis=1)
    expected = x - (step / norm)[:, None] * grad * scale**2
    assert out.evaluations == 16
    np.testing.assert_allclose(out.poses, expected, rtol=0, atol=1e-12)


def test_aco_samples_from_the_archive_gaussian_kernel():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.1], [0.0, 2.0, -0.1], [3.0, 1.0, 0.2]])
    log_w = np.array([0.0, 3.0, 1.0, 2.0])  # ranks: 1, 3, 2, 0
    ants, guides = optimisers.aco_sample(poses, log_w, 40000, q=0.5, xi=0.85,
                                         rng=np.random.default_rng(0))
    p = optimisers.aco_weights(4, 0.5)
    freq = np.bincount(guides, minlength=4) / len(guides)
    np.testing.assert_allclose(freq[[1, 3, 2, 0]], p, atol=0.01)
    for l in range(4):
        sigma = 0.85 * np.abs(poses - poses[l]).sum(axis=0) / 3
        mine = ants[guides == l]
        np.testing.assert_allclose(mine.mean(axis=0), poses[l], atol=4 * sigma.max() / len(mine)**0.5)
        np.testing.assert_allclose(mine.std(axis=0), sigma, rtol=0.05)


def test_equal_evaluation_budgets():
    n, it = 7, 10
    budget = optimisers.evaluation_budget(n, it)
    assert budget == it * (n - 1)
    ff = optimisers.firefly(_swarm(n), _quadratic, np.random.default_rng(0), iterations=it)
    aco = optimisers.ant_colony(_swarm(n), _quadratic, np.random.default_rng(0), budget)
    gd = optimisers.gradient_descent(_swarm(n), _quadratic, budget)
    assert ff.evaluations == aco.evaluations == budget
    assert budget - 4 < gd.evaluations <= budget


# --- motion models --------------------------------------------------------------------------

@pytest.mark.parametrize("u", [[0.3, 0.05, 0.2], [-0.2, 0.01, -0.1], [0.0, 0.0, 0.4]])
def test_zero_noise_reproduces_odometry(u):
    poses = np.array([[1.0, 2.0, 0.5], [-1.0, 0.0, -2.0]])
    out = motion.sample_odometry(poses, np.array(u), (0, 0, 0, 0), np.random.default_rng(0))
    np.testing.assert_allclose(out, se2.compose(poses, np.array(u)), atol=1e-12)


def test_odometry_sampling_matches_the_model_moments():
    u, alphas = np.array([0.4, 0.1, 0.3]), (0.1, 0.05, 0.08, 0.02)
    start = np.array([0.5, -0.5, 1.0])
    out = motion.sample_odometry(np.tile(start, (60000, 1)), u, alphas, np.random.default_rng(0))
    parts = motion.decompose(se2.between(start, out))  # rot1, trans, rot2 of each sample
    model = motion.decompose(u)
    np.testing.assert_allclose(parts.mean(axis=0), model, atol=2e-3)
    np.testing.assert_allclose(parts.var(axis=0), motion.variances(model, alphas), rtol=0.03)


def test_odometry_likelihood_peaks_at_the_odometry_and_is_gaussian():
    u, alphas, prev = np.array([0.4, 0.1, 0.3]), (0.1, 0.05, 0.08, 0.02), np.zeros(3)
    at = se2.compose(prev, u)
    near = at + np.array([[0, 0, 0], [0.02, 0, 0], [0, 0.02, 0], [0, 0, 0.02]])
    ll = motion.log_likelihood_odometry(near, prev, u, alphas)
    assert np.argmax(ll) == 0
    var = motion.variances(motion.decompose(u), alphas) + motion.VARIANCE_FLOOR
    assert ll[0] == pytest.approx(-0.5 * np.sum(np.log(2 * np.pi * var)))


def test_three_wheeled_zero_noise_follows_the_arc():
    u = motion.arc_increment(np.array([0.5]), np.array([0.2]), 0.15)[0]
    poses = np.array([[1.0, 1.0, 0.3]])
    out = motion.sample_three_wheeled(poses, u, (0, 0, 0, 0), 0.15, np.random.default_rng(0))
    np.testing.assert_allclose(out, se2.compose(poses, u), atol=1e-9)
    assert u[2] == pytest.approx(0.5 * np.sin(0.2) / 0.15)  # gamma = ds / r, r = d / sin(a)


# --- copy-on-write maps and the likelihood ---------------------------------------------------

def _scan(n=90, radius=2.0):
    a = np.linspace(-np.pi / 2, np.pi / 2, n)
    return np.column_stack([radius * np.cos(a), radius * np.sin(a)]), np.ones(n, bool)


def test_tile_maps_match_the_toolkit_log_odds_grid():
    local, hit = _scan()
    hit[::7] = False
    poses = np.array([[0.31, -0.42, 0.3], [1.1, 0.2, 1.2]])
    maps = TileMaps(1, 0.05, tile_size=16)
    for p in poses:
        maps.integrate(p[None], local, hit)
    mine = maps.grid(0)
    beams = Beams(local=np.broadcast_to(local, (2,) + local.shape).copy(),
                  hit=np.broadcast_to(hit, (2, len(hit))).copy())
    ref = log_odds_grid(poses, beams, resolution=0.05)
    (r0, c0), (h, w) = ref.spec.offset, ref.spec.shape
    (m0, n0) = mine.spec.offset
    np.testing.assert_array_equal(mine.log_odds[r0 - m0:r0 - m0 + h, c0 - n0:c0 - n0 + w],
                                  ref.log_odds)
    assert np.count_nonzero(mine.log_odds) == np.count_nonzero(ref.log_odds)


def test_diagonal_long_beams_stay_inside_the_tile_table():
    # A 45-degree beam from a 45-degree heading points along world y with its full range,
    # more than its robot-frame x or y (14.1 m) plus the table margin: it once wrote past the
    # table (a segfault on fhw).
    r = 20.0
    local = np.array([[r / np.sqrt(2), r / np.sqrt(2)]])
    maps = TileMaps(1, 0.05, tile_size=16)
    maps.integrate(np.array([[0.0, 0.0, np.pi / 4]]), local, np.ones(1, bool))
    grid = maps.grid(0)
    (x0, y0), res = grid.spec.origin, grid.spec.resolution
    row, col = int(np.floor((r - 0.01 - y0) / res)), int(np.floor((-0.01 - x0) / res))
    assert grid.log_odds[row - 1:row + 2, col - 1:col + 2].max() == np.float32(0.85)


def test_particles_integrated_together_equal_each_integrated_alone():
    # One call writes all particles' scans in parallel after making their tiles private;
    # each map, its mean hit points and its tile count must be what the particle's scans
    # alone give, whatever the particles shared before.
    local, hit = _scan()
    hit[::5] = False
    rng = np.random.default_rng(4)
    first = np.zeros((1, 3))
    together = TileMaps(5, 0.05, tile_size=16, hit_means=True, capacity=4)
    together.integrate(np.zeros((5, 3)), local, hit, only=0)
    together.resample(np.zeros(5, int))  # all five share particle 0's tiles
    steps = [rng.normal(0, [1.5, 1.5, 1.0], (5, 3)) for _ in range(3)]
    for poses in steps:
        together.integrate(poses, local, hit)
    for i in range(5):
        alone = TileMaps(1, 0.05, tile_size=16, hit_means=True)
        alone.integrate(first, local, hit)
        for poses in steps:
            alone.integrate(poses[i:i + 1], local, hit)
        mine, ref = together.grid(i), alone.grid(0)
        (r0, c0), (h, w) = ref.spec.offset, ref.spec.shape
        (m0, n0) = mine.spec.offset
        np.testing.assert_array_equal(mine.log_odds[r0 - m0:r0 - m0 + h, c0 - n0:c0 - n0 + w],
                                      ref.log_odds)
        assert np.count_nonzero(mine.log_odds) == np.count_nonzero(ref.log_odds)
        assert np.count_nonzero(together.tables[i] >= 0) == alone.referenced_tiles()
        box = (np.array([-30.0, -30.0]), 30.0)
        np.testing.assert_array_equal(together.occupied_points(i, *box),
                                      alone.occupied_points(0, *box))


def test_copy_on_write_leaves_other_particles_unchanged():
    local, hit = _scan()
    maps = TileMaps(4, 0.05, tile_size=32)
    maps.integrate(np.zeros((4, 3)), local, hit, only=0)
    maps.resample(np.zeros(4, int))
    one_map = maps.distinct_tiles()
    assert maps.referenced_tiles() == 4 * one_map
    before = [maps.grid(i).log_odds.copy() for i in range(4)]
    maps.integrate(np.array([[0.5, 0.3, 0.4]] * 4), local, hit, only=2)
    for i in (0, 1, 3):
        np.testing.assert_array_equal(maps.grid(i).log_odds, before[i])
    assert not np.array_equal(maps.grid(2).log_odds, before[2])
    assert one_map < maps.distinct_tiles() <= 2 * one_map + 4


def _sharing_pair(writer=0, writes=1, tile_size=16):
    """Two particles with cell means, after particle ``writer`` mapped :func:`_scan` from the
    origin ``writes`` times and both then took particle 0's map; with the scan."""
    local, hit = _scan()
    maps = TileMaps(2, 0.05, tile_size=tile_size, hit_means=True)
    for _ in range(writes):
        maps.integrate(np.zeros((2, 3)), local, hit, only=writer)
    maps.resample(np.zeros(2, int))
    return maps, local, hit


def test_copy_on_write_copies_the_hit_means():
    maps, _, _ = _sharing_pair(writes=2)  # the first write fills slots a copy could reuse
    # A free beam up to just short of the wall copies the wall's tile for particle 1
    # without changing any occupied cell or mean there.
    maps.integrate(np.zeros((2, 3)), np.array([[1.9, 0.01]]), np.zeros(1, bool), only=1)
    assert maps.distinct_tiles() > maps.referenced_tiles() // 2
    box = (np.zeros(2), 3.0)
    np.testing.assert_array_equal(maps.occupied_points(1, *box), maps.occupied_points(0, *box))


def test_free_space_copies_log_odds_tiles_and_hits_copy_mean_tiles():
    maps, local, hit = _sharing_pair()
    cells, hits = maps.cells.distinct(), maps.hits.distinct()
    assert 0 < hits < cells
    maps.integrate(np.zeros((2, 3)), local, np.zeros(len(local), bool), only=1)  # no hits
    assert maps.cells.distinct() == 2 * cells and maps.hits.distinct() == hits
    maps.integrate(np.zeros((2, 3)), local, hit, only=1)
    assert maps.hits.distinct() == 2 * hits
    assert maps.held_bytes() == 2 * cells * (16 * 16 * 4 + 16 * 4) + 2 * hits * 16 * 16 * 6
    assert maps.unshared_bytes() == maps.held_bytes()  # nothing is shared any more


def test_reused_slots_start_from_zero():
    maps, local, hit = _sharing_pair(writer=1)  # particle 1's tiles are free again, taken first
    maps.integrate(np.zeros((2, 3)), local, hit, only=0)
    fresh = TileMaps(1, 0.05, tile_size=16, hit_means=True)
    fresh.integrate(np.zeros((1, 3)), local, hit)
    assert maps.grid(0).log_odds.sum() == pytest.approx(fresh.grid(0).log_odds.sum(), rel=1e-6)
    box = (np.zeros(2), 3.0)
    np.testing.assert_array_equal(maps.occupied_points(0, *box), fresh.occupied_points(0, *box))


def test_writing_a_shared_tile_is_flagged_and_leaves_it_unchanged():
    from backends.rbpf import maps as tile_maps
    maps, local, hit = _sharing_pair(tile_size=32)  # both particles share every tile
    pool, means = maps.pool.copy(), maps.means.copy()
    unowned = np.zeros(2, np.bool_)
    lx, ly = np.ascontiguousarray(local[:, 0]), np.ascontiguousarray(local[:, 1])
    cells, hits = maps.cells, maps.hits
    tile_maps.write_scan_kernel(cells.data, cells.occupancy, cells.refcount, cells.tables,
                                hits.data, hits.refcount, hits.tables, True, maps.tile_row0,
                                maps.tile_col0, maps.bits, 0, 1, np.zeros((2, 3)), lx, ly, hit,
                                1.0 / 0.05, tile_maps._RECIP, 0.85, -0.1, -5.0, 5.0, unowned)
    assert unowned.tolist() == [True, False]
    np.testing.assert_array_equal(maps.pool, pool)
    np.testing.assert_array_equal(maps.means, means)


@pytest.mark.parametrize("tile_size", [16, 32, 64])
def test_occupancy_bits_follow_the_log_odds(tile_size):
    # The likelihood reads packed occupancy bits, not the log-odds: after hits, free rays
    # that turn walls free again, resampling, copies into reused slots and a pool that
    # grows, every slot's bits must be its log-odds > 0.
    local, hit = _scan()
    through = local * 1.5  # free rays past the wall
    maps = TileMaps(4, 0.05, tile_size=tile_size, hit_means=True, capacity=4)
    rng = np.random.default_rng(7)

    def check():
        cells = maps.cells
        slots = np.flatnonzero(cells.refcount)
        bits = (cells.occupancy[slots][:, :, None].astype(np.int64)
                >> np.arange(tile_size)) & 1
        np.testing.assert_array_equal(bits == 1, cells.data[slots] > 0)

    maps.integrate(np.zeros((4, 3)), local, hit)
    check()
    maps.cells.grow(8)
    check()
    before = maps.grid(0)
    for step in range(12):
        maps.integrate(rng.normal(0, 0.02, (4, 3)), through, np.zeros(len(local), bool))
        if step % 3 == 2:
            maps.resample(rng.integers(0, 4, 4))
        check()
    after = maps.grid(0)
    (r0, c0), (h, w) = before.spec.offset, before.spec.shape
    (m0, n0) = after.spec.offset
    walls = before.log_odds > 0
    assert walls.sum() > 50  # the free rays turned walls free again
    assert np.all(after.log_odds[r0 - m0:r0 - m0 + h, c0 - n0:c0 - n0 + w][walls] < 0)
    maps.integrate(rng.normal(0, 0.5, (4, 3)), local, hit)
    check()


@pytest.mark.parametrize("kernel", [1, 2])
def test_likelihood_is_the_beam_model_on_the_log_odds(kernel):
    # Brute force on the dense grid: each end point's squared distance to the nearest
    # occupied cell centre of the (2 k + 1)² window round its cell, capped at d_null². Tiles
    # of 16 cells put many windows across a tile edge (the kernel's slower path).
    local, hit = _room()
    maps = TileMaps(2, 0.05, tile_size=16)
    maps.integrate(np.array([[0.0, 0.0, 0.0], [0.07, -0.04, 0.05]]), local, hit)
    model = ScanModel(local, maps, sigma=0.075, kernel=kernel, unmatched_d2=0.5)
    rng = np.random.default_rng(5)
    poses = rng.normal(0, [0.06, 0.06, 0.04], (12, 3))
    owners = np.arange(12) % 2
    ll, matched = model.log_likelihood(poses, owners)
    for pose, owner, got, got_matched in zip(poses, owners, ll, matched):
        grid = maps.grid(owner)
        rows, cols = np.nonzero(grid.log_odds > 0)
        res, (x0, y0) = grid.spec.resolution, grid.spec.origin
        world = np.column_stack([cols, rows]) + np.floor(np.array([x0, y0]) / res + 0.5)
        centres = (world + 0.5) * res
        c, s = np.cos(pose[2]), np.sin(pose[2])
        ends = local @ np.array([[c, s], [-s, c]]) + pose[:2]
        inside = np.all(np.abs(world[None] - np.floor(ends / res)[:, None]) <= kernel, axis=2)
        d2 = np.where(inside, ((ends[:, None] - centres[None]) ** 2).sum(axis=2), np.inf)
        nearest = d2.min(axis=1)
        assert -got * 2 * 0.075**2 == pytest.approx(np.minimum(nearest, 0.5).sum(), rel=1e-9)
        assert got_matched == np.count_nonzero(nearest < 0.5)


def _room(n=180, half=2.013):
    """A scan of a square room (half-width ``half``) from its centre, 270 degrees."""
    a = np.linspace(-0.75 * np.pi, 0.75 * np.pi, n)
    r = half / np.maximum(np.abs(np.cos(a)), np.abs(np.sin(a)))
    return np.column_stack([r * np.cos(a), r * np.sin(a)]), np.ones(n, bool)


def _room_model() -> ScanModel:
    """The room scan mapped three times from the origin by one particle, as a ScanModel."""
    local, hit = _room()
    maps = TileMaps(1, 0.05)
    for _ in range(3):
        maps.integrate(np.zeros((1, 3)), local, hit)
    return ScanModel(local, maps, sigma=0.075, kernel=1)


def test_scan_likelihood_prefers_the_true_pose():
    model = _room_model()
    cand = np.array([[0, 0, 0], [0.06, 0, 0], [0, 0.06, 0], [0, 0, 0.05]], float)
    ll, matched = model.log_likelihood(cand, np.zeros(4, int))
    assert np.argmax(ll) == 0 and matched[0] >= 0.9 * len(model)
    pose, _, _ = model.hill_climb(np.array([[0.04, -0.03, 0.03]]), 0.05, 0.05, 5)
    np.testing.assert_allclose(pose[0], 0.0, atol=0.02)
    assert model.overlap(np.zeros(3), 0, 10) < model.overlap(cand[1], 0, 10)


def test_overlap_is_the_capped_nearest_occupied_cell_distance():
    model = _room_model()
    grid = model.maps.grid(0)
    rows, cols = np.nonzero(grid.log_odds > 0)
    res, (x0, y0) = grid.spec.resolution, grid.spec.origin
    centres = np.column_stack([x0 + (cols + 0.5) * res, y0 + (rows + 0.5) * res])
    points = np.column_stack([model.bx, model.by])
    rng = np.random.default_rng(3)
    for pose, radius in zip(rng.normal(0, [0.2, 0.2, 0.1], (6, 3)), (1, 2, 3, 5, 10, 10)):
        c, s = np.cos(pose[2]), np.sin(pose[2])
        ends = points @ np.array([[c, s], [-s, c]]) + pose[:2]
        # Brute force: every occupied cell of the (2 radius + 1)² window round the end cell.
        cells = np.floor(ends / res).astype(int)
        world = np.floor(centres / res).astype(int)
        inside = np.all(np.abs(world[None] - cells[:, None]) <= radius, axis=2)
        d2 = np.where(inside, ((ends[:, None] - centres[None]) ** 2).sum(axis=2), np.inf)
        expected = np.sqrt(np.minimum(d2.min(axis=1), (radius * res) ** 2)).sum()
        assert model.overlap(pose, 0, radius) == pytest.approx(expected, rel=1e-9)


def test_occupied_points_are_the_occupied_cell_centres_in_the_box():
    local, hit = _room()
    maps = TileMaps(2, 0.05, tile_size=16, hit_means=False)
    maps.integrate(np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0]]), local, hit, only=0)
    pts = maps.occupied_points(0, np.array([0.5, 0.0]), 1.8)
    g = maps.grid(0)
    rows, cols = np.nonzero(g.log_odds > 0)
    x0, y0 = g.spec.origin
    cx, cy = x0 + (cols + 0.5) * 0.05, y0 + (rows + 0.5) * 0.05
    inside = (np.abs(cx - 0.5) <= 1.8) & (np.abs(cy) <= 1.8)
    assert inside.sum() > 20 and (~inside).sum() > 20
    np.testing.assert_allclose(np.sort(pts[:, 0] + 10 * pts[:, 1]),
                               np.sort(cx[inside] + 10 * cy[inside]), atol=1e-9)
    assert len(maps.occupied_points(1, np.zeros(2), 5.0)) == 0  # particle 1: nothing mapped


def test_cells_keep_the_mean_of_their_hits():
    # Two hits in one cell, and the cell's mean is their average, not its centre; a later
    # copy-on-write keeps it for the sharing particle.
    hits = np.array([[1.012, 0.013], [1.031, 0.041]])
    maps = TileMaps(2, 0.05, tile_size=16, hit_means=True)
    for h in hits:
        maps.integrate(np.zeros((2, 3)), h[None], np.ones(1, bool), only=0)
    maps.resample(np.array([0, 0]))
    maps.integrate(np.zeros((2, 3)), np.array([[0.5, 0.5]]), np.ones(1, bool), only=1)
    with pytest.raises(ValueError, match="1 poses for 2 particles"):
        maps.integrate(np.zeros((1, 3)), hits, np.ones(2, bool), only=1)
    for i in (0, 1):
        pts = maps.occupied_points(i, np.array([1.0, 0.0]), 0.2)
        np.testing.assert_allclose(pts, [hits.mean(axis=0)], atol=1e-5)
    d2 = ScanModel(np.array([[1.0215, 0.027]]), maps, 0.05, 1).log_likelihood(
        np.zeros((1, 3)), np.array([0]))[0]
    assert d2[0] > -1e-6  # the end point at the mean: distance 0


def test_parallel_and_serial_scores_agree():
    from backends.rbpf import likelihood
    local, hit = _room()
    maps = TileMaps(3, 0.05)
    maps.integrate(np.array([[0, 0, 0], [0.05, 0, 0.02], [0, 0.04, -0.03]], float), local, hit)
    model = ScanModel(local, maps, sigma=0.075, kernel=1)
    rng = np.random.default_rng(0)
    poses = rng.normal(0, 0.05, (likelihood.PARALLEL_MIN_POSES + 5, 3))
    owners = rng.integers(0, 3, len(poses))
    ll, matched = model.log_likelihood(poses, owners)
    one = [model.log_likelihood(poses[i:i + 1], owners[i:i + 1]) for i in range(len(poses))]
    np.testing.assert_array_equal(ll, np.concatenate([o[0] for o in one]))
    np.testing.assert_array_equal(matched, np.concatenate([o[1] for o in one]))


def test_hill_climb_prior_pulls_toward_the_centre():
    model = _room_model()
    start = np.array([[0.04, -0.03, 0.03]])
    plain, ll0, _ = model.hill_climb(start, 0.05, 0.05, 5)
    weak, _, _ = model.hill_climb(start, 0.05, 0.05, 5, centres=start,
                                  prior_variance=np.full(3, 1e6))
    np.testing.assert_allclose(weak, plain, atol=1e-12)  # a flat prior changes nothing
    centre = np.array([[0.3, 0.2, 0.1]])
    strong, ll, _ = model.hill_climb(start, 0.05, 0.05, 5, centres=centre,
                                     prior_variance=np.full(3, 1e-8))
    np.testing.assert_allclose(strong, centre, atol=0.01)
    np.testing.assert_allclose(ll, model.log_likelihood(strong, np.zeros(1, int))[0])


def _optimize(model: ScanModel, start: np.ndarray, step_xy: float, step_theta: float,
              refinements: int) -> tuple[np.ndarray, int]:
    """gmapping's ScanMatcher::optimize, transcribed: poll the six moves of the current step,
    take the best that improves (ties: the first from the last successful move), else halve
    the steps; stop after ``refinements`` halvings without improvement. The pose and the
    number of moves made."""
    null = model.climb_null_d2(model.kernel)

    def cost(pose):
        ll, _, score = model.scores(pose[None], np.zeros(1, int), null)
        return -score[0] if model.score_mode == 1 else -ll[0] / model.inv_2s2

    moves = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    pose, best, sxy, st, done, last = start.copy(), cost(start), step_xy, step_theta, 0, 0
    made = 0
    while done <= refinements:
        pick = None
        for i in range(6):
            d = (last + i) % 6
            cand = pose + moves[d] * [sxy, sxy, st]
            c = cost(cand)
            if c < best:
                pick, best, last = cand, c, d
        if pick is None:
            sxy, st, done = sxy / 2, st / 2, done + 1
        else:
            pose, made = pick, made + 1
    return pose, made


@pytest.mark.parametrize("match_score", ["distance", "gmapping"])
def test_hill_climb_is_gmappings_optimize(match_score):
    local, hit = _room()
    maps = TileMaps(1, 0.05)
    for _ in range(3):
        maps.integrate(np.zeros((1, 3)), local, hit)
    model = ScanModel(local, maps, 0.075, 1, match_score=match_score, poll_best=True)
    for start in ([0.04, -0.03, 0.03], [-0.07, 0.02, -0.04]):
        start = np.array(start)
        model.match_evaluations = 0
        climbed, _, _ = model.hill_climb(start[None], 0.05, 0.05, 5)
        expected, moves = _optimize(model, start, 0.05, 0.05, 5)
        np.testing.assert_allclose(climbed[0], expected, atol=1e-12)
        # Six moves per round, less the move back after a move (it is not scored again).
        assert moves > 0
        assert model.match_evaluations == 1 + 6 * (5 + 1) + 5 * moves
    # Stopping at the first improvement costs fewer evaluations.
    first = ScanModel(local, maps, 0.075, 1, match_score=match_score, poll_best=False)
    for m in (model, first):
        m.match_evaluations = 0
        m.hill_climb(np.array([[0.04, -0.03, 0.03]]), 0.05, 0.05, 5)
    assert first.match_evaluations < model.match_evaluations


def test_scan_bound_cuts_only_moves_that_cannot_be_taken():
    from backends.rbpf.likelihood import _scan_bound
    rng = np.random.default_rng(0)
    ncost = np.concatenate([rng.uniform(0.0, 10.0, 20000), [1.0, 0.3]])
    penalty = np.concatenate([ncost[:-2] * 10.0 ** rng.uniform(-18, 0, 20000), [0.0, 0.1]])
    rounded_low = 0
    for c, p in zip(ncost, penalty):
        b = _scan_bound(c, p)
        assert b + p >= c  # a scan cost >= b cannot make the move
        assert b - (c - p) <= 4 * np.spacing(c)  # and b is not looser than rounding
        rounded_low += (c - p) + p < c
    assert rounded_low > 0  # the cases where c - p alone would be unsafe occurred


def test_unmatched_beams_cost_unmatched_d2():
    local, hit = _room()
    maps = TileMaps(1, 0.05)
    maps.integrate(np.zeros((1, 3)), local[:90], hit[:90])  # half the room mapped
    window = 2 * (1.5 * 0.05) ** 2
    gmapping = ScanModel(local, maps, 0.075, 1, unmatched_d2=0.5)
    truncated = ScanModel(local, maps, 0.075, 1, unmatched_d2=None)
    poses = np.array([[0.0, 0.0, 0.0], [0.01, -0.02, 0.01]])
    ll_g, matched, _ = gmapping.scores(poses, np.zeros(2, int))
    ll_t, matched_t = truncated.log_likelihood(poses, np.zeros(2, int))
    np.testing.assert_array_equal(matched, matched_t)
    assert 80 <= matched[0] <= 95
    unmatched = len(local) - matched
    np.testing.assert_allclose(ll_g - ll_t, -(0.5 - window) * unmatched / (2 * 0.075**2))


def test_free_check_skips_cells_behind_occupied_ones():
    maps = TileMaps(1, 0.05, hit_means=True)
    one = np.ones(1, bool)
    maps.integrate(np.zeros((1, 3)), np.array([[1.012, 0.012]]), one)  # cell 20 occupied
    maps.integrate(np.zeros((1, 3)), np.array([[0.962, 0.012]]), one)  # and cell 19 before it
    beam = np.array([[1.012, 0.012]])
    plain = ScanModel(beam, maps, 0.075, 1, unmatched_d2=0.5)
    checked = ScanModel(beam, maps, 0.075, 1, unmatched_d2=0.5, free_check=True)
    d2 = [-m.log_likelihood(np.zeros((1, 3)), np.zeros(1, int))[0][0] * 2 * 0.075**2
          for m in (plain, checked)]
    assert d2[0] == pytest.approx(0.0, abs=1e-6)  # its own cell
    assert d2[1] == pytest.approx(0.05**2, rel=1e-3)  # cell 20 has an occupied cell behind it
    # Seen from above, cell 20's cell back along the beam was never traversed: unknown is
    # not occupied, so the cell counts.
    from_above = ScanModel(np.array([[1.0, 0.0]]), maps, 0.075, 1, unmatched_d2=0.5,
                           free_check=True)
    ll, matched = from_above.log_likelihood(np.array([[1.012, 1.012, -np.pi / 2]]),
                                            np.zeros(1, int))
    assert matched[0] == 1 and -ll[0] * 2 * 0.075**2 == pytest.approx(0.0, abs=1e-6)


def test_motion_prior_needs_the_distance_score():
    from pydantic import ValidationError
    RbpfConfig(match_prior=True, match_score="distance")
    with pytest.raises(ValidationError, match="match_prior"):
        RbpfConfig(match_prior=True, match_score="gmapping")


def test_fuse_correction_keeps_what_the_scan_constrains():
    from backends.rbpf.filter import fuse_correction, odometry_covariance
    inc, alphas = np.array([1.0, 0.0, 0.0]), (0.05, 0.01, 0.02, 0.005)
    c = np.array([0.2, 0.1, 0.15])
    tight = fuse_correction(c, np.eye(3) * 1e-9, 0.0, inc, alphas)
    np.testing.assert_allclose(tight, c, rtol=1e-5)
    loose = fuse_correction(c, np.eye(3) * 1e6, 0.0, inc, alphas)
    np.testing.assert_allclose(loose, 0.0, atol=1e-6)
    # a corridor along world y, robot heading +90 deg: robot x is unconstrained
    corridor = np.diag([1e-9, 1e6, 1e-9])
    fused = fuse_correction(c, corridor, np.pi / 2, inc, alphas)
    np.testing.assert_allclose(fused, [0.0, 0.1, 0.15], atol=1e-5)
    prior = odometry_covariance(inc, alphas)
    assert prior[0, 0] == pytest.approx(0.02 + motion.VARIANCE_FLOOR[0])


def _room_filter(config):
    """A filter whose particles all sit at the origin of a room mapped three times, and the
    room's points (a wall inside it breaks the symmetry)."""
    from backends.rbpf.filter import ParticleFilter
    room, _ = _room(n=270)
    wall = np.column_stack([np.linspace(0.5, 1.5, 40), np.full(40, 1.0)])
    world = np.vstack([room, wall])
    pf = ParticleFilter(config, np.zeros(3), np.random.default_rng(0))
    for _ in range(3):
        pf.maps.integrate(pf.poses, world, np.ones(len(world), bool))
    return pf, world


def _scan_model_at(pf, world, pose):
    """The scan model of ``world`` seen from ``pose``, against ``pf``'s maps."""
    return ScanModel(se2.transform_points(se2.inverse(pose), world), pf.maps, pf.config.sigma,
                     pf.config.kernel)


def test_correlative_correction_recovers_a_large_odometry_error():
    from backends.rbpf.config import RbpfConfig
    pf, world = _room_filter(RbpfConfig(particles=4))
    odometry = np.array([0.5, 0.0, 0.0])
    error = np.array([0.1, 0.0, 0.2])  # 10 cm and 11 degrees: outside the hill climber's basin
    model = _scan_model_at(pf, world, se2.compose(odometry, error))
    correction = pf.correlative_correction(model, odometry)
    np.testing.assert_allclose(correction, error, atol=0.02)


@pytest.mark.parametrize("error, gross", [((0.3, 0.0, 0.25), True), ((0.02, 0.0, 0.01), False)])
def test_gated_seed_in_the_proposal_applies_and_counts_only_gross_corrections(error, gross):
    pf, world = _room_filter(RbpfConfig(particles=4, seed_search="gated"))
    odometry = np.array([0.5, 0.0, 0.0])
    truth = se2.compose(odometry, np.array(error))
    model = _scan_model_at(pf, world, truth)
    n = pf.config.particles
    start = np.tile(odometry, (n, 1))
    poses, _, matched = pf.improved_proposal(model, start, odometry)
    assert pf.gated_corrections == int(gross)
    assert matched.all()
    np.testing.assert_allclose(poses, np.tile(truth, (n, 1)), atol=0.05)


def test_gated_seed_applies_only_gross_corrections():
    from backends.rbpf.filter import ParticleFilter, odometry_covariance
    pf = ParticleFilter(RbpfConfig(particles=2, seed_search="gated"), np.zeros(3),
                        np.random.default_rng(0))
    inc = np.array([0.5, 0.0, 0.0])
    sigma = np.sqrt(np.diag(odometry_covariance(inc, pf.alphas)))
    assert not pf._gross(np.array([3.0, 0.0, 0.0]) * sigma, inc)  # 9 < 16.3
    assert pf._gross(np.array([3.0, 3.0, 0.0]) * sigma, inc)  # 18 > 16.3
    assert pf._gross(np.array([-0.6, 0.0, 0.0]), inc)  # backing up where odometry went on
    assert pf.gated_corrections == 0  # counted where the proposal applies one, not here


@pytest.mark.parametrize("motion_in_weight", [True, False])
def test_proposal_weight_with_and_without_the_motion_model(motion_in_weight):
    from backends.rbpf.filter import _GRID, ParticleFilter, scan_model
    local, hit = _room()
    config = RbpfConfig(particles=2, motion_in_weight=motion_in_weight)
    pf = ParticleFilter(config, np.zeros(3), np.random.default_rng(0))
    for _ in range(3):
        pf.maps.integrate(pf.poses, local, hit)
    pf.poses[1] = [-0.3, 0.0, 0.0]  # same map, but odometry from 0.3 m further back
    model = scan_model(local, pf.maps, config)
    start = np.tile([0.02, -0.01, 0.01], (2, 1))  # both climbs run the same course
    _, log_eta, ok = pf.improved_proposal(model, start, np.zeros(3))
    assert ok.all()
    if motion_in_weight:  # tau_j carries p(x_j | x', u): particle 1 predicted 0.3 m off
        assert log_eta[1] < log_eta[0] - 10
        return
    climbed, _, _ = model.hill_climb(start[:1], config.match_step_xy, config.match_step_theta,
                                     config.match_refinements)
    spacing = np.array([config.sample_range_xy, config.sample_range_xy,
                        config.sample_range_theta])
    ll, _ = model.log_likelihood(climbed + _GRID * spacing, np.zeros(27, int))
    expected = np.log(np.exp(ll - ll.max()).sum()) + ll.max() + np.log(np.prod(spacing))
    np.testing.assert_allclose(log_eta, expected, rtol=1e-12)  # the scan likelihood alone


def test_weight_gain_is_gmappings_normalisation():
    # gmapping: exp((1 / (ogain N)) (l - l_max)) with l = -sum d² / lsigma; ours is
    # -sum d² / (2 sigma²), so the factor is 2 sigma / (ogain N).
    config = RbpfConfig(particles=30, sigma=0.075, observation_gain=3.0)
    assert weight_gain(config) == pytest.approx(0.15 / 90)
    d2 = np.array([0.0, 0.01, 0.02])
    ours = -d2 / (2 * 0.075**2) * weight_gain(config)
    gmapping = -d2 / 0.075 / (3.0 * 30)
    np.testing.assert_allclose(ours, gmapping)
    assert weight_gain(RbpfConfig(observation_gain=None)) == 1.0
    assert weight_gain(RbpfConfig(proposal="odometry")) == 1.0  # plain SIR: untempered


def test_lineage_follows_the_recorded_ancestors_back():
    history = [np.array([[0.0, 0, 0], [1.0, 0, 0]]),
               np.array([[2.0, 0, 0], [3.0, 0, 0]]),
               np.array([[4.0, 0, 0], [5.0, 0, 0]])]
    parents = [np.arange(2), np.array([1, 1]), np.array([0, 0])]  # both from 1, then from 0
    np.testing.assert_array_equal(resampling.lineage(history, parents, 1)[:, 0], [1, 2, 5])
    np.testing.assert_array_equal(resampling.lineage(history, parents, 0)[:, 0], [1, 2, 4])
