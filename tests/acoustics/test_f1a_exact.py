"""Compact F1A against exact solutions and the retarded-time algorithm."""
import numpy as np
import pytest

from components.acoustics.f1a import AcousticsError, KIND_COMPACT, advanced_pressure
from components.acoustics.reference import retarded_pressure, rotating_point_harmonics
from components.acoustics.sources import SampledSources, rotor_compact_sources, steady_rotor_motion

C, RHO = 340.0, 1.2


def _harmonics(p, t, omega, n):
    return np.array([np.mean(p * np.exp(1j * k * omega * t)) for k in range(1, n + 1)])


@pytest.mark.parametrize("x", [(20.0, 0.0, -20.0), (6.0, 3.0, 0.0), (2.0, -1.0, 4.0)])
def test_rotating_point_force_and_monopole_match_frequency_domain_series(x):
    """Lowson / Garrick-Watkins exact harmonics of a point force and a point volume on a
    circle (tip Mach 0.7, near and far observers): first 10 harmonics within 0.1 dB."""
    omega, radius = 238.0, 1.0
    F = np.array([0.3, 2.0, -5.0])
    V = 1e-3
    T = 2 * np.pi / omega
    N = 256
    t_obs = np.linalg.norm(x) / C + 2 * T + np.arange(N) * (T / N)
    tau = np.arange(-T, 4 * T, T / 720)
    src = rotor_compact_sources(tau, omega=omega, axis=[0, 0, 1], ref_dir=[1, 0, 0], n_blades=1,
                                radius=[radius], dr=[1.0], area=[V], loads_b=F[None, None, :])
    p = advanced_pressure(src, np.array([x]), t_obs, RHO, C)[0]
    exact_T, exact_L = rotating_point_harmonics(x, radius=radius, omega=omega, force_b=F,
                                                volume=V, rho0=RHO, c=C, n_harm=10)
    for term, exact in ((0, exact_T), (1, exact_L)):
        num = _harmonics(p[term], t_obs, omega, 10)
        db = 20 * np.log10(np.abs(num) / np.abs(exact))
        assert np.max(np.abs(db)) < 0.1, (term, db)
        # and in phase (same time origin): complex agreement
        assert np.max(np.abs(num - exact)) < 0.02 * np.max(np.abs(exact))


def test_stationary_oscillating_point_force_matches_dipole_solution():
    """A fixed point force f(t) = F0 sin(w t) e: p = [f'.r_hat/(c r) + f.r_hat/r^2]/(4 pi) at t - r/c."""
    w, F0 = 2 * np.pi * 50.0, np.array([0.0, 3.0, 4.0])
    tau = np.linspace(-0.1, 0.3, 4001)
    n = tau.size
    z = np.zeros((n, 1, 3))
    f = np.sin(w * tau)[:, None, None] * F0
    fdot = w * np.cos(w * tau)[:, None, None] * F0
    src = SampledSources(KIND_COMPACT, tau, z, z, z, z, f, fdot, np.zeros(1), np.ones(1))
    x = np.array([[1.0, 2.0, 2.0]])
    r = 3.0
    t = np.linspace(0.05, 0.2, 301)
    p = advanced_pressure(src, x, t, RHO, C)[0]
    rh = x[0] / r
    te = t - r / C
    exact = (w * np.cos(w * te) * (F0 @ rh) / (C * r) + np.sin(w * te) * (F0 @ rh) / r ** 2) / (4 * np.pi)
    assert np.max(np.abs(p[1] - exact)) < 1e-6 * np.ptp(exact)
    assert np.all(p[0] == 0.0)


def test_advanced_and_retarded_time_agree_for_a_rotor_in_forward_flight():
    """Two rotor blades in edgewise flight (advancing tip Mach 0.8), a moving observer:
    advanced-time (sampled, interpolated) vs retarded-time (Newton, analytic motion)."""
    omega, nb = 180.0, 2
    radius = np.array([0.6, 1.0, 1.3])
    dr = np.full(3, 0.2)
    area = 0.01 * np.ones(3)
    loads = np.array([[0.0, 30.0, -200.0], [0.0, 40.0, -400.0], [5.0, 50.0, -300.0]])
    hub_v = np.array([40.0, 0.0, 0.0])
    kw = dict(omega=omega, axis=[0, 0, 1], ref_dir=[1, 0, 0], n_blades=nb, radius=radius, dr=dr,
              area=area, v_hub=hub_v)
    T = 2 * np.pi / omega
    tau = np.arange(-0.2, 0.25, T / 2000)
    src = rotor_compact_sources(tau, loads_b=loads[None], **kw)
    x0, u = np.array([8.0, 5.0, -6.0]), np.array([10.0, 0.0, 0.0])
    t = np.linspace(0.05, 0.05 + T, 200)
    adv = advanced_pressure(src, x0[None], t, RHO, C, obs_u=u[None])[0]
    ret = retarded_pressure(steady_rotor_motion(loads_b=loads, **kw), lambda tt: x0 + u * tt[:, None],
                            t, RHO, C)
    for term in (0, 1):
        assert np.max(np.abs(adv[term] - ret[term])) < 1e-6 * np.ptp(ret[term]), term


