"""Source elements sampled in source time, and rigid-rotor generators for them.

A :class:`SampledSources` holds everything the F1A kernels need, sampled at source times
``tau[n]`` for ``m`` sources: y, v, a, jerk [n, m, 3] and the kind's vectors q1, q2 [n, m, 3] with
scalars s1, s2 [m] (``f1a`` module doc). Rigid rotors: a body-fixed point p (hub frame at t = 0)
moves as y = h0 + v_hub tau + R(Omega tau + phase) p, R a rotation about the unit axis n, so
v = v_hub + Omega n x w, a = Omega^2 n x (n x w), jerk = Omega^3 n x (n x (n x w)), w = R p.
Blade frame at azimuth 0: e_r = ref_dir, e_theta = n x e_r (the direction of motion), n.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .f1a import KIND_COMPACT, AcousticsError, check_finite


@dataclass
class SampledSources:
    kind: int
    tau: np.ndarray      # [n] s
    y: np.ndarray        # [n, m, 3] m
    v: np.ndarray        # [n, m, 3] m/s
    a: np.ndarray        # [n, m, 3] m/s^2
    jerk: np.ndarray     # [n, m, 3] m/s^3
    q1: np.ndarray       # [n, m, 3] compact: f (N/m); panel: unit normal
    q2: np.ndarray       # [n, m, 3] d q1 / d tau
    s1: np.ndarray       # [m] compact: section area * dr (m^3); panel: dS (m^2)
    s2: np.ndarray       # [m] compact: dr (m); panel: unused

    def __post_init__(self):
        self.tau = check_finite("source times", self.tau)
        n = self.tau.size
        if np.any(np.diff(self.tau) <= 0):
            raise AcousticsError("source times must be strictly increasing")
        m = np.asarray(self.s1).shape[0] if np.ndim(self.s1) else 0
        for name in ("y", "v", "a", "jerk", "q1", "q2"):
            setattr(self, name, check_finite(name, getattr(self, name), (n, m, 3)))
        for name in ("s1", "s2"):
            setattr(self, name, check_finite(name, getattr(self, name), (m,)))


def _rotation(axis, angle):
    """R[..., 3, 3] rotating by ``angle`` (array) about the unit ``axis`` (Rodrigues)."""
    n = np.asarray(axis, float)
    K = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def blade_frame(axis, ref_dir):
    n = np.asarray(axis, float)
    if not np.isclose(np.linalg.norm(n), 1.0, atol=1e-9):
        n = n / np.linalg.norm(n)
    e_r = np.asarray(ref_dir, float) - np.dot(ref_dir, n) * n
    if np.linalg.norm(e_r) < 1e-12:
        raise AcousticsError("the blade reference direction must not be along the rotation axis")
    e_r /= np.linalg.norm(e_r)
    return e_r, np.cross(n, e_r), n


def rigid_motion(tau, omega, axis, phases, points, hub0=(0, 0, 0), v_hub=(0, 0, 0)):
    """y, v, a, jerk [n, blades*m, 3] of body-fixed points[m, 3] (hub frame at azimuth 0) on
    blades at ``phases`` (rad), and the rotation matrices R[n, blades, 3, 3]."""
    n = np.asarray(axis, float) / np.linalg.norm(axis)
    R = _rotation(n, omega * tau[:, None] + np.asarray(phases)[None, :])      # [n, b, 3, 3]
    w = np.einsum("nbij,mj->nbmi", R, points).reshape(tau.size, -1, 3)
    nxw = np.cross(n, w)
    nxnxw = np.cross(n, nxw)
    y = np.asarray(hub0, float) + np.asarray(v_hub, float) * tau[:, None, None] + w
    v = np.asarray(v_hub, float) + omega * nxw
    return y, v, omega ** 2 * nxnxw, omega ** 3 * np.cross(n, nxnxw), R


def rotate_vectors(R, omega, axis, vec_b):
    """Blade-fixed vectors vec_b[n, blades, m, 3] (hub frame at azimuth 0, possibly varying with
    time in that frame) rotated: w[n, blades*m, 3] and the rotation part Omega n x w of dw/dtau."""
    n = np.asarray(axis, float) / np.linalg.norm(axis)
    w = np.einsum("nbij,nbmj->nbmi", R, vec_b).reshape(R.shape[0], -1, 3)
    return w, omega * np.cross(n, w)


def periodic_loads(table, psi):
    """Loads tabulated at equally spaced azimuths table[n_az, ...] (psi_k = 2 pi k / n_az),
    evaluated with their derivative d/dpsi at psi[...] by Fourier interpolation (exact for
    band-limited periodic loads); n_az = 1 is a steady load."""
    table = np.asarray(table, float)
    naz = table.shape[0]
    if naz == 1:
        val = np.broadcast_to(table[0], psi.shape + table.shape[1:])
        return val.copy(), np.zeros_like(val)
    C = np.fft.rfft(table, axis=0) / naz
    h = np.arange(C.shape[0])
    wgt = np.where((h == 0) | ((naz % 2 == 0) & (h == naz // 2)), 1.0, 2.0)
    ph = np.exp(1j * np.multiply.outer(psi, h))                               # [..., H]
    extra = (1,) * (table.ndim - 1)
    ph = ph.reshape(ph.shape + extra)
    Cw = (C * wgt.reshape((-1,) + extra))
    val = np.real(np.sum(ph * Cw, axis=psi.ndim))
    der = np.real(np.sum(1j * h.reshape((-1,) + extra) * ph * Cw, axis=psi.ndim))
    return val, der


def rotor_compact_sources(tau, *, omega, axis, ref_dir, n_blades, radius, dr, area, loads_b,
                          hub0=(0, 0, 0), v_hub=(0, 0, 0), offsets_b=None):
    """Compact (lifting-line) sources of a rigid rotor.

    radius, dr, area [ne]; loads_b[n_az, ne, 3]: force per span ON THE FLUID in blade-frame
    components (e_r, e_theta, n) tabulated over blade azimuth (n_az = 1: steady). offsets_b
    [ne, 3] optional (e_r, e_theta, n) offsets of the source points from the axis line (chordwise
    points for non-compact loading). Sources are ordered [blade, element].
    """
    e_r, e_t, n = blade_frame(axis, ref_dir)
    radius = np.asarray(radius, float)
    ne = radius.size
    off = np.zeros((ne, 3)) if offsets_b is None else np.asarray(offsets_b, float)
    pts = (radius + off[:, 0])[:, None] * e_r + off[:, 1:2] * e_t + off[:, 2:3] * n
    phases = 2 * np.pi * np.arange(n_blades) / n_blades
    y, v, a, jk, R = rigid_motion(tau, omega, n, phases, pts, hub0, v_hub)
    psi = omega * tau[:, None] + phases[None, :]                              # [n, b]
    lb, dlb = periodic_loads(loads_b, psi)                                    # [n, b, ne, 3]
    basis = np.stack([e_r, e_t, n], axis=0)                                   # rows
    f_h, df_h = lb @ basis, dlb @ basis
    f, f_rot = rotate_vectors(R, omega, n, f_h)
    fdot = f_rot + omega * rotate_vectors(R, omega, n, df_h)[0]
    dr = np.tile(np.asarray(dr, float), n_blades)
    vol = np.tile(np.asarray(area, float), n_blades) * dr
    return SampledSources(KIND_COMPACT, tau, y, v, a, jk, f, fdot, vol, dr)


def steady_rotor_motion(*, omega, axis, ref_dir, n_blades, radius, dr, area, loads_b,
                        hub0=(0, 0, 0), v_hub=(0, 0, 0)):
    """Analytic motion(tau[nt, m]) of the compact sources of a rigid rotor with steady loads
    loads_b[ne, 3] (e_r, e_theta, n), for :func:`reference.retarded_pressure`; sources ordered
    [blade, element] as in :func:`rotor_compact_sources`. Written directly from the circle
    kinematics (y = h + r e_r(psi), v = v_hub + Omega r e_theta, ...), not through
    :func:`rigid_motion`."""
    e_r0, e_t0, n = blade_frame(axis, ref_dir)
    radius, loads_b = np.asarray(radius, float), np.asarray(loads_b, float)
    ne = radius.size
    rad = np.tile(radius, n_blades)
    phase = np.repeat(2 * np.pi * np.arange(n_blades) / n_blades, ne)
    fr, ft, fn = (np.tile(loads_b[:, i], n_blades) for i in range(3))
    dr_all = np.tile(np.asarray(dr, float), n_blades)
    vol = np.tile(np.asarray(area, float), n_blades) * dr_all

    def motion(tau):
        psi = (omega * tau + phase)[..., None]
        er = np.cos(psi) * e_r0 + np.sin(psi) * e_t0
        et = -np.sin(psi) * e_r0 + np.cos(psi) * e_t0
        rr = rad[:, None]
        y = np.asarray(hub0, float) + np.asarray(v_hub, float) * tau[..., None] + rr * er
        return dict(y=y, v=np.asarray(v_hub, float) + omega * rr * et, a=-omega ** 2 * rr * er,
                    jerk=-omega ** 3 * rr * et,
                    f=fr[:, None] * er + ft[:, None] * et + fn[:, None] * n,
                    fdot=omega * (fr[:, None] * et - ft[:, None] * er), vol=vol, dr=dr_all)
    return motion
