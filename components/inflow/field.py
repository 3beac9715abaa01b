"""Induced-velocity field of one rotor off its disk: Morillo's series above, Fei's adjoint
formula below, and a near-plane "lift" that replaces the slowly converging on-plane series by the
exact pressure integral of the linearised momentum equation.

Dimensionless, wind frame W (INFLOW-APPENDIX.md §1), Peters' sign: ℓ = ∇(Σ a Ψ) with
ℓ_z = Σ a Φ is positive toward −z; the physical velocity is v = −ℓ ΩR.

Above (z ≥ 0), Morillo (INFLOW-APPENDIX.md §7):   ℓ(x) = ∇Σ aΨ(x)
Near the plane (z < z_lift), exact identity of the linear steady theory ℓ(x) = −∫₀^∞ ∇Φ_p(x+se) ds
(INFLOW-APPENDIX.md §8, Φ_p = Σ (τ̂/V) Φ the pressure potential, e the upstream free-stream
direction), split at s₁ = (z_lift − z)/cos χ:
    ℓ(x, t) = ℓ_series(x + s₁e, t − s₁/V) − ∫₀^s₁ ∇Φ_p(x + se, t − s/V) ds
(the unsteady linearised momentum equation integrated along its characteristic; Gauss-Legendre
in u, s = s₁u², which removes the 1/√s behaviour of ∇Φ_p at the rim; the delayed pressure comes
from the ring buffer, so a loading switched on at t = 0 acts only on fluid that has met it). This is the
blending near the disk: it is exact in steady flow, continuous through the plane, and moves every
series evaluation to z ≥ z_lift where Morillo's series converges fast.
Below (z < 0), with x₀ = x + s₀e on the plane, s₀ = −z/cos χ, τ_ε = s₀/V, two methods:
- "fei" (seed 000 §2; INFLOW-APPENDIX.md §8), quasi-steady adjoint states Δ:
      ℓ(x, t) = ℓ(x₀, t−τ_ε) + ℓ_adj(−x₀, t−τ_ε) − ℓ_adj(−x, t);
- "characteristic" (default): the same steady identity before Fei's reflection,
      ℓ(x, t) = ℓ(x₀, t−τ_ε) − ∫₀^s₀ ∇Φ_p(x + se, t − s/V) ds   (Φ_p odd in z below the plane),
  which needs no adjoint and stays right for rotating blade loads, where the quasi-steady adjoint
  does not (measured: erratic ±5 λ_m 0.2R below a 3-bladed rotor with "fei", smooth here).
Each term is evaluated (lifted) above the plane; delayed coefficients come from the ring buffer.
"""
from __future__ import annotations

import math

import numba
import numpy as np
from numba import njit

from .history import _active_m, _coef_at, _coef_at_memo, _coef_avg, _coef_avg_fast
from .special import (GL_T, GL_W, PB_A, PB_AINV, PB_KD, QTOP_POINTS, ellipsoidal, pbar_table,
                      qbar_table, qbar_top_table)

# Gauss-Legendre nodes on [0, 1] for the lift integral: 12 when the segment passes within
# RIM_NEAR of the rim (∇Φ_p is sharp there), 6 otherwise (same results to 1e-4 of the centre value)
_LX, _LW = np.polynomial.legendre.leggauss(12)
LIFT_U = 0.5 * (_LX + 1.0)
LIFT_W = 0.5 * _LW
_LX6, _LW6 = np.polynomial.legendre.leggauss(6)
LIFT_U6 = 0.5 * (_LX6 + 1.0)
LIFT_W6 = 0.5 * _LW6
RIM_NEAR = 0.35
EDGE_EPS = 1e-7   # points closer than this (in ν and η) to the rim are evaluated at ν = η = EDGE_EPS


