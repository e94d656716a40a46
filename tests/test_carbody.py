"""Free–free beam modes against the frequency equation, tabulated roots and quadrature."""

import numpy as np
import pytest
from scipy.integrate import quad

from railvti.carbody import CarBody, free_free_roots, mode_shape

# reference-data.md s.2.1 (brentq roots, agreeing with the classic values)
TABLE = [4.73004074, 7.85320462, 10.99560784, 14.13716549, 17.27875966, 20.42035225, 23.56194490]
SIGMA = [0.98250221, 1.00077731, 0.99996645, 1.00000145]


def test_roots_satisfy_frequency_equation_and_table():
    r = free_free_roots(10)
    np.testing.assert_allclose(r[:7], TABLE, atol=5e-9)
    # the frequency equation itself, in its bounded form cos x - 1/cosh x = 0
    np.testing.assert_allclose(np.cos(r) - 1 / np.cosh(r), 0, atol=1e-14)
    # for n >= 5 the root equals (2n+1) pi/2 to better than 1e-7
    n = np.arange(5, 11)
    assert np.all(np.abs(r[4:] - (2 * n + 1) * np.pi / 2) < 1e-7)


def test_omega_formula():
    L, m, EI = 24.5, 19000.0, 1.2e9
    cb = CarBody(m, m * L**2 / 12, L, EI, (0.0,) * 10)
    expected = np.array(TABLE[:7] + [(2 * k + 1) * np.pi / 2 for k in (8, 9, 10)]) ** 2 / L**2 * np.sqrt(EI / (m / L))
    np.testing.assert_allclose(cb.omega, expected, rtol=1e-8)


def _classic(x, bl, L):
    """Textbook mode shape, fine for small beta L (used as an independent check for n <= 4)."""
    b = bl / L
    s = (np.cosh(bl) - np.cos(bl)) / (np.sinh(bl) - np.sin(bl))
    return np.cosh(b * x) + np.cos(b * x) - s * (np.sinh(b * x) + np.sin(b * x)), s


def test_shape_matches_textbook_form_and_table():
    L = 24.5
    x = np.linspace(0, L, 101)
    Y = mode_shape(x, L, 4)
    for n in range(4):
        ref, s = _classic(x, TABLE[n], L)
        assert s == pytest.approx(SIGMA[n], abs=1e-8)
        np.testing.assert_allclose(Y[:, n], ref, atol=1e-8)
    np.testing.assert_allclose(Y[0], 2, atol=1e-12)
    np.testing.assert_allclose(Y[-1], [2, -2, 2, -2], atol=1e-9)
    np.testing.assert_allclose(mode_shape(L / 2, L, 4), [-1.21564, 0, 1.42238, 0], atol=1e-5)


@pytest.mark.parametrize("n_modes", [10, 40])
def test_normalisation_and_orthogonality_by_quadrature(n_modes):
    # Gauss–Legendre with 600 nodes integrates these (beta L <= 127) to round-off
    L = 24.5
    t, w = np.polynomial.legendre.leggauss(600)
    x, w = L / 2 * (t + 1), L / 2 * w
    Y = mode_shape(x, L, n_modes)
    gram = (Y * w[:, None]).T @ Y / L
    np.testing.assert_allclose(gram, np.eye(n_modes), atol=1e-8)
    assert np.abs(w @ Y).max() / L < 1e-8
    assert np.abs((w * (x - L / 2)) @ Y).max() / L**2 < 1e-8
    # an adaptive quadrature of the first mode agrees
    assert quad(lambda s: mode_shape(s, L, 1)[0] ** 2, 0, L)[0] == pytest.approx(L, rel=1e-10)


def test_high_modes_are_finite_and_accurate():
    L = 10.0
    x = np.linspace(0, L, 2001)
    Y = mode_shape(x, L, 60)
    assert np.all(np.isfinite(Y))
    # the ends of every free–free mode are +-2; inside, |Y| stays bounded near sqrt(2) + small
    np.testing.assert_allclose(np.abs(Y[0]), 2, atol=1e-9)
    np.testing.assert_allclose(np.abs(Y[-1]), 2, atol=1e-9)
    assert np.abs(Y).max() < 2 + 1e-9
    # away from the ends a high mode is cos(bx) - sin(bx) + exponentially small terms
    bl = free_free_roots(60)[-1]
    mid = (x > 2) & (x < 8)
    asym = np.cos(bl / L * x[mid]) - np.sin(bl / L * x[mid])
    np.testing.assert_allclose(Y[mid, -1], asym, atol=1e-8)


def test_derivatives_by_finite_differences():
    L = 20.0
    x = np.linspace(1, 19, 7)
    h = 1e-5
    for d in range(3):
        fd = (mode_shape(x + h, L, 8, d) - mode_shape(x - h, L, 8, d)) / (2 * h)
        np.testing.assert_allclose(mode_shape(x, L, 8, d + 1), fd, rtol=1e-5, atol=1e-6 * (8 * 5 / L) ** (d + 1))
    # free ends: zero moment and shear
    np.testing.assert_allclose(mode_shape([0.0, L], L, 8, 2), 0, atol=1e-9)
    np.testing.assert_allclose(mode_shape([0.0, L], L, 8, 3), 0, atol=1e-9)


def test_generalised_matrices():
    cb = CarBody(19000.0, 9.5e5, 24.5, 1.2e9, (0.02, 0.03))
    M, C, K = cb.matrices()
    np.testing.assert_allclose(np.diag(M), [19000, 9.5e5, 19000, 19000])
    np.testing.assert_allclose(np.diag(K)[2:], 19000 * cb.omega**2)
    np.testing.assert_allclose(np.diag(C)[2:], 2 * np.array([0.02, 0.03]) * cb.omega * 19000)
    np.testing.assert_allclose(cb.gravity_load(9.81), [19000 * 9.81, 0, 0, 0])
    phi = cb.shape(20.0)
    assert phi[0] == 1 and phi[1] == pytest.approx(20 - 12.25)
