"""The motion a controller runs between points: exact polynomials, derivatives, jumps."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from optimization.export.executed import Interpolated


def _points(seed, n=7, dof=2):
    rng = np.random.default_rng(seed)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.4, n - 1))])
    return t, rng.normal(size=(n, dof)), rng.normal(size=(n, dof)), rng.normal(size=(n, dof))


@given(st.integers(0, 10_000), st.sampled_from([1, 3, 5]))
def test_it_matches_what_each_point_carries(seed, degree):
    t, q, qd, qdd = _points(seed)
    m = Interpolated.through(t, q, qd, qdd, degree)
    # Each point seen from the segment before it and from the one after.
    for side in (-1e-13, 1e-13):
        at = np.clip(t + side, 0.0, t[-1])
        got = m.evaluate(at)
        np.testing.assert_allclose(got[0], q, atol=1e-9)
        if degree >= 3:
            np.testing.assert_allclose(got[1][1:-1], qd[1:-1], atol=1e-9)
        if degree == 5:
            np.testing.assert_allclose(got[2][1:-1], qdd[1:-1], atol=1e-6)


@given(st.integers(0, 10_000), st.sampled_from([1, 3, 5]))
def test_its_derivatives_are_those_of_its_positions(seed, degree):
    t, q, qd, qdd = _points(seed)
    m = Interpolated.through(t, q, qd, qdd, degree)
    # Inside one segment, away from the points: central differences of each order.
    mid = 0.5 * (t[2] + t[3])
    h = 1e-5
    a, b = m.evaluate(np.array([mid - h, mid + h]))[0:3], m.evaluate(np.array([mid]))
    for order in range(3):
        np.testing.assert_allclose(
            (a[order][1] - a[order][0]) / (2 * h), b[order + 1][0], rtol=1e-5, atol=1e-5
        )


def test_a_quintic_is_reproduced_exactly():
    # Points taken from one polynomial of degree 5 give it back between them.
    c = np.array([0.3, -1.0, 0.5, 2.0, -0.7, 0.1])
    t = np.array([0.0, 0.4, 1.1, 1.5])
    poly = np.polynomial.Polynomial(c)
    d = [poly.deriv(k) for k in range(4)]
    m = Interpolated.through(t, d[0](t)[:, None], d[1](t)[:, None], d[2](t)[:, None], 5)
    s = np.linspace(0.0, 1.5, 301)
    got = m.evaluate(s)
    for k in range(4):
        np.testing.assert_allclose(got[k][:, 0], d[k](s), atol=1e-9)


def test_linear_and_cubic_joins_report_their_jumps():
    t = np.array([0.0, 1.0, 2.0])
    q = np.array([[0.0], [1.0], [1.5]])
    lin = Interpolated.through(t, q, np.zeros_like(q), np.zeros_like(q), 1)
    # From rest to 1 rad/s at t = 0, then to 0.5 at t = 1, then to rest: the largest is 1.
    (jump,) = lin.jumps()
    assert jump.order == 1 and jump.t_s == pytest.approx(0.0) and jump.size == pytest.approx(1.0)
    qd = np.array([[0.0], [1.0], [0.0]])
    cubic = Interpolated.through(t, q, qd, np.zeros_like(q), 3)
    (jump,) = cubic.jumps()
    assert jump.order == 2 and jump.size > 0.1
    quintic = Interpolated.through(t, q, qd, np.zeros_like(q), 5)
    assert quintic.jumps() == []


def test_it_refuses_points_out_of_order():
    with pytest.raises(ValueError, match="increasing"):
        Interpolated.through([0.0, 0.0], np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1)))
    with pytest.raises(ValueError, match="degree"):
        Interpolated.through([0.0, 1.0], np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1)), 4)
