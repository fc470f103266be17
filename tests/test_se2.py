import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from toolkit import se2

finite = st.floats(-50, 50, allow_nan=False)
poses = arrays(float, (5, 3), elements=finite)


def _matrix_compose(a, b):
    m = se2.to_matrix(a) @ se2.to_matrix(b)
    return np.stack([m[..., 0, 2], m[..., 1, 2], np.arctan2(m[..., 1, 0], m[..., 0, 0])], -1)


def _same(a, b):
    np.testing.assert_allclose(a[..., :2], b[..., :2], atol=1e-9)
    np.testing.assert_allclose(se2.wrap_angle(a[..., 2] - b[..., 2]), 0.0, atol=1e-9)


@given(poses, poses)
def test_compose_matches_matrix_product(a, b):
    _same(se2.compose(a, b), _matrix_compose(a, b))


@given(poses)
def test_inverse_gives_identity(a):
    _same(se2.compose(a, se2.inverse(a)), np.zeros_like(a))
    _same(se2.compose(se2.inverse(a), a), np.zeros_like(a))


@given(poses, poses)
def test_between_recovers_b(a, b):
    _same(se2.compose(a, se2.between(a, b)), b)


@settings(max_examples=50)
@given(arrays(float, (20, 3), elements=st.floats(-2, 2)), arrays(float, (3,), elements=finite))
def test_chain_equals_sequential_compose(increments, start):
    expected = [start]
    for u in increments:
        expected.append(se2.compose(expected[-1], u))
    _same(se2.chain(start, increments), np.array(expected))


def test_wrap_angle_range_and_values():
    a = np.linspace(-20, 20, 1001)
    w = se2.wrap_angle(a)
    assert np.all(w >= -np.pi) and np.all(w < np.pi)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    assert se2.wrap_angle(3 * np.pi / 2) == -np.pi / 2


def test_transform_points():
    pose = np.array([1.0, 2.0, np.pi / 2])
    out = se2.transform_points(pose, np.array([[1.0, 0.0]]))
    np.testing.assert_allclose(out, [[1.0, 3.0]], atol=1e-12)


def test_chain_batches_over_leading_axes():
    rng = np.random.default_rng(0)
    inc, start = rng.normal(size=(4, 30, 3)), rng.normal(size=3)
    batch = se2.chain(start, inc)
    assert batch.shape == (4, 31, 3)
    for i in range(4):
        np.testing.assert_allclose(batch[i], se2.chain(start, inc[i]), atol=1e-12)
        np.testing.assert_allclose(batch[i, 1:], se2.compose(batch[i, :-1], inc[i]), atol=1e-9)
