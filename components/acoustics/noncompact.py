"""Non-compact sources of a rigid rotor: chordwise loading and surface-panel thickness.

Section frame of an element at pitch theta (turning frame, e_theta the direction of motion, n the
rotation axis): chord direction from leading to trailing edge c_hat = -cos(theta) e_theta -
sin(theta) n, thickness direction s_hat = -sin(theta) e_theta + cos(theta) n; the pitch axis and
the compact source are at the quarter chord on the radial line.

- Loading: the element's force per span is spread over ``n_chord`` chordwise points with the
  flat-plate (thin-airfoil) distribution dCp ~ sqrt((1 - x)/x): with x = (1 - cos(phi))/2 the
  fraction of the load ahead of x is (phi + sin(phi))/pi, and its centre is the quarter chord.
- Thickness: NACA 4-digit symmetric sections, half thickness y_t = 5 t (0.2969 sqrt(x) -
  0.1260 x - 0.3516 x^2 + 0.2843 x^3 - 0.1036 x^4) (closed trailing edge; Abbott & von Doenhoff
  §6.4), cut into ``n_chord`` panels per side (cosine spacing) on each element's strip; panel
  normals point out of the blade. The compact equivalent has the polygon's section area.
"""
from __future__ import annotations

import numpy as np

from .f1a import KIND_PANEL, AcousticsError
from .sources import SampledSources, blade_frame, rigid_motion, rotate_vectors, rotor_compact_sources


def naca4_half_thickness(x, t):
    return 5.0 * t * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x ** 2 + 0.2843 * x ** 3 - 0.1036 * x ** 4)


def naca4_section_area(chord, t, n_chord):
    """Area of the panel polygon (m^2) that :func:`rotor_panel_thickness_sources` uses."""
    x = 0.5 * (1 - np.cos(np.linspace(0, np.pi, n_chord + 1)))
    yt = naca4_half_thickness(x, t)
    return np.asarray(chord, float) ** 2 * np.sum(np.diff(x) * (yt[1:] + yt[:-1]))


def naca4_section_centroid(t, n_chord):
    """Chordwise position x/c of the panel polygon's area centroid (where the compact thickness
    source belongs: ~0.42 c, not the quarter chord)."""
    x = 0.5 * (1 - np.cos(np.linspace(0, np.pi, n_chord + 1)))
    yt = naca4_half_thickness(x, t)
    # trapezoids of height 2 y_t: centroid of each strip weighted by its area
    w = np.diff(x) * (yt[1:] + yt[:-1])
    xc = (x[1:] + x[:-1]) / 2 + np.diff(x) * (yt[1:] - yt[:-1]) / (6 * (yt[1:] + yt[:-1]) + 1e-300)
    return float(np.sum(w * xc) / np.sum(w))


def centroid_offsets_b(chord, theta, x_centroid):
    """(e_r, e_theta, n) offsets [ne, 3] from the quarter chord to the section centroid."""
    d = (x_centroid - 0.25) * np.asarray(chord, float)
    th = np.asarray(theta, float)
    return np.stack([0 * d, -d * np.cos(th), -d * np.sin(th)], -1)


def section_axes(e_t, n, theta):
    """Chord (LE to TE) and thickness directions [..., 3] at pitch theta [...] (module doc)."""
    th = np.asarray(theta, float)[..., None]
    c_hat = -np.cos(th) * e_t - np.sin(th) * n
    s_hat = -np.sin(th) * e_t + np.cos(th) * n
    return c_hat, s_hat


def chordwise_points(chord, c_hat, n_chord):
    """Offsets [..., nc, 3] from the quarter chord of the chordwise loading points and their
    load fractions [nc] (flat-plate distribution, module doc); chord [...], c_hat [..., 3]."""
    if n_chord < 1:
        raise AcousticsError(f"n_chord must be >= 1, got {n_chord}")
    phi = np.linspace(0, np.pi, n_chord + 1)
    frac = np.diff((phi + np.sin(phi)) / np.pi)
    x_mid = 0.5 * (1 - np.cos(0.5 * (phi[1:] + phi[:-1])))
    # the points' centre of load must be the quarter chord: shift the small discretization error
    x_mid = x_mid + (0.25 - np.sum(frac * x_mid))
    off = ((x_mid - 0.25) * np.asarray(chord, float)[..., None])[..., None] * np.asarray(c_hat)[..., None, :]
    return off, frac