@njit(cache=True)
def _basis(x, y, z, nb, mmax, khat, imh, glt, glw, p, pt, sdp, q, dq, val, gr, gz, gt, trig, work):
    """Per-point tables for Φ_k^m = P̄_k^m(ν) Q̄_k^m(iη) {cos, sin} mψ, k ≤ nb, m ≤ mmax.
    Fills (layout [m, k]): val = P̄Q̄, gr = ∂/∂r, gz = ∂/∂z, gt = (P̄Q̄)/r (m ≥ 1);
    trig[0, m] = cos mψ, trig[1, m] = sin mψ; work: scratch (4, 64); returns (cos ψ, sin ψ).
    Chain rule (r² = (1−ν²)(1+η²), z = νη), s = √(1−ν²), u = √(1+η²):
      f_r = u[−ν (s P̄') Q̄ + η s P̄ Q̄'] / (ν²+η²),  f_z = [η s (s P̄') Q̄ + ν u² P̄ Q̄'] / (ν²+η²)."""
    nu, eta, psi = ellipsoidal(x, y, z)
    if nu < EDGE_EPS and eta < EDGE_EPS:
        nu, eta = EDGE_EPS, EDGE_EPS
    pbar_table(nu, nb, mmax, p, pt, sdp)
    qbar_table(eta, nb, mmax, khat, imh, glt, glw, q, dq, work)
    inv = 1.0 / (nu * nu + eta * eta)
    s = math.sqrt(max(0.0, 1.0 - nu * nu))
    u = math.sqrt(1.0 + eta * eta)
    iu = 1.0 / u
    for m in range(mmax + 1):
        trig[0, m] = math.cos(m * psi)
        trig[1, m] = math.sin(m * psi)
        for k in range(m, nb + 1):
            val[m, k] = p[m, k] * q[m, k]
            gr[m, k] = u * (-nu * sdp[m, k] * q[m, k] + eta * s * p[m, k] * dq[m, k]) * inv
            gz[m, k] = (eta * s * sdp[m, k] * q[m, k] + nu * u * u * p[m, k] * dq[m, k]) * inv
            gt[m, k] = pt[m, k] * q[m, k] * iu if m > 0 else 0.0
    return math.cos(psi), math.sin(psi)


@njit(cache=True)
def _contract(coef_val, coef_grad, nb, mmax, cpsi, spsi, val, gr, gz, gt, trig, use_val):
    """ℓ = ∇ Σ c Φ (in-plane from coef_grad) with ℓ_z = Σ a Φ from coef_val if use_val, else
    ∂_z Σ c Φ. coef_*[group, m, k]."""
    rad = 0.0
    tan = 0.0
    lz = 0.0
    for m in range(mmax + 1):
        cm = trig[0, m]
        sm = trig[1, m]
        for k in range(m, nb + 1):
            cc = coef_grad[0, m, k]
            cs = coef_grad[1, m, k]
            if cc != 0.0 or cs != 0.0:
                rad += gr[m, k] * (cc * cm + cs * sm)
                tan += m * gt[m, k] * (cs * cm - cc * sm)
                if not use_val:
                    lz += gz[m, k] * (cc * cm + cs * sm)
            if use_val:
                lz += val[m, k] * (coef_val[0, m, k] * cm + coef_val[1, m, k] * sm)
    return cpsi * rad - spsi * tan, spsi * rad + cpsi * tan, lz


