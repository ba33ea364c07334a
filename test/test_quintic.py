"""Tests of trajga_ros.fast.quintic: the controller's quintic, one formula for numpy and numba."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
from trajga_ros.fast.quintic import quintic_terms

finite = st.floats(-5.0, 5.0, allow_nan=False)
spans = st.floats(0.01, 3.0, allow_nan=False)


def evaluate(q0: float, v0: float, a0: float, c: tuple[float, float, float],
             s: float) -> tuple[float, float, float]:
    """Position, velocity, acceleration of the quintic at local time ``s`` (s)."""
    c3, c4, c5 = c
    return (q0 + v0 * s + a0 * s ** 2 / 2 + c3 * s ** 3 + c4 * s ** 4 + c5 * s ** 5,
            v0 + a0 * s + 3 * c3 * s ** 2 + 4 * c4 * s ** 3 + 5 * c5 * s ** 4,
            a0 + 6 * c3 * s + 12 * c4 * s ** 2 + 20 * c5 * s ** 3)


@settings(max_examples=200, deadline=None)
@given(finite, finite, finite, finite, finite, finite, spans)
def test_the_quintic_meets_both_points(q0: float, q1: float, v0: float, v1: float, a0: float,
                                       a1: float, span: float) -> None:
    end = evaluate(q0, v0, a0, quintic_terms(q0, q1, v0, v1, a0, a1, span), span)
    scale = 1.0 + abs(q0) + abs(q1) + abs(v0) + abs(v1) + abs(a0) + abs(a1)
    np.testing.assert_allclose(end, (q1, v1, a1), atol=1e-9 * scale / min(span, 1.0) ** 2)


def test_arrays_broadcast_like_scalars() -> None:
    rng = np.random.default_rng(3)
    args = [rng.normal(size=(4, 2)) for _ in range(6)] + [rng.uniform(0.1, 1.0, size=(4, 1))]
    together = quintic_terms(*args)
    for i in range(4):
        for j in range(2):
            alone = quintic_terms(*(float(a[i, j if a.shape[1] > 1 else 0]) for a in args))
            np.testing.assert_allclose([c[i, j] for c in together], alone, rtol=1e-14)


def test_the_compiled_quintic_is_the_same_formula() -> None:
    import numba
    compiled = numba.njit(quintic_terms)
    rng = np.random.default_rng(4)
    for _ in range(20):
        args = (*rng.normal(size=6), float(rng.uniform(0.05, 2.0)))
        np.testing.assert_allclose(compiled(*args), quintic_terms(*args), rtol=1e-13)
