"""Published rotor-noise physics: seed 000 isolated rotor directivity, seed 003 Boeing 360 hover
thrust/drag interplay; kernel results independent of the thread count."""
import numba
import numpy as np

from components.acoustics.f1a import advanced_pressure
from components.acoustics.metrics import spl_max
from components.acoustics.noncompact import naca4_section_area
from components.acoustics.sources import rotor_compact_sources

C, RHO = 340.0, 1.225


def _hover_loads(theta0, th1c, *, R, c, nb, omega, r, naz, a=5.73, cd0=0.01):
    """Blade-element loads on the fluid [naz, ne, 3] (e_r, e_theta, axis) of an untwisted rotor
    in hover with uniform momentum inflow: C_T = sigma a/2 (theta0/3 - lambda/2), lambda =
    sqrt(C_T/2) (Johnson, Helicopter Theory §2.4); lift a (theta - phi), phi = lambda Omega R/(Omega r)."""
    sigma = nb * c / (np.pi * R)
    lam = 0.03
    for _ in range(200):
        ct = sigma * a / 2 * (theta0 / 3 - lam / 2)
        lam = 0.5 * lam + 0.5 * np.sqrt(ct / 2)
    psi = 2 * np.pi * np.arange(naz) / naz
    theta = theta0 + th1c * np.cos(psi)[:, None] + 0 * r
    U = omega * r
    phi = lam * omega * R / U
    q = 0.5 * RHO * U ** 2 * c
    L, D = q * a * (theta - phi), q * cd0 * np.ones_like(theta)
    thrust, inplane = L * np.cos(phi) - D * np.sin(phi), L * np.sin(phi) + D * np.cos(phi)
    return np.stack([0 * thrust, inplane, -thrust], -1)


def _sphere_spl(loads, az_deg, el_deg, *, R, nb, omega, r, dr, area, dist):
    T = 2 * np.pi / omega
    A, E = np.meshgrid(np.radians(az_deg), np.radians(el_deg))
    d = np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], -1).reshape(-1, 3)
    t = dist / C + T + np.arange(512) * (T / 512)
    pad = 2 * R / C + 5 * T / 720
    tau = np.arange(t[0] - dist / C - pad, t[-1] - dist / C + pad, T / 720)
    src = rotor_compact_sources(tau, omega=omega, axis=[0, 0, 1], ref_dir=[1, 0, 0], n_blades=nb,
                                radius=r, dr=dr, area=area, loads_b=loads)
    p = advanced_pressure(src, dist * d, t, RHO, C)
    return spl_max(p[:, 0]).reshape(E.shape), spl_max(p[:, 1]).reshape(E.shape)


class TestSeed000IsolatedRotor:
    """3 blades, R = 5 m, c = 0.4 m, NACA 0015, tip Mach 0.9, theta0 = 5 deg, sphere of 10 R."""
    R, c, nb = 5.0, 0.4, 3
    omega = 0.9 * C / R
    edges = np.linspace(0.15 * R, R, 21)
    r, dr = 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)
    area = naca4_section_area(np.full(20, c), 0.15, 24)
    kw = dict(R=R, nb=nb, omega=omega, r=r, dr=dr, area=area, dist=10 * R)

    def _loads(self, th1c, naz):
        return _hover_loads(np.radians(5.0), np.radians(th1c), R=self.R, c=self.c, nb=self.nb,
                            omega=self.omega, r=self.r, naz=naz)

    def test_thickness_peaks_in_plane_and_loading_about_19_deg_below(self):
        el = np.arange(-60, 61, 1.0)
        sT, sL = _sphere_spl(self._loads(0.0, 1), [0.0], el, **self.kw)
        assert el[np.argmax(sT[:, 0])] == 0.0
        peak = el[np.argmax(sL[:, 0])]
        # seed 000: 19 deg below, +-6 deg. We get -14.5 deg (0.5 deg grid), unchanged with 4x the
        # observer times and source samples, 4x the elements, 100 R, or chordwise (non-compact)
        # loading (-15): not resolution. It is the load model: thrust alone gives -17.5 deg, the
        # in-plane force (induced + profile drag) pulls the lobe toward the plane, and the lobe
        # angle follows the radius of the load (all at 0.98 R: -11.5; 0.89 R: -16; 0.77 R: -21.5);
        # untwisted blades, uniform inflow and no tip loss put the load at the tip.
        assert -25.0 <= peak <= -13.0, peak
        assert sL[np.argmax(sL[:, 0]), 0] > sL[list(el).index(-peak), 0] + 3.0   # the lower lobe is louder

    def test_collective_is_axisymmetric_and_cyclic_breaks_loading_symmetry_only(self):
        az, el = np.arange(0, 360, 45.0), np.array([-19.0, 0.0, 19.0])
        sT0, sL0 = _sphere_spl(self._loads(0.0, 1), az, el, **self.kw)
        assert np.max(np.ptp(sT0, axis=1)) < 0.02 and np.max(np.ptp(sL0, axis=1)) < 0.02
        sT1, sL1 = _sphere_spl(self._loads(3.0, 16), az, el, **self.kw)
        assert np.max(np.ptp(sT1, axis=1)) < 0.02
        assert np.ptp(sL1[0]) > 1.0