@njit(cache=True)
def _series_fast(x, y, z, cval, cgrad, use_val, mact, nb, mmax, cst, qtab, col, lq):
    """:func:`_basis` then :func:`_contract` in one pass per harmonic m (skipped if mact[m] = 0:
    zero coefficients), the same ℓ to ~1e-11 relative: P̄ by the recurrences of
    :func:`special.pbar_table` (P̄ = s·P̄/s for m ≥ 1), Q̄ from the tabulated top pair by the
    backward recurrence (:func:`special.qbar_fast`), cos mψ, sin mψ by angle addition. Per m the
    k-sums A = Σ c sP̄'Q̄, B = Σ c P̄Q̄', T = Σ c (P̄/s)Q̄, W = Σ a P̄Q̄ come first, then the chain
    rule of :func:`_basis` once. cst = :func:`fast_constants`; col: scratch (8, nb + 3)."""
    nu, eta, _ = ellipsoidal(x, y, z)
    if nu < EDGE_EPS and eta < EDGE_EPS:
        nu, eta = EDGE_EPS, EDGE_EPS
    rr = math.sqrt(x * x + y * y)
    cpsi, spsi = (x / rr, y / rr) if rr > 0.0 else (1.0, 0.0)
    s = math.sqrt(max(0.0, 1.0 - nu * nu))
    opq = 1.0 + eta * eta
    iopq = 1.0 / opq
    u = math.sqrt(opq)
    iu = 1.0 / u
    inv = 1.0 / (nu * nu + eta * eta)
    ntop = nb + 1
    # Lagrange weights on the uniform θ grid of the Q̄ table (special.qbar_fast)
    npan = qtab.shape[0] - 1
    npt = lq.shape[0]
    tt = math.atan(eta) * (npan / (0.5 * math.pi))
    i0 = min(max(int(tt) - npt // 2 + 1, 0), npan + 1 - npt)
    xl = tt - i0
    for j in range(npt):
        wj = cst[6, 0, j]
        for l in range(npt):
            if l != j:
                wj *= xl - l
        lq[j] = wj
    c1 = iu ** ntop
    c0 = c1 * iu
    p, pt, sdp, q, dq, p1 = col[0], col[1], col[2], col[3], col[4], col[5]
    rad = 0.0
    tan = 0.0
    lz = 0.0
    cm, sm = 1.0, 0.0
    diag_t = 1.0
    for m in range(mmax + 1):
        if m > 0:
            cm, sm = cm * cpsi - sm * spsi, sm * cpsi + cm * spsi
            diag_t = math.sqrt(1.5) if m == 1 else diag_t * cst[5, m, 0] * s
        if mact[m] == 0:
            continue
        # P̄ column (special.pbar_table): m = 0 directly, m ≥ 1 through P̄/s
        if m == 0:
            p[0] = 1.0
            p[1] = math.sqrt(3.0) * nu
            for n in range(2, nb + 1):
                p[n] = cst[0, 0, n] * (nu * p[n - 1] - p[n - 2] * cst[1, 0, n])
            # s dP̄_n^0/dν = √(n(n+1)) P̄_n^1 = √(n(n+1)) s (P̄_n^1/s)
            t1 = math.sqrt(1.5)
            pa = t1
            pb = math.sqrt(5.0) * nu * t1
            sdp[0] = 0.0
            sdp[1] = cst[4, 0, 1] * s * pa
            if nb >= 2:
                sdp[2] = cst[4, 0, 2] * s * pb
            for n in range(3, nb + 1):
                pc = cst[0, 1, n] * (nu * pb - pa * cst[1, 1, n])
                sdp[n] = cst[4, 0, n] * s * pc
                pa, pb = pb, pc
        else:
            pt[m] = diag_t
            p[m] = diag_t * s
            if m + 1 <= nb:
                pt[m + 1] = math.sqrt(2.0 * m + 3.0) * nu * diag_t
                p[m + 1] = s * pt[m + 1]
            for n in range(m + 2, nb + 1):
                pt[n] = cst[0, m, n] * (nu * pt[n - 1] - pt[n - 2] * cst[1, m, n])
                p[n] = s * pt[n]
            sdp[m] = -m * nu * pt[m]
            for n in range(m + 1, nb + 1):
                sdp[n] = -n * nu * pt[n] + cst[2, m, n] * pt[n - 1]
        # Q̄ column: top pair from the table, then down (special.qbar_fast)
        ga = 0.0
        gb = 0.0
        for j in range(npt):
            ga += lq[j] * qtab[i0 + j, m, 0]
            gb += lq[j] * qtab[i0 + j, m, 1]
        q[ntop] = ga * c0
        q[ntop - 1] = gb * c1
        for n in range(ntop - 1, m, -1):
            q[n - 1] = q[n + 1] + cst[3, m, n] * eta * q[n]
        a0 = a1 = b0 = b1 = t0 = t1 = w0 = w1 = 0.0
        for k in range(m, nb + 1):
            qk = q[k]
            dqk = -((k + 1.0) * eta * qk + q[k + 1] * cst[7, m, k]) * iopq
            c0g = cgrad[0, m, k]
            c1g = cgrad[1, m, k]
            sq = sdp[k] * qk
            pd = p[k] * dqk
            a0 += c0g * sq
            a1 += c1g * sq
            b0 += c0g * pd
            b1 += c1g * pd
            if m > 0:
                tq = pt[k] * qk
                t0 += c0g * tq
                t1 += c1g * tq
            if use_val:
                pq = p[k] * qk
                w0 += cval[0, m, k] * pq
                w1 += cval[1, m, k] * pq
        ga = a0 * cm + a1 * sm
        gb = b0 * cm + b1 * sm
        rad += u * (-nu * ga + eta * s * gb) * inv
        tan += m * iu * (t1 * cm - t0 * sm)
        if use_val:
            lz += w0 * cm + w1 * sm
        else:
            lz += (eta * s * ga + nu * u * u * gb) * inv
    return cpsi * rad - spsi * tan, spsi * rad + cpsi * tan, lz


_FC: dict = {}


def fast_constants(nb: int, mmax: int, khat: np.ndarray) -> np.ndarray:
    """Constants of :func:`_series_fast`, layout [kind, m, n]: 0, 1: the P̄ recurrence a_n^m and
    1/a_(n−1)^m; 2: the derivative factor (special.PB_*); 3: (2n+1) K̂_n^m; 4: √(n(n+1));
    5: √((2m+1)/(2m)) (n = 0); 6: 1/Π_(l≠j)(j−l) of the Lagrange weights (m = 0, n = j);
    7: 1/K̂_n^m."""
    key = (nb, mmax)
    if key not in _FC:
        c = np.zeros((8, mmax + 2, max(nb + 3, QTOP_POINTS)))
        c[0, :, :nb + 3] = PB_A[:mmax + 2, :nb + 3]
        c[1, :, :nb + 3] = PB_AINV[:mmax + 2, :nb + 3]
        c[2, :, :nb + 3] = PB_KD[:mmax + 2, :nb + 3]
        n = np.arange(nb + 3)
        c[3, :mmax + 1, :nb + 2] = (2 * n[:nb + 2] + 1) * khat[:mmax + 1, :nb + 2]
        c[4, :, :nb + 3] = np.sqrt(n * (n + 1.0))
        mm = np.arange(1, mmax + 2)
        c[5, 1:, 0] = np.sqrt((2 * mm + 1.0) / (2 * mm))
        for j in range(QTOP_POINTS):
            c[6, 0, j] = 1.0 / np.prod([j - l for l in range(QTOP_POINTS) if l != j])
        with np.errstate(divide="ignore"):
            c[7, :mmax + 1, :nb + 2] = np.where(khat[:mmax + 1, :nb + 2] != 0,
                                                 1.0 / khat[:mmax + 1, :nb + 2], 0.0)
        _FC[key] = c
    return _FC[key]


@njit(cache=True)
def _segment(x, y, z, s1, t, sp, ex, ez, vconv, vmode, hist_t, hist, head, count, nb, mmax,
             khat, imh, glt, glw, lu, lw, w, reverse=False, fast=False):
    """−∫₀^s₁ ∇Φ_p(x + s e, t − s/V) ds for pressure set sp, along a segment wholly above or
    wholly below the plane (below: Φ_p odd in z, so ∇Φ_p(x, y, −z) = (−∂x, −∂y, ∂z)Φ_p(x, y, z)).
    Gauss-Legendre in u, s = s₁u² (reverse: s = s₁(1 − u²), nodes crowded at the far end, where
    a line from below meets the plane, possibly at the rim); 12 nodes if the segment passes near
    the rim or is reversed (below the plane), else 6.
    The history holds τ̂; Φ_p = Σ (τ̂/V) Φ uses today's mass flow (V_T for (0,1), vmode for the
    rest), the same V as the convection speed of the characteristic.
    fast: :func:`_series_fast` and :func:`_coef_avg_fast` (w[15:]: memos, masks, Q̄ table)."""
    p, pt, sdp, q, dq, val, gr, gz, gt, trig, cv, cg, cp, wk, wsh = w[:15]
    memo, mact_p, qtab, lq, cst, col = w[15][2], w[17], w[18], w[19], w[20], w[21]
    lx = ly = lz = 0.0
    dmin = 1e300
    for j in range(9):
        sj = s1 * (j / 8.0) ** 2
        xj = x + sj * ex
        zj = z + sj * ez
        dmin = min(dmin, math.hypot(math.sqrt(xj * xj + y * y) - 1.0, zj))
    nodes, weights = (lu, lw) if (dmin < RIM_NEAR or reverse) else (LIFT_U6, LIFT_W6)
    ub = 0.0
    for g in range(nodes.shape[0]):
        s = s1 * nodes[g] * nodes[g]
        # the pressure acted on the fluid now at x when it was at x + s e, at t − s/V: averaged
        # over the node's cell (product integration; the geometry varies slowly along it)
        s_lo = s1 * ub * ub
        ub += weights[g]
        s_hi = s1 * ub * ub
        if reverse:
            s, s_lo, s_hi = s1 - s, s1 - s_hi, s1 - s_lo
        zs = z + s * ez
        if fast:
            _coef_avg_fast(hist_t, hist, head, count, t - s_hi / vconv, t - s_lo / vconv, sp, wsh,
                           vconv, vmode, cp, memo)
            gx, gy, gzz = _series_fast(x + s * ex, y, abs(zs), cp, cp, False, mact_p, nb, mmax,
                                       cst, qtab, col, lq)
        else:
            _coef_avg(hist_t, hist, head, count, t - s_hi / vconv, t - s_lo / vconv, sp, wsh, cp)
            for gg in range(cp.shape[0]):
                for mm in range(cp.shape[1]):
                    for kk in range(cp.shape[2]):
                        cp[gg, mm, kk] /= vmode
            cp[0, 0, 1] *= vmode / vconv
            cpsi, spsi = _basis(x + s * ex, y, abs(zs), nb, mmax, khat, imh, glt, glw,
                                p, pt, sdp, q, dq, val, gr, gz, gt, trig, wk)
            gx, gy, gzz = _contract(cp, cp, nb, mmax, cpsi, spsi, val, gr, gz, gt, trig, False)
        if zs < 0.0:
            gx, gy = -gx, -gy
        f = 2.0 * s1 * nodes[g] * weights[g]
        lx -= f * gx
        ly -= f * gy
        lz -= f * gzz
    return lx, ly, lz


@njit(cache=True)
def _lifted(x, y, z, t, t_rest, fwd, ex, ez, zlift, vconv, vmode, hist_t, hist, head, count, nb, mmax,
            khat, imh, glt, glw, lu, lw, w, fast=False):
    """ℓ at a point with z ≥ 0 for the forward (fwd) or adjoint field at time t (module doc).
    If the fluid was at rest before t_rest, the characteristic starts at x + V(t − t_rest)e."""
    p, pt, sdp, q, dq, val, gr, gz, gt, trig, cv, cg, cp, wk, wsh = w[:15]
    sv, sg, sp = (0, 1, 4) if fwd else (2, 3, 5)
    lx = ly = lz = 0.0
    s1 = 0.0
    if z < zlift:
        s1 = min((zlift - z) / ez, max(0.0, vconv * (t - t_rest)))
        lx, ly, lz = _segment(x, y, z, s1, t, sp, ex, ez, vconv, vmode, hist_t, hist, head, count, nb,
                              mmax, khat, imh, glt, glw, lu, lw, w, False, fast)
    if fast:
        memo, mact_s, qtab, lq, cst, col = w[15], w[16], w[18], w[19], w[20], w[21]
        _coef_at_memo(hist_t, hist, head, count, t - s1 / vconv, sv, wsh, cv, memo[0])
        _coef_at_memo(hist_t, hist, head, count, t - s1 / vconv, sg, wsh, cg, memo[1])
        a, b, c = _series_fast(x + s1 * ex, y, z + s1 * ez, cv, cg, True, mact_s, nb, mmax, cst,
                               qtab, col, lq)
        return lx + a, ly + b, lz + c
    _coef_at(hist_t, hist, head, count, t - s1 / vconv, sv, wsh, cv)
    _coef_at(hist_t, hist, head, count, t - s1 / vconv, sg, wsh, cg)
    cpsi, spsi = _basis(x + s1 * ex, y, z + s1 * ez, nb, mmax, khat, imh, glt, glw,
                        p, pt, sdp, q, dq, val, gr, gz, gt, trig, wk)
    a, b, c = _contract(cv, cg, nb, mmax, cpsi, spsi, val, gr, gz, gt, trig, True)
    return lx + a, ly + b, lz + c


@njit(cache=True, nogil=True)
def field_kernel(pts, chi, vconv, vmode, t, t_rest, zlift, below, hist_t, hist, head, count, nb, mmax,
                 khat, imh, glt, glw, lu, lw, wsh, out, qtab=None, cst=None, fast=False):
    """ℓ at points pts[i, xyz] (W frame, /R) into out[i, xyz] (Peters' sign, /ΩR).
    hist[time, set, group, m, k] coefficient snapshots at times hist_t (ring buffer from head,
    count entries); nb = highest basis index k; vconv = convection speed V_T (/ΩR), vmode = mass
    flow of the other pressure modes; t_rest: the
    fluid was at rest before it (−inf: the oldest snapshot stands for all earlier times);
    below = 0: Fei's adjoint formula; 1: the characteristic (the disk-plane value at the foot of
    the free-stream line, delayed, plus the delayed pressure integral below the plane);
    wsh[m]: fixed-frame frequency of harmonic m, in which frame hist holds it (model.py).
    fast: the fused series with the tabulated Q̄ (qtab = special.qbar_top_table(nb, mmax),
    cst = fast_constants(nb, mmax, khat)),
    harmonics that are zero in the whole history skipped, delayed coefficients memoised;
    otherwise the exact reference evaluation (_basis, _contract, _coef_avg)."""
    ex = -math.sin(chi)
    ez = math.cos(chi)
    shp = (mmax + 2, nb + 2)
    w = (np.zeros(shp), np.zeros(shp), np.zeros(shp), np.zeros(shp), np.zeros(shp),
         np.zeros(shp), np.zeros(shp), np.zeros(shp), np.zeros(shp), np.zeros((2, mmax + 1)),
         np.zeros(hist.shape[2:]), np.zeros(hist.shape[2:]), np.zeros(hist.shape[2:]),
         np.zeros((4, 64)), wsh, np.full((3, 3), np.nan), np.ones(mmax + 1, np.int64),
         np.ones(mmax + 1, np.int64), qtab if fast else np.zeros((1, 1, 1)), np.zeros(QTOP_POINTS),
         cst if fast else np.zeros((1, 1, 1)), np.zeros((8, nb + 3)))
    if fast:
        _active_m(hist, count, 0, 4, w[16])
        _active_m(hist, count, 4, 8, w[17])
    for i in range(pts.shape[0]):
        x, y, z = pts[i, 0], pts[i, 1], pts[i, 2]
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            out[i, 0] = out[i, 1] = out[i, 2] = 0.0   # at infinity (NaN is rejected upstream)
            continue
        if z >= 0.0:
            a, b, c = _lifted(x, y, z, t, t_rest, True, ex, ez, zlift, vconv, vmode, hist_t, hist, head, count,
                              nb, mmax, khat, imh, glt, glw, lu, lw, w, fast)
        else:
            s0 = -z / ez
            sa = vconv * (t - t_rest)
            if below == 1 and sa >= s0:
                x0 = x + s0 * ex
                a, b, c = _lifted(x0, y, 0.0, t - s0 / vconv, t_rest, True, ex, ez, zlift, vconv,
                                  vmode, hist_t, hist, head, count, nb, mmax, khat, imh, glt, glw,
                                  lu, lw, w, fast)
                # near part (last 2R, nodes crowded at the plane) and far part, separately
                sf = max(0.0, s0 - 2.0)
                a2, b2, c2 = _segment(x + sf * ex, y, z + sf * ez, s0 - sf, t - sf / vconv, 4, ex,
                                      ez, vconv, vmode, hist_t, hist, head, count, nb, mmax, khat,
                                      imh, glt, glw, lu, lw, w, True, fast)
                a, b, c = a + a2, b + b2, c + c2
                if sf > 0.0:
                    a2, b2, c2 = _segment(x, y, z, sf, t, 4, ex, ez, vconv, vmode, hist_t, hist,
                                          head, count, nb, mmax, khat, imh, glt, glw, lu, lw,
                                          w, True, fast)
                    a, b, c = a + a2, b + b2, c + c2
            elif sa < s0:
                # the fluid at x was still below the plane at t_rest (the wake front has not
                # reached it): only the pressure it met on x → x + sa e, integrated directly
                a, b, c = _segment(x, y, z, sa, t, 4, ex, ez, vconv, vmode, hist_t, hist, head, count,
                                   nb, mmax, khat, imh, glt, glw, lu, lw, w, False, fast)
            else:
                a3, b3, c3 = _lifted(-x, -y, -z, t, t_rest, False, ex, ez, zlift, vconv, vmode, hist_t,
                                     hist, head, count, nb, mmax, khat, imh, glt, glw, lu, lw, w, fast)
                x0 = x + s0 * ex
                td = t - s0 / vconv
                a, b, c = _lifted(x0, y, 0.0, td, t_rest, True, ex, ez, zlift, vconv, vmode, hist_t, hist,
                                  head, count, nb, mmax, khat, imh, glt, glw, lu, lw, w, fast)
                a2, b2, c2 = _lifted(-x0, -y, 0.0, td, t_rest, False, ex, ez, zlift, vconv, vmode, hist_t,
                                     hist, head, count, nb, mmax, khat, imh, glt, glw, lu, lw, w, fast)
                a, b, c = a + a2 - a3, b + b2 - b3, c + c2 - c3
        out[i, 0] = a
        out[i, 1] = b
        out[i, 2] = c


def field_lambda(model, pts_w: np.ndarray, zlift: float = 1.0,
                 n_lift: int | None = None, below: str = "characteristic",
                 exact: bool = False) -> np.ndarray:
    """ℓ (Peters' sign, /ΩR) of ``model`` (a FiniteStateInflow) at points pts_w[i, xyz]
    (W frame, /R). NaN points raise; points at infinity give 0. exact=True: the reference
    evaluation (Q̄ by Miller's recursion at every node) instead of the fast one (tabulated top
    Q̄, same quadrature and delays; agrees to ~1e-10 of the disk-centre inflow)."""
    pts = np.ascontiguousarray(np.asarray(pts_w, float).reshape(-1, 3))
    if np.isnan(pts).any():
        bad = int(np.nonzero(np.isnan(pts).any(axis=1))[0][0])
        raise ValueError(f"field point {bad} is NaN: {pts[bad]}; give finite coordinates")
    if not zlift >= 0:
        raise ValueError(f"zlift must be >= 0, got {zlift}")
    lu, lw = (LIFT_U, LIFT_W) if n_lift is None else _gl01(n_lift)
    model.sync_history()
    nb = model.kb - 1
    kh, imh = model_tables(model)
    out = np.empty_like(pts)
    vt, vm = model.field_speeds()
    if below not in ("fei", "characteristic"):
        raise ValueError(f"below must be 'fei' or 'characteristic', got {below!r}")
    if below == "fei" and not model.adjoint_sets:
        raise ValueError("below = 'fei' reads the adjoint coefficient sets, which this model does "
                         "not form (adjoint_sets = False: its component has below = "
                         "'characteristic')")
    args = (model.chi, vt, vm, model.t, model.t_rest, zlift, 0 if below == "fei" else 1,
            model.hist_t, model.hist, model.hist_head, model.hist_count, nb, model.mmax, kh, imh,
            GL_T, GL_W, lu, lw, np.asarray(model.wshift, float))
    tail = (None if exact else qbar_top_table(nb, model.mmax),
            None if exact else fast_constants(nb, model.mmax, kh), not exact)
    chunks = _chunks(len(pts))
    if len(chunks) == 1:
        field_kernel(pts, *args, out, *tail)
    else:     # every point is independent: the same numbers for any split (numba threads)
        list(_pool().map(lambda c: field_kernel(pts[c], *args, out[c], *tail), chunks))
    return out


PARALLEL_MIN_POINTS = 64     # below this a second thread costs more than it saves
_POOL = None


def _chunks(n: int) -> list[slice]:
    """Contiguous chunks of n points, one per numba thread (numba.get_num_threads(): the study's
    workers set NUMBA_NUM_THREADS = 1, so processes and threads do not oversubscribe)."""
    threads = numba.get_num_threads()
    if threads <= 1 or n < PARALLEL_MIN_POINTS:
        return [slice(0, n)]
    edges = np.linspace(0, n, threads + 1).astype(int)
    return [slice(a, b) for a, b in zip(edges[:-1], edges[1:])]


def _pool():
    """One thread pool per numba thread count (numba.set_num_threads may change it)."""
    global _POOL
    n = numba.get_num_threads()
    if _POOL is None or _POOL[0] != n:
        from concurrent.futures import ThreadPoolExecutor
        _POOL = (n, ThreadPoolExecutor(max_workers=n, thread_name_prefix="inflow-field"))
    return _POOL[1]


def _gl01(n):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


_KH: dict = {}


def model_tables(model):
    """K̂[m, k] up to k = kb + 1 and I_m(π/2) for the model's basis size."""
    from .special import khat_table, im_half_pi_table
    key = (model.kb, model.mmax)
    if key not in _KH:
        _KH[key] = (khat_table(model.kb + 1, model.mmax + 1), im_half_pi_table(model.mmax + 1))
    return _KH[key]
