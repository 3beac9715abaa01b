"""Known entries and identities of the Peters-He and Morillo matrices."""
import math

import numpy as np
import pytest

from components.inflow import matrices as mx
from components.inflow.special import khat_coef, pbar

X48, W48 = np.polynomial.legendre.leggauss(48)
NU = 0.5 * (X48 + 1)
W = 0.5 * W48


def test_lc_0101_is_three_quarters_for_any_skew():
    cos, _ = mx.make_groups(6)
    for chi in (0.0, 0.3, 1.0, 1.5):
        assert mx.l_matrix(cos, math.tan(chi / 2))[cos.index(0, 1), cos.index(0, 1)] == pytest.approx(0.75, abs=1e-15)


def test_gamma_in_hover_equals_integral_of_nu_pbar_pbar():
    for g in mx.make_groups(9):
        odd = g.subset(g.odd)
        gam = mx.mass_matrix(odd)
        for i in range(odd.size):
            for k in range(odd.size):
                if odd.m[i] != odd.m[k]:
                    assert gam[i, k] == 0.0
                    continue
                ref = np.sum(W * NU * pbar(int(odd.n[i]), int(odd.m[i]), NU) * pbar(int(odd.n[k]), int(odd.m[k]), NU))
                assert gam[i, k] == pytest.approx(ref, abs=1e-13)


def test_morillo_mass_matrix_is_symmetric_with_the_closed_form_even_entry():
    cos, sin = mx.make_groups(8)
    for g in (cos, sin):
        m = mx.mass_matrix(g)
        np.testing.assert_allclose(m, m.T, atol=1e-15)
    m = mx.mass_matrix(cos)
    # INFLOW-APPENDIX §5: (0,2),(0,2) is 0.6755, not the integral 0.625
    assert m[cos.index(0, 2), cos.index(0, 2)] == pytest.approx(0.67547, abs=1e-5)
    assert np.linalg.cond(m) == pytest.approx(6e4, rel=0.2)


def test_damping_mixed_parity_equals_integral_form():
    cos, _ = mx.make_groups(7)
    d = mx.damping_matrix(cos)
    for i in range(cos.size):
        for k in range(cos.size):
            m, j, n = int(cos.m[i]), int(cos.n[i]), int(cos.n[k])
            if cos.m[k] != m or (j + n) % 2 == 0:
                continue
            even = j if (j + m) % 2 == 0 else n
            ref = np.sum(W * pbar(j, m, NU) * pbar(n, m, NU)) / khat_coef(even, m)
            assert d[i, k] == pytest.approx(ref, abs=1e-12)


def test_psi_coefficients_make_dpsi_dz_equal_phi_on_the_axis():
    # on the axis above the disk Φ_n^0 = P̄_n(1) Q̄_n(iz); ∂Ψ/∂z = σΦ'_(n+1) + ζΦ'_(n−1) = Φ_n
    from components.inflow.special import qbar, dqbar
    cos, _ = mx.make_groups(6)
    sig, zet = mx.psi_coefficients(cos)
    for i in np.nonzero(cos.m == 0)[0]:
        n = int(cos.n[i])
        z = np.array([0.2, 1.0, 3.0])
        dpsi = sig[i] * math.sqrt(2 * n + 3) * dqbar(n + 1, 0, z)
        if n >= 1:
            dpsi = dpsi + zet[i] * math.sqrt(2 * n - 1) * dqbar(n - 1, 0, z)
        np.testing.assert_allclose(dpsi, math.sqrt(2 * n + 1) * qbar(n, 0, z), rtol=1e-10)