def test_boeing_360_thrust_vanishes_in_plane_cancels_drag_above_adds_below():
    """Seed 003 (Fig. 7): 4 blades, R = 1.524 m, tip Mach 0.636, C_T/sigma = 0.07, C_Q/sigma =
    0.00604 (sigma = 0.1 assumed), microphones at 4.6 D, 6 deg above, in and 15 deg below the plane."""
    R, nb, sigma = 1.524, 4, 0.1
    omega = 0.636 * C / R
    edges = np.linspace(0.2 * R, R, 17)
    r, dr = 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)
    A, VT = np.pi * R ** 2, omega * R
    T, Q = 0.07 * sigma * RHO * A * VT ** 2, 0.00604 * sigma * RHO * A * VT ** 2 * R
    shape = r ** 2                                    # loads per span ~ (Omega r)^2
    thrust = T / nb * shape / np.sum(shape * dr)
    drag = Q / nb * shape / np.sum(shape * r * dr)
    per = 2 * np.pi / omega
    dist = 4.6 * 2 * R
    el = np.radians([6.0, 0.0, -15.0])
    obs = dist * np.stack([np.cos(el), 0 * el, np.sin(el)], -1)
    t = dist / C + per + np.arange(400) * (per / nb / 400)
    tau = np.arange(t[0] - dist / C - 0.02, t[-1] - dist / C + 0.02, per / 720)
    p = {}
    for name, lb in (("thrust", np.stack([0 * r, 0 * r, -thrust], -1)), ("drag", np.stack([0 * r, drag, 0 * r], -1))):
        src = rotor_compact_sources(tau, omega=omega, axis=[0, 0, 1], ref_dir=[1, 0, 0], n_blades=nb,
                                    radius=r, dr=dr, area=np.zeros_like(r), loads_b=lb[None])
        p[name] = advanced_pressure(src, obs, t, RHO, C)[:, 1]
    ptp = {k: np.ptp(v, axis=1) for k, v in p.items()}
    total = np.ptp(p["thrust"] + p["drag"], axis=1)
    assert np.max(np.abs(p["thrust"][1])) < 1e-12 * ptp["drag"][1]            # in plane: no thrust term
    assert total[0] < max(ptp["thrust"][0], ptp["drag"][0])                     # above: partial cancellation
    assert total[2] > 0.9 * (ptp["thrust"][2] + ptp["drag"][2])                 # below: they add


def test_kernel_result_does_not_depend_on_thread_count():
    omega = 200.0
    tau = np.arange(0, 0.05, 2 * np.pi / omega / 360)
    src = rotor_compact_sources(tau, omega=omega, axis=[0, 0, 1], ref_dir=[1, 0, 0], n_blades=2,
                                radius=[0.5, 1.0], dr=[0.5, 0.5], area=[0.01, 0.01],
                                loads_b=np.array([[[0.0, 10.0, -100.0], [0.0, 20.0, -200.0]]]))
    rng = np.random.default_rng(3)
    obs = rng.uniform(-20, 20, (37, 3))
    t = np.linspace(0.06, 0.09, 100)
    n0 = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        p1 = advanced_pressure(src, obs, t, RHO, C)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        p2 = advanced_pressure(src, obs, t, RHO, C)
    finally:
        numba.set_num_threads(n0)
    assert np.count_nonzero(p1) > 1000 and np.array_equal(p1, p2)