def panel_points(x_qc, e_s, c_hat, s_hat, chord, dr, thickness_ratio, n_chord):
    """Closed NACA 00tt strip panels of elements at quarter-chord points x_qc [..., 3] with span
    direction e_s, section axes c_hat, s_hat [..., 3], chord and width dr [...]: centres and
    outward unit normals [..., P, 3] and areas [..., P], P = 4 n_chord (two sides, two ends)."""
    x = 0.5 * (1 - np.cos(np.linspace(0, np.pi, n_chord + 1)))
    yt = naca4_half_thickness(x, thickness_ratio)
    xq, es, ch, sh = (np.asarray(q, float)[..., None, :] for q in (x_qc, e_s, c_hat, s_hat))
    cc, ww = np.asarray(chord, float)[..., None], np.asarray(dr, float)[..., None]
    xm = 0.5 * (x[1:] + x[:-1])
    pts, nrm, area = [], [], []
    for side in (1.0, -1.0):
        z = side * yt
        dx, dz, zm = np.diff(x), np.diff(z), 0.5 * (z[1:] + z[:-1])
        ds = np.hypot(dx, dz)
        # outward normal in the section: (s_hat dx - c_hat dz) on top, its opposite below
        nrm.append(side * (dx[:, None] * sh - dz[:, None] * ch) / ds[:, None])
        pts.append(xq + ((xm - 0.25)[:, None] * ch + zm[:, None] * sh) * cc[..., None])
        area.append(ds * cc * ww)
    # strip ends: each strip is a closed prism (the chordwise offsets of the pitch axis give the
    # end faces a normal velocity -Omega (offset) that would otherwise be lost)
    cap = np.diff(x) * (yt[1:] + yt[:-1]) * cc ** 2
    for side in (1.0, -1.0):
        p = xq + side * 0.5 * ww[..., None] * es + (xm - 0.25)[:, None] * ch * cc[..., None]
        pts.append(p)
        nrm.append(np.broadcast_to(side * es, p.shape))
        area.append(cap)
    return np.concatenate(pts, -2), np.concatenate(nrm, -2), np.concatenate(area, -1)


def rotor_chordwise_loading_sources(tau, *, omega, axis, ref_dir, n_blades, radius, dr, chord,
                                    theta, loads_b, n_chord=16, hub0=(0, 0, 0), v_hub=(0, 0, 0)):
    """Non-compact loading: each element's load (loads_b[n_az, ne, 3], as in
    :func:`sources.rotor_compact_sources`) on ``n_chord`` chordwise points (no thickness)."""
    e_r, e_t, n = blade_frame(axis, ref_dir)
    radius, chord = np.asarray(radius, float), np.asarray(chord, float)
    ne = radius.size
    c_hat, _ = section_axes(e_t, n, theta)                            # [ne, 3]
    off_vec, frac = chordwise_points(chord, c_hat, n_chord)            # [ne, nc, 3]
    basis = np.stack([e_r, e_t, n])
    offsets_b = (off_vec @ basis.T).reshape(-1, 3)                     # (e_r, e_t, n) components
    loads = np.asarray(loads_b, float)
    loads_pts = (loads[:, :, None, :] * frac[None, None, :, None]).reshape(loads.shape[0], -1, 3)
    dr_pts = np.repeat(np.asarray(dr, float), n_chord)
    return rotor_compact_sources(tau, omega=omega, axis=n, ref_dir=e_r, n_blades=n_blades,
                                 radius=np.repeat(radius, n_chord), dr=np.ones(ne * n_chord),
                                 area=np.zeros(ne * n_chord), loads_b=loads_pts * dr_pts[None, :, None],
                                 hub0=hub0, v_hub=v_hub, offsets_b=offsets_b)


def rotor_panel_thickness_sources(tau, *, omega, axis, ref_dir, n_blades, radius, dr, chord,
                                  theta, thickness_ratio, n_chord=24, hub0=(0, 0, 0), v_hub=(0, 0, 0)):
    """Non-compact thickness: panels on the NACA 00tt surface of each element strip, extruded
    along e_r over its width dr and closed at both ends (:func:`panel_points`)."""
    e_r, e_t, n = blade_frame(axis, ref_dir)
    radius = np.asarray(radius, float)
    c_hat, s_hat = section_axes(e_t, n, theta)
    pts, nrm, area = panel_points(radius[:, None] * e_r, np.broadcast_to(e_r, c_hat.shape), c_hat,
                                  s_hat, chord, dr, thickness_ratio, n_chord)
    pts, nrm, area = pts.reshape(-1, 3), nrm.reshape(-1, 3), area.reshape(-1)
    phases = 2 * np.pi * np.arange(n_blades) / n_blades
    y, v, a, jk, R = rigid_motion(tau, omega, n, phases, pts, hub0, v_hub)
    nb_vec = np.broadcast_to(nrm, (tau.size, n_blades) + nrm.shape)
    nw, ndot = rotate_vectors(R, omega, n, nb_vec)
    s1 = np.tile(area, n_blades)
    return SampledSources(KIND_PANEL, tau, y, v, a, jk, nw, ndot, s1, np.zeros_like(s1))