def test_supersonic_source_is_refused_with_its_location():
    tau = np.linspace(0, 0.01, 20)
    src = rotor_compact_sources(tau, omega=400.0, axis=[0, 0, 1], ref_dir=[1, 0, 0], n_blades=1,
                                radius=[1.0], dr=[0.1], area=[0.0], loads_b=np.ones((1, 1, 3)))
    with pytest.raises(AcousticsError, match="supersonic"):
        advanced_pressure(src, np.array([[10.0, 0, 0]]), [0.03, 0.031], RHO, C)


def test_observer_on_a_source_is_refused():
    tau = np.linspace(0, 0.01, 20)
    z = np.zeros((20, 1, 3))
    src = SampledSources(KIND_COMPACT, tau, z, z, z, z, z + 1, z, np.zeros(1), np.ones(1))
    with pytest.raises(AcousticsError, match="lies on source"):
        advanced_pressure(src, np.zeros((1, 3)), [0.005], RHO, C)


def test_nan_loads_and_mismatched_lengths_are_refused():
    tau = np.linspace(0, 0.01, 20)
    z = np.zeros((20, 1, 3))
    bad = z.copy()
    bad[3, 0, 1] = np.nan
    with pytest.raises(AcousticsError, match="q1 has a non-finite"):
        SampledSources(KIND_COMPACT, tau, z, z, z, z, bad, z, np.zeros(1), np.ones(1))
    with pytest.raises(AcousticsError, match="shape"):
        SampledSources(KIND_COMPACT, tau, z, z, z, z, z[:5], z, np.zeros(1), np.ones(1))


def test_uniformly_moving_force_and_volume_match_the_convected_potential():
    """A steady point force F and volume V moving at constant Mach M (0.5, oblique): the
    retarded potential is 1/(4 pi R_s), R_s^2 = (M.d)^2 + (1 - M^2)|d|^2 with d = x - y(t)
    (present position), so p_L = F.[(M.d) M + (1 - M^2) d]/(4 pi R_s^3) and
    p_T = rho0 V c^2 [3 (M.d)^2/R_s^5 - M^2/R_s^3]/(4 pi) (d/dt R_s^2 = -2 c M.d)."""
    vel = np.array([0.4 * C, 0.3 * C, 0.0])
    F, vol = np.array([1.0, -2.0, 3.0]), 0.01
    tau = np.linspace(-1, 1, 4001)
    n = tau.size
    z = np.zeros((n, 1, 3))
    src = SampledSources(KIND_COMPACT, tau, (vel * tau[:, None])[:, None, :], z + vel, z, z, z + F, z,
                         np.array([vol]), np.array([1.0]))
    obs = np.array([[5.0, 3.0, 2.0], [-4.0, 1.0, -3.0], [0.0, 0.0, 1.5]])
    t = np.linspace(0.2, 0.4, 50)
    p = advanced_pressure(src, obs, t, RHO, C)
    M = vel / C
    for o in range(3):
        d = obs[o] - vel * t[:, None]
        Md = d @ M
        Rs = np.sqrt(Md ** 2 + (1 - M @ M) * np.sum(d * d, 1))
        pL = (F @ M * Md + (1 - M @ M) * (d @ F)) / (4 * np.pi * Rs ** 3)
        pT = RHO * vol * C ** 2 * (3 * Md ** 2 / Rs ** 5 - (M @ M) / Rs ** 3) / (4 * np.pi)
        assert np.max(np.abs(p[o, 1] - pL)) < 1e-7 * np.max(np.abs(pL))
        assert np.max(np.abs(p[o, 0] - pT)) < 1e-7 * np.max(np.abs(pT))
