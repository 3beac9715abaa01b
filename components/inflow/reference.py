"""Independent exact reference for the steady field: direct quadrature of the linearised momentum
equation along the free-stream line (DESIGN.md §5.3, INFLOW-APPENDIX.md §8):

    ℓ(x) = −∫₀^∞ ∇Φ_p(x + s e) ds,   e = (−sin χ, 0, cos χ),

with the closed-form pressure potential Φ_p = Σ p_n^m P̄_n^m(ν) Q̄_n^m(iη) {cos, sin} mψ of the
loading (p = τ̂/V, only n+m odd modes). Below the plane Φ_p is odd in z (P̄_n^m(−ν) = −P̄_n^m(ν)
for n+m odd), so the integrand is continued by reflection, and the velocity is continuous
through the disk while Φ_p jumps by the loading. No state matrix (M, D, L̃, adjoint) is used.
Adaptive vector quadrature (scipy quad_vec) split at the plane crossing; the infinite tail by
s = s_a + u/(1−u).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.integrate import quad_vec

from .field import _basis, _contract, model_tables
from .special import GL_T, GL_W


@njit(cache=True)
def pressure_gradient(pts, coef, nb, mmax, khat, imh, glt, glw, out):
    """∇Φ_p at pts[i, xyz] (any z; odd continuation below) into out[i, xyz]; coef[group, m, k]."""
    shp = (mmax + 2, nb + 2)
    p, pt, sdp, q, dq = np.zeros(shp), np.zeros(shp), np.zeros(shp), np.zeros(shp), np.zeros(shp)
    val, gr, gz, gt = np.zeros(shp), np.zeros(shp), np.zeros(shp), np.zeros(shp)
    trig = np.zeros((2, mmax + 1))
    work = np.zeros((4, 64))
    for i in range(pts.shape[0]):
        z = pts[i, 2]
        below = z < 0.0
        cpsi, spsi = _basis(pts[i, 0], pts[i, 1], abs(z), nb, mmax, khat, imh, glt, glw,
                            p, pt, sdp, q, dq, val, gr, gz, gt, trig, work)
        gx, gy, gzz = _contract(coef, coef, nb, mmax, cpsi, spsi, val, gr, gz, gt, trig, False)
        if below:
            gx, gy = -gx, -gy
        out[i, 0], out[i, 1], out[i, 2] = gx, gy, gzz


def exact_field(model, pts_w, epsabs: float = 1e-10, epsrel: float = 1e-8) -> np.ndarray:
    """ℓ (Peters' sign, /ΩR) of the steady pressure field of ``model`` (its current τ̂ and V;
    build it with mass_flow="uniform", one V) at pts_w[i, xyz] (W frame, /R)."""
    model.sync_history()
    coef = np.ascontiguousarray(model.coefficients()[4] / model.v_t)   # τ̂/V (uniform V)
    kh, imh = model_tables(model)
    nb, mmax = model.kb - 1, model.mmax
    chi = model.chi
    e = np.array([-math.sin(chi), 0.0, math.cos(chi)])
    out = np.empty((len(pts_w), 3))
    buf = np.empty((1, 3))

    def grad(pt):
        pressure_gradient(pt[None, :], coef, nb, mmax, kh, imh, GL_T, GL_W, buf)
        return buf[0].copy()

    for i, x in enumerate(np.asarray(pts_w, float)):
        s_a = max(0.0, -x[2] / e[2]) if x[2] < 0 else 0.0
        total = np.zeros(3)
        if s_a > 0:
            total += quad_vec(lambda s: grad(x + s * e), 0.0, s_a, epsabs=epsabs, epsrel=epsrel,
                              limit=400)[0]
        tail = quad_vec(lambda u: grad(x + (s_a + u / (1 - u)) * e) / (1 - u) ** 2, 0.0, 1.0 - 1e-12,
                        epsabs=epsabs, epsrel=epsrel, limit=400)[0]
        out[i] = -(total + tail)
    return out
