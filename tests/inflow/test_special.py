"""Special functions: Q̄ against mpmath, P̄ against scipy, coordinates, derivatives."""
import math

import mpmath as mp
import numpy as np
import pytest
from scipy.special import factorial, lpmv

from components.inflow.special import dqbar, ellipsoidal, pbar, qbar


def _qbar_mpmath(n, m, eta):
    with mp.workdps(40):
        zero = mp.legenq(n, m, mp.mpc(0, mp.mpf(10) ** -30), type=3)
        return float(mp.re(mp.legenq(n, m, mp.mpc(0, eta), type=3) / zero))


@pytest.mark.parametrize("n,m", [(0, 0), (1, 0), (5, 2), (12, 5), (20, 0), (20, 13), (30, 1), (30, 15), (30, 30)])
def test_qbar_matches_mpmath_legenq_to_1e10_relative(n, m):
    etas = [1e-3, 0.0999, 0.1, 0.7, 3.0, 12.0, 50.0]
    got = qbar(n, m, etas)
    for eta, g in zip(etas, got):
        ref = _qbar_mpmath(n, m, eta)
        assert abs(g - ref) <= 1e-10 * abs(ref), (n, m, eta, g, ref)


def test_qbar_is_one_on_the_disk_and_decays_like_eta_power():
    assert np.all(qbar(7, 2, [0.0]) == 1.0)
    # Q̄_n^m(iη) ~ C η^(−n−1) for large η: the ratio of two large η values
    q1, q2 = qbar(6, 3, [1e3, 2e3])
    assert q1 / q2 == pytest.approx(2.0 ** 7, rel=1e-5)


def test_qbar_derivative_matches_finite_difference():
    eta = np.array([0.03, 0.4, 2.0, 9.0])
    h = 1e-6
    for n, m in [(1, 0), (8, 3), (15, 0)]:
        fd = (qbar(n, m, eta + h) - qbar(n, m, eta - h)) / (2 * h)
        np.testing.assert_allclose(dqbar(n, m, eta), fd, rtol=1e-6, atol=1e-12)


@pytest.mark.parametrize("n,m", [(1, 0), (3, 1), (8, 4), (20, 7)])
def test_pbar_is_scipy_lpmv_normalised_without_condon_shortley(n, m):
    nu = np.linspace(0, 1, 11)
    norm = math.sqrt((2 * n + 1) * factorial(n - m) / factorial(n + m))
    np.testing.assert_allclose(pbar(n, m, nu), (-1) ** m * norm * lpmv(m, n, nu), atol=1e-12)
    x, w = np.polynomial.legendre.leggauss(40)
    nu = 0.5 * (x + 1)
    assert np.sum(0.5 * w * pbar(n, m, nu) ** 2) == pytest.approx(1.0, abs=1e-12)


def test_ellipsoidal_coordinates_reproduce_the_point():
    rng = np.random.default_rng(1)
    for x, y, z in np.vstack([rng.normal(size=(50, 3)) * 2, [[0.3, 0, 0], [2, 0, 0], [0, 0, 1], [1, 0, 0]]]):
        z = abs(z)
        nu, eta, psi = ellipsoidal(x, y, z)
        assert (1 - nu ** 2) * (1 + eta ** 2) == pytest.approx(x * x + y * y, abs=1e-12)
        assert nu * eta == pytest.approx(z, abs=1e-12)
