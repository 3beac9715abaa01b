"""State equations: momentum theory, Glauert, transient time constant."""
import math

import numpy as np
import pytest

from components.inflow.model import FiniteStateInflow, glauert_lambda_m

CT = 0.008


def _uniform(model, ct=CT):
    return model.tau_from_pressure(lambda r, p: ct + 0 * r * p)


def _march(model, tau, dt=0.5, steps=600):
    for _ in range(steps):
        model.step(dt, tau)


@pytest.mark.parametrize("n_order", [1, 13])
def test_hover_inflow_matches_momentum_theory(n_order):
    m = FiniteStateInflow(n_order)
    tau = _uniform(m)
    m.set_flow(0.0, 0.0)
    _march(m, tau)
    lam = m.lambda_m_from_states()
    assert lam == pytest.approx(math.sqrt(CT / 2), rel=1e-3)
    # the physical velocity at the elements follows from the same states (no NaN, positive down)
    lam_disk = m.disk_inflow(np.linspace(0, 1, 11), 0.0)
    assert np.all(np.isfinite(lam_disk)) and np.all(lam_disk[:-1] > 0)


@pytest.mark.parametrize("mu", [0.05, 0.15, 0.3])
def test_forward_flight_lambda_m_matches_glauert(mu):
    m = FiniteStateInflow(13)
    tau = _uniform(m)
    m.set_flow(mu, 0.01)
    _march(m, tau, dt=0.5, steps=400)
    lam = m.lambda_m_from_states()
    glauert = CT / (2 * math.hypot(mu, 0.01 + lam))
    assert lam == pytest.approx(glauert, rel=1e-3)
    assert lam == pytest.approx(glauert_lambda_m(CT, mu, 0.01), rel=1e-3)


def test_steady_solution_is_a_fixed_point_of_the_time_marching():
    m = FiniteStateInflow(8, mass_flow="uniform")
    tau = _uniform(m)
    m.set_flow(0.1, 0.02, chi_override=math.radians(40))
    m.set_steady(tau)
    a0 = [x.copy() for x in m.a + m.alpha]
    _march(m, tau, dt=0.1, steps=50)
    for x0, x in zip(a0, m.a + m.alpha):
        np.testing.assert_allclose(x, x0, atol=1e-12 * np.abs(x0).max())


def test_one_state_thrust_step_follows_the_analytic_solution():
    """(3/4) K λ̇ + λ² = C_T/2 in hover (K = 2/π): λ(t̄) = λ∞ tanh(λ∞ t̄/c + atanh(λ0/λ∞)),
    c = 3K/4; the step starts from the steady state of half the thrust."""
    m = FiniteStateInflow(1)
    m.set_flow(0.0, 0.0)
    m.set_steady(_uniform(m, CT / 2))
    lam0, lam_inf, c = math.sqrt(CT / 4), math.sqrt(CT / 2), 0.75 * 2 / math.pi
    tau = _uniform(m, CT)
    dt = 0.05
    worst = 0.0
    for k in range(1, 801):
        m.step(dt, tau)
        exact = lam_inf * math.tanh(lam_inf * k * dt / c + math.atanh(lam0 / lam_inf))
        worst = max(worst, abs(m.lambda_m_from_states() - exact))
    # the propagator is rebuilt when the rates move by REBUILD_TOL = 1 % (propagator.py): error
    # ≤ 2 % of the step (bound)
    assert worst < 0.01 * (lam_inf - lam0)
    # small-step time constant of the linearised equation: T = c/(2λ0)
    m.set_steady(_uniform(m, CT))
    tau2 = _uniform(m, CT * 1.01)
    lam_a = m.lambda_m_from_states()
    t_lin = c / (2 * lam_a)
    steps = int(round(t_lin / dt))
    for _ in range(steps):
        m.step(dt, tau2)
    frac = (m.lambda_m_from_states() - lam_a) / (math.sqrt(1.01 * CT / 2) - lam_a)
    assert frac == pytest.approx(1 - math.exp(-1), abs=0.01)


def test_zero_thrust_in_still_air_gives_zero_inflow_not_nan():
    m = FiniteStateInflow(6)
    m.set_flow(0.0, 0.0)
    m.set_steady(_uniform(m, 0.0))
    _march(m, _uniform(m, 0.0), steps=10)
    assert m.lambda_m == 0.0 and np.all(np.isfinite(np.concatenate(m.a)))
