"""Blade-element rotor against closed-form blade-element theory, rigid flap dynamics, mirror
symmetry of the rotation sign, and consistency of the element kinematics."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from components.rotor.component import Rotor
from cosim import ComponentError
from cosim.schema import ScenarioError

RHO = 1.225


def _rotor(**kw):
    base = dict(n_blades=3, radius=5.0, chord=0.4, airfoil="linear_2pi", tip_mach=0.6,
                n_elements=40, sensitivity=False)
    base.update(kw)
    return Rotor("r", **base)


def _fly(rotor, revs, steps_per_rev, v_air=(0.0, 0.0, 0.0), lam_i=0.0, record=None):
    m = rotor.model
    omega_r = m.omega * m.R
    rotor["v_air_b"] = v_air
    rotor["v_induced_b"] = np.broadcast_to(-lam_i * omega_r * m.z_h, (m.nb, m.ne, 3))
    rotor.initialize(0.0)
    dt = 2 * math.pi / m.omega / steps_per_rev
    hist = []
    for k in range(revs * steps_per_rev):
        rotor.step(k * dt, dt)
        if record:
            hist.append({name: np.array(rotor[name]) for name in record})
    return dt, hist


def test_hover_thrust_and_power_equal_closed_form_blade_element_theory():
    theta, lam = math.radians(6.0), 0.02
    r = _rotor(theta0_deg=6.0)
    _fly(r, 1, 36, lam_i=lam)
    m = r.model
    sigma = 3 * 0.4 / (math.pi * 5.0)
    area, vtip = math.pi * 25.0, m.omega * 5.0
    ct = float(r["thrust"]) / (RHO * area * vtip ** 2)
    # Leishman, Principles of Helicopter Aerodynamics, eq. 3.57 (small angles, a = 2 pi)
    assert ct == pytest.approx(sigma * 2 * math.pi / 2 * (theta / 3 - lam / 2), rel=2e-3)
    # no profile drag: all the power is induced power T v (uniform inflow, eq. 3.60)
    assert float(r["power"]) == pytest.approx(float(r["thrust"]) * lam * vtip, rel=3e-3)
    assert float(r["power_induced"]) == pytest.approx(float(r["power"]), rel=3e-3)
    assert float(r["inflow_mean"]) == pytest.approx(lam * vtip, rel=1e-12)


def test_thrust_with_root_cutout_equals_quadrature_of_the_exact_section_integrand():
    theta, lam, r0 = math.radians(8.0), 0.05, 1.0
    r = _rotor(theta0_deg=8.0, root_cutout=r0, n_elements=60)
    _fly(r, 1, 12, lam_i=lam)
    om, R, c = r.model.omega, 5.0, 0.4
    vi = lam * om * R

    def dT(x):       # exact angles, no small-angle approximation
        ut, up = om * x, vi
        u2 = ut * ut + up * up
        phi = math.atan2(up, ut)
        return 0.5 * RHO * u2 * c * 2 * math.pi * (theta - phi) * math.cos(phi)

    exact = 3 * quad(dT, r0, R)[0]
    assert float(r["thrust"]) == pytest.approx(exact, rel=1e-4)


def _flap_harmonics(hist, dt, omega, revs_tail=1, steps=72):
    beta = np.array([h["beta"][0] for h in hist[-steps * revs_tail:]])
    psi = np.array([h["azimuth"][0] for h in hist[-steps * revs_tail:]])
    return (beta.mean(), 2 * np.mean(beta * np.cos(psi)), 2 * np.mean(beta * np.sin(psi)))


@pytest.mark.parametrize("nu", [1.0, 1.15])
def test_flap_response_to_cyclic_matches_rigid_blade_solution(nu):
    """Hover, theta = theta1s sin psi: beta'' + (gamma/8) beta' + nu^2 beta = (gamma/8) theta
    (Johnson, Rotorcraft Aeromechanics eq. 5.24); nu = 1 gives beta1c = -theta1s, a 90 deg lag."""
    gamma, th1s = 8.0, math.radians(2.0)
    flap = dict(flap="articulated") if nu == 1.0 else dict(flap="hingeless", flap_frequency=nu)
    r = _rotor(theta0_deg=0.0, theta1s_deg=2.0, lock_number=gamma, tip_mach=0.3, **flap)
    dt, hist = _fly(r, 8, 72, lam_i=0.0, record=("beta", "azimuth"))
    b0, b1c, b1s = _flap_harmonics(hist, dt, r.model.omega)
    k = nu ** 2 - 1
    a = np.array([[k, gamma / 8], [-gamma / 8, k]])
    want_c, want_s = np.linalg.solve(a, [0.0, gamma / 8 * th1s])
    assert b1c == pytest.approx(want_c, rel=0.01, abs=1e-4)
    assert b1s == pytest.approx(want_s, rel=0.02, abs=1e-4)
    assert abs(b0) < 1e-5
    if nu == 1.0:
        # maximum flap 90 deg after maximum pitch
        lag = math.degrees(math.atan2(b1s, b1c)) - 90.0
        assert lag % 360 == pytest.approx(90.0, abs=0.5)


def test_forward_flight_flapping_matches_classical_articulated_rotor():
    """Leishman, Principles of Helicopter Aerodynamics, eqs. 4.107-4.109 (e = 0, uniform
    inflow, no twist): beta0 = gamma[theta0(1+mu^2)/8 - lambda/6],
    beta1c = -(8/3) mu (theta0 - 3 lambda/4)/(1 - mu^2/2), beta1s = -(4/3) mu beta0/(1 + mu^2/2)."""
    gamma, mu, lam, th0 = 8.0, 0.1, 0.05, math.radians(8.0)
    r = _rotor(theta0_deg=8.0, flap="articulated", lock_number=gamma, tip_mach=0.3)
    vtip = r.model.omega * 5.0
    dt, hist = _fly(r, 8, 72, v_air=(-mu * vtip, 0.0, 0.0), lam_i=lam,
                    record=("beta", "azimuth"))
    b0, b1c, b1s = _flap_harmonics(hist, dt, r.model.omega)
    want0 = gamma * (th0 * (1 + mu ** 2) / 8 - lam / 6)
    assert b0 == pytest.approx(want0, rel=0.01)
    assert b1c == pytest.approx(-(8 / 3) * mu * (th0 - 0.75 * lam) / (1 - mu ** 2 / 2), rel=0.02)
    assert b1s == pytest.approx(-(4 / 3) * mu * want0 / (1 + mu ** 2 / 2), rel=0.03)
    # blow-back: the disk tilts away from the wind, and toward the advancing side
    assert b1c < 0 and b1s < 0


def test_clockwise_rotor_is_the_mirror_image_of_counter_clockwise():
    common = dict(theta0_deg=7.0, theta1c_deg=1.5, theta1s_deg=-2.0, flap="articulated",
                  hinge_offset=0.25, airfoil="naca0012", phase_deg=20.0)
    outs = []
    for rot in (1, -1):
        r = _rotor(rotation=rot, **common)
        _fly(r, 2, 90, v_air=(-15.0, 0.0, -2.0), lam_i=0.03)
        outs.append({k: np.array(r[k]) for k in ("thrust", "torque", "force_hub_b",
                                                  "moment_hub_b", "x_elem_b", "beta",
                                                  "azimuth", "lift_span")})
    ccw, cw = outs
    flip = np.array([1.0, -1.0, 1.0])
    assert cw["thrust"] == pytest.approx(float(ccw["thrust"]), rel=1e-12)
    assert cw["torque"] == pytest.approx(float(ccw["torque"]), rel=1e-12)
    np.testing.assert_allclose(cw["force_hub_b"], ccw["force_hub_b"] * flip, atol=1e-8)
    np.testing.assert_allclose(cw["moment_hub_b"], -ccw["moment_hub_b"] * flip, atol=1e-7)
    np.testing.assert_allclose(cw["x_elem_b"], ccw["x_elem_b"] * flip, atol=1e-12)
    np.testing.assert_allclose(cw["beta"], ccw["beta"], atol=1e-14)
    np.testing.assert_allclose(cw["lift_span"], ccw["lift_span"], rtol=1e-12, atol=1e-9)


def test_element_velocity_and_acceleration_are_time_derivatives_of_position():
    r = _rotor(theta0_deg=8.0, flap="hingeless", flap_frequency=1.08, hinge_offset=0.3,
               sweep_table_deg=[[0.0, 0.0], [0.8, 0.0], [1.0, 20.0]], n_elements=10,
               shaft_b=[math.sin(0.1), 0.0, math.cos(0.1)], hub_b=[1.0, 0.5, 2.0])
    dt, hist = _fly(r, 3, 720, v_air=(-30.0, 0.0, 0.0), lam_i=0.04,
                    record=("x_elem_b", "v_elem_b", "a_elem_b"))
    x = np.array([h["x_elem_b"] for h in hist[-50:]])
    v = np.array([h["v_elem_b"] for h in hist[-50:]])
    a = np.array([h["a_elem_b"] for h in hist[-50:]])
    vtip = r.model.omega * 5.0
    v_fd = (x[2:] - x[:-2]) / (2 * dt)
    a_fd = (v[2:] - v[:-2]) / (2 * dt)
    np.testing.assert_allclose(v_fd, v[1:-1], atol=2e-4 * vtip)
    np.testing.assert_allclose(a_fd, a[1:-1], atol=2e-4 * vtip * r.model.omega)


@pytest.mark.parametrize("bad,match", [
    (dict(root_cutout=6.0), "root_cutout"),
    (dict(chord=0.0), "chord"),
    (dict(airfoil="naca9999"), "unknown airfoil"),
    (dict(shaft_b=[0.0, 0.1, 1.0]), "unit vector"),
    (dict(rpm=300.0), "exactly one"),
])
def test_geometry_that_makes_no_sense_is_rejected_by_name(bad, match):
    with pytest.raises(ScenarioError, match=match):
        _rotor(**bad)


def test_state_round_trip_reproduces_the_same_blade_motion():
    r = _rotor(theta0_deg=8.0, flap="articulated", n_elements=8)
    _fly(r, 1, 36, v_air=(-20.0, 0.0, 0.0), lam_i=0.04)
    dt = 2 * math.pi / r.model.omega / 36
    saved = r.get_state()
    for k in range(5):
        r.step((36 + k) * dt, dt)
    first = np.array(r["beta"]), float(r["thrust"])
    r.set_state(saved)
    for k in range(5):
        r.step((36 + k) * dt, dt)
    np.testing.assert_array_equal(r["beta"], first[0])
    assert float(r["thrust"]) == first[1]


def test_unphysical_induced_velocity_input_is_named():
    r = _rotor(theta0_deg=8.0, n_elements=8)
    r.initialize(0.0)
    r["v_induced_b"] = np.full((3, 8, 3), 4.0e7)
    with pytest.raises(ComponentError, match="v_induced_b"):
        r.step(0.0, 1e-3)
