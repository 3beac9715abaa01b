"""The field behind a rotor whose loads turn with its blades (3 blades in hover), time-marched,
against the exact linear theory of the same turning pressure field: the linearised momentum
equation integrated along the free-stream line with the delayed pressure,
    ℓ(x, t) = −∫₀^∞ ∇Φ_p(x + s e, t − s/V) ds,
quadrature that uses neither the Morillo states nor the ring buffer (model.py, "History frame").
Before the history was kept in the blade frame, the marched field 1-2 R below swung by up to
3.6 λ_m from step to step."""
import math

import numpy as np
import pytest
from scipy.integrate import quad_vec

from components.inflow.field import field_lambda, model_tables
from components.inflow.model import FiniteStateInflow, harmonic_shifts, rotate_harmonics
from components.inflow.reference import pressure_gradient
from components.inflow.special import GL_T, GL_W

B = 3
TURN = -np.arange(6.0)          # hover: harmonic m turns with the blades (only m = 0, 3 loaded)


def _march(n_order=6, revs=12, step_deg=6.0, n_blades=B):
    m = FiniteStateInflow(n_order, mass_flow="uniform", n_blades=n_blades)
    ne = 10
    r = 0.1 + 0.9 * (np.arange(ne) + 0.5) / ne
    dr = np.full(ne, 0.9 / ne)
    shape = r ** 2                               # untwisted blade: lift ∝ r²
    lift = 0.0047 * math.pi / (B * np.sum(shape * dr)) * shape     # C_T = 0.0047
    dt = math.radians(step_deg)
    m.set_flow(0.0, 0.0)
    m.reset_history(rest=True)
    per_rev = round(360 / step_deg)
    return m, lambda i: m.step(dt, m.tau_from_blades(
        np.tile(lift, (B, 1)), r, dr, i * dt + 2 * math.pi * np.arange(B) / B)), revs * per_rev, per_rev


def _exact(m, p_hat, x, t):
    """−∫₀^∞ ∇Φ_p(x + s e_z, t − s/V) ds for the pressure p̂ turning with the blades."""
    kh, imh = model_tables(m)
    buf = np.empty((1, 3))
    v = m.v_t

    def grad(s):
        c = np.ascontiguousarray(rotate_harmonics(p_hat, TURN, t - s / v))
        pressure_gradient((x + s * np.array([0.0, 0.0, 1.0]))[None, :], c, m.kb - 1, m.mmax,
                          kh, imh, GL_T, GL_W, buf)
        return buf[0].copy()

    sa = max(0.0, -x[2])
    total = quad_vec(grad, 0.0, sa, epsabs=1e-9, limit=2000)[0] if sa > 0 else np.zeros(3)
    total += quad_vec(lambda u: grad(sa + u / (1 - u)) / (1 - u) ** 2, 0.0, 1.0 - 1e-12,
                      epsabs=1e-9, limit=2000)[0]
    return -total


def test_harmonic_shifts_follow_the_blade_passage_frequencies():
    # 3 blades: m = 0, 1 steady in the fixed frame; m = 2, 3, 4 at -3Ω; m = 5, 6 at -6Ω
    assert list(harmonic_shifts(6, 3)) == [0, 0, -3, -3, -3, -6, -6]
    assert not harmonic_shifts(4, None).any()
    c = np.random.default_rng(1).normal(size=(6, 2, 7, 9))
    w = harmonic_shifts(6, 3)
    np.testing.assert_allclose(rotate_harmonics(rotate_harmonics(c, w, 0.7), w, -0.7), c, atol=1e-14)


def test_marched_field_of_turning_blade_loads_matches_the_exact_delayed_pressure_integral():
    m, step, n, per_rev = _march()
    zs = np.array([0.1, -0.2, -1.0, -2.0])
    pts = np.column_stack([np.full(zs.size, 0.6), np.zeros(zs.size), zs])
    marched, times = [], []
    for i in range(n):
        step(i)
        if i >= n - per_rev and (i - n) % 6 == 0:
            marched.append(field_lambda(m, pts)[:, 2])
            times.append(m.t)
    lam = m.lambda_m
    p_hat = rotate_harmonics(m.coefficients()[4] / m.v_t, TURN, -m.t)   # blade frame
    exact = np.array([[_exact(m, p_hat, x, t)[2] for x in pts] for t in times])
    marched = np.array(marched)
    err = np.abs(marched - exact).max(axis=0) / lam
    print("max |marched - exact| / lambda_m at z =", zs, ":", np.round(err, 3))
    # the blade passage makes the exact field swing by up to 0.2 lambda_m near the plane
    assert np.ptp(exact[:, 1]) > 0.05 * lam
    assert err.max() < 0.1, err


@pytest.mark.parametrize("chi_deg", [0.0, 40.0])
def test_field_states_agree_in_a_steady_state(chi_deg):
    """The steady Morillo solution of the loading is what the dynamic states settle to: in a
    steady state (set_steady) the off-disk field is the same whichever states it reads."""
    fields = {}
    pts = np.array([[0.3, 0.2, 0.4], [0.7, -0.1, 1.5], [0.5, 0.3, -0.3], [1.4, 0.0, 0.2]])
    for states in ("dynamic", "hybrid", "quasi_steady"):
        m = FiniteStateInflow(6, n_blades=B, field_states=states)
        m.set_flow(0.08 if chi_deg else 0.0, 0.0, math.radians(chi_deg) if chi_deg else None)
        m.set_steady(m.tau_from_pressure(lambda r, p: 0.01 * np.sqrt(1 - r ** 2) * (1 + 0.3 * r * np.cos(p))))
        fields[states] = field_lambda(m, pts)
    scale = np.abs(fields["dynamic"]).max()
    for states in ("hybrid", "quasi_steady"):
        np.testing.assert_allclose(fields[states], fields["dynamic"], atol=1e-9 * scale)
