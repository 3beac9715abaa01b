"""Non-compact loading and thickness converge to the compact forms as the chord shrinks; the
panel thickness of a pulsating sphere matches its closed-form integral."""
import numpy as np

from components.acoustics.f1a import KIND_PANEL, advanced_pressure
from components.acoustics.noncompact import (centroid_offsets_b, naca4_section_area,
                                             naca4_section_centroid, rotor_chordwise_loading_sources,
                                             rotor_panel_thickness_sources)
from components.acoustics.sources import SampledSources, rotor_compact_sources

C, RHO = 340.0, 1.2
OMEGA, NB = 170.0, 2
RADIUS = np.array([0.7, 0.85, 1.0])
DR = np.full(3, 0.15)
THETA = np.radians([10.0, 8.0, 6.0])
KW = dict(omega=OMEGA, axis=[0, 0, 1], ref_dir=[1, 0, 0], n_blades=NB, radius=RADIUS, dr=DR)
T = 2 * np.pi / OMEGA
TAU = np.arange(-0.02, 0.12, T / 1440)
X_OBS = np.array([[8.0, 0.0, 0.0], [5.0, 2.0, -5.0]])
T_OBS = 8.0 / C + T + np.linspace(0, T / 2, 200)


def _err(a, b):
    return np.max(np.abs(a - b), axis=-1) / np.ptp(b, axis=-1)


def test_chordwise_loading_converges_to_lifting_line_as_chord_shrinks():
    loads = np.stack([np.zeros(3), 40 * RADIUS, -400 * RADIUS], -1)[None]
    compact = advanced_pressure(rotor_compact_sources(TAU, area=np.zeros(3), loads_b=loads, **KW),
                                X_OBS, T_OBS, RHO, C)[:, 1]
    errs = []
    for chord in (0.16, 0.08, 0.04):
        src = rotor_chordwise_loading_sources(TAU, chord=np.full(3, chord), theta=THETA, loads_b=loads, **KW)
        errs.append(np.max(_err(advanced_pressure(src, X_OBS, T_OBS, RHO, C)[:, 1], compact)))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 0.01
    assert errs[1] / errs[2] > 3.0       # second order in the chord


def test_panel_thickness_converges_to_compact_thickness_as_chord_shrinks():
    """Compact source (Lopes) at the section's area centroid with the section's area: the
    difference falls as the chord squared."""
    errs = []
    xc = naca4_section_centroid(0.12, 24)
    assert 0.40 < xc < 0.43
    for chord in (0.16, 0.08, 0.04):
        ch = np.full(3, chord)
        area = naca4_section_area(ch, 0.12, 24)
        compact = advanced_pressure(rotor_compact_sources(TAU, area=area, loads_b=np.zeros((1, 3, 3)),
                                                          offsets_b=centroid_offsets_b(ch, THETA, xc), **KW),
                                    X_OBS, T_OBS, RHO, C)[:, 0]
        src = rotor_panel_thickness_sources(TAU, chord=ch, theta=THETA, thickness_ratio=0.12, **KW)
        errs.append(np.max(_err(advanced_pressure(src, X_OBS, T_OBS, RHO, C)[:, 0], compact)))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 0.005
    assert errs[1] / errs[2] > 3.0


def test_pulsating_sphere_panels_match_the_closed_form_surface_integral():
    """Stationary sphere of radius a, uniform normal velocity v_n(t) = U sin(w t): the thickness
    integral is exactly p = rho0 c a / (2 R) [v_n(t - (R - a)/c) - v_n(t - (R + a)/c)]."""
    a, U, w = 0.05, 0.01, 2 * np.pi * 400.0
    nth, nph = 120, 64
    th_e = np.linspace(0, np.pi, nth + 1)
    th = 0.5 * (th_e[1:] + th_e[:-1])
    ph = (np.arange(nph) + 0.5) * 2 * np.pi / nph
    TH, PH = np.meshgrid(th, ph, indexing="ij")
    n = np.stack([np.sin(TH) * np.cos(PH), np.sin(TH) * np.sin(PH), np.cos(TH)], -1).reshape(-1, 3)
    dS = (a ** 2 * (np.cos(th_e[:-1]) - np.cos(th_e[1:]))[:, None] * (2 * np.pi / nph) * np.ones(nph)).reshape(-1)
    tau = np.linspace(0.0, 0.03, 1501)
    m = n.shape[0]
    y = np.broadcast_to(a * n, (tau.size, m, 3)).copy()
    # a surface moving along its normal: v = v_n n; a = dv_n/dt n; the normal is fixed
    v = U * np.sin(w * tau)[:, None, None] * n
    acc = U * w * np.cos(w * tau)[:, None, None] * n
    z = np.zeros_like(y)
    src = SampledSources(KIND_PANEL, tau, y, v, acc, z, np.broadcast_to(n, y.shape).copy(), z, dS, np.zeros(m))
    R = 1.0
    t = np.linspace(0.01, 0.02, 101)
    p = advanced_pressure(src, np.array([[0.0, 0.0, R]]), t, RHO, C)[0, 0]
    exact = RHO * C * a / (2 * R) * (U * np.sin(w * (t - (R - a) / C)) - U * np.sin(w * (t - (R + a) / C)))
    assert np.max(np.abs(p - exact)) < 2e-3 * np.ptp(exact)
