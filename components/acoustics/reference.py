"""Independent evaluators to check the advanced-time kernels against.

- :func:`f1a_compact_numpy`: the compact F1A integrands (``f1a`` module doc) as plain vectorized
  numpy; the benchmark's baseline.
- :func:`retarded_pressure`: the retarded-time algorithm: for each observer time t the emission
  time tau of every source is solved from t - tau = |x(t) - y(tau)|/c by Newton's method on an
  analytic source motion, and the integrands are evaluated there.
- :func:`rotating_point_harmonics`: the exact frequency-domain solution for a point force and a
  point volume (monopole) rotating in a circle (Lowson 1965; Garrick & Watkins 1954): with the
  convention p(t) = sum_n p_n exp(-i n Omega t), the retarded potential's harmonics are
  p_n = (1/T) int_0^T q(tau) exp(i n Omega tau) G_k(x - y(tau)) dtau,  G_k = exp(ikR)/(4 pi R),
  k = n Omega / c, so loading p_n = -(1/T) int f.grad_x G_k exp(i n Omega tau) dtau and thickness
  p_n = -(n Omega)^2 rho0 V (1/T) int G_k exp(i n Omega tau) dtau (seed 002 §3, the Gutin
  problem without the far-field approximation); the integrand is periodic so the trapezoid rule
  converges spectrally.
"""
from __future__ import annotations

import numpy as np

from .f1a import AcousticsError


def f1a_compact_numpy(rv, v, a, jerk, f, fdot, vol, dr, rho0, c):
    """(p_T, p_L) of compact sources; rv = x - y, all [..., 3] broadcast; vol, dr [...]."""
    r = np.sqrt(np.sum(rv * rv, axis=-1))
    rh = rv / r[..., None]
    M2 = np.sum(v * v, axis=-1) / c ** 2
    if np.any(M2 >= 1):
        raise AcousticsError("supersonic source (|M| >= 1): Formulation 1A is singular")
    Mr = np.sum(rh * v, axis=-1) / c
    ra = np.sum(rh * a, axis=-1)
    Mdot_r = ra / c                       # Farassat: r_hat . dM/dtau
    om = 1 - Mr
    lr = np.sum(f * rh, axis=-1) * dr
    lM = np.sum(f * v, axis=-1) * dr / c
    ldr = np.sum(fdot * rh, axis=-1) * dr
    pL = (ldr / (c * r * om ** 2) + (lr - lM) / (r ** 2 * om ** 2)
          + lr * (r * Mdot_r + c * Mr - c * M2) / (c * r ** 2 * om ** 3)) / (4 * np.pi)
    D = r * om
    Dd = -c * Mr + c * M2 - r * ra / c
    Ddd = -c * (Mdot_r + c * (Mr ** 2 - M2) / r) + 3 * np.sum(v * a, axis=-1) / c - r * np.sum(rh * jerk, axis=-1) / c
    pT = rho0 * vol * (r / D ** 4) * (c * Mr * Dd - r * Ddd + 3 * r * Dd ** 2 / D) / (4 * np.pi)
    return pT, pL


def retarded_pressure(motion, obs_path, t_obs, rho0, c, tol=1e-13, max_iter=50):
    """p[term(0 thickness, 1 loading), time] at one observer by the retarded-time algorithm.

    motion(tau[nt, m]) -> dict y, v, a, jerk, f, fdot [nt, m, 3] (source j evaluated at
    tau[:, j], analytic) and vol, dr [m]; obs_path(t[nt]) -> x[nt, 3].
    """
    t = np.asarray(t_obs, float)
    x = obs_path(t)                                            # [nt, 3]
    m = np.asarray(motion(t[:1, None])["vol"]).size
    tau = np.repeat(t[:, None], m, axis=1)
    tau = t[:, None] - np.linalg.norm(x[:, None, :] - motion(tau)["y"], axis=-1) / c
    for _ in range(max_iter):
        mk = motion(tau)
        v = mk["v"]
        rv = x[:, None, :] - mk["y"]
        r = np.linalg.norm(rv, axis=-1)
        g = t[:, None] - tau - r / c
        Mr = np.sum(rv * v, axis=-1) / (r * c)
        step = g / (1 - Mr)                                    # g'(tau) = -(1 - M_r)
        tau = tau + step
        if np.max(np.abs(step)) < tol * max(1.0, np.max(np.abs(t))):
            break
    else:
        raise AcousticsError("retarded time did not converge (is the source supersonic?)")
    sel = motion(tau)
    pT, pL = f1a_compact_numpy(x[:, None, :] - sel["y"], sel["v"], sel["a"], sel["jerk"],
                               sel["f"], sel["fdot"], sel["vol"], sel["dr"], rho0, c)
    return np.stack([pT.sum(axis=1), pL.sum(axis=1)])


def rotating_point_harmonics(x, *, radius, omega, force_b, volume, rho0, c, n_harm, n_quad=4096):
    """Harmonics p_n, n = 1..n_harm (complex amplitudes, p = sum 2 Re(p_n e^{-i n Omega t}) over
    n >= 1), of a point force (on the fluid; components force_b = (radial, circumferential, axial))
    and a point volume rotating at ``radius`` about +z at ``omega`` (rad/s, counter-clockwise
    seen from +z), starting on +x at tau = 0, at the fixed observer x[3]. Returns (thickness,
    loading) arrays [n_harm]."""
    T = 2 * np.pi / omega
    tau = np.arange(n_quad) * (T / n_quad)
    ph = omega * tau
    e_r = np.stack([np.cos(ph), np.sin(ph), 0 * ph], -1)
    e_t = np.stack([-np.sin(ph), np.cos(ph), 0 * ph], -1)
    e_z = np.array([0.0, 0.0, 1.0])
    f = force_b[0] * e_r + force_b[1] * e_t + force_b[2] * e_z
    rv = np.asarray(x, float) - radius * e_r
    R = np.linalg.norm(rv, axis=-1)
    rh = rv / R[:, None]
    n = np.arange(1, n_harm + 1)[:, None]
    k = n * omega / c
    G = np.exp(1j * k * R) / (4 * np.pi * R)
    phase = np.exp(1j * n * ph)
    gradG = (1j * k - 1 / R) * G                               # dG/dR; grad_x G = rh dG/dR
    pL = -np.mean(np.sum(f * rh, -1) * gradG * phase, axis=1)
    pT = -(n[:, 0] * omega) ** 2 * rho0 * volume * np.mean(G * phase, axis=1)
    return pT, pL
