"""Special functions of the finite-state inflow: normalised Legendre functions and ellipsoidal
coordinates (INFLOW-APPENDIX.md §1-2, DESIGN.md §5.3).

Conventions (no Condon-Shortley phase):
    P̄_n^m(ν)  = (−1)^m √((2n+1)(n−m)!/(n+m)!) P_n^m(ν),  ∫₀¹ (P̄_n^m)² dν = 1
    Q̄_n^m(iη) = Q_n^m(iη) / Q_n^m(i0)                     (Q̄ = 1 on the disk)
Ellipsoidal coordinates (z ≥ 0): r² = (1−ν²)(1+η²), z = νη.

Numerics of Q̄ (the forward recurrence in n is unstable for η ≳ 0.1 at high n because Q̄ is the
*minimal* solution of the three-term recurrence):
- small η (amplification (η+√(1+η²))^(2 n_top) < 1e5): forward recurrence from Q̄_m^m and
  Q̄_(m+1)^m;
- otherwise: Miller's backward recurrence started k = 20/asinh(η) indices above the top, normalised
  by Q̄_m^m.
Q̄_m^m has the closed form (from Q_m^m(z) ∝ (z²−1)^(m/2) ∫_z^∞ (t²−1)^(−m−1) dt, DLMF 14.6):
    Q̄_m^m(iη) = (1+η²)^(m/2) I_m(u₀)/I_m(π/2),  I_m(u₀) = ∫₀^u₀ sin^(2m)u du,  u₀ = acot η,
evaluated by Gauss-Legendre quadrature in a scaled form that cannot underflow.
Recurrences (checked against mpmath legenq type 3; ρ_n^m = iQ_n^m(0)/Q_(n−1)^m(0) = (n+m) K̂_n^m):
    Q̄_(n+1)^m = Q̄_(n−1)^m − (2n+1) K̂_n^m η Q̄_n^m
    dQ̄_n^m/dη = −[(n+1) η Q̄_n^m + Q̄_(n+1)^m / K̂_n^m] / (1+η²)
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

# Gauss-Legendre nodes on [0, 1] for I_m(u₀): to round-off for m ≤ 30 (tested vs mpmath)
_GL_X, _GL_W = np.polynomial.legendre.leggauss(36)
GL_T = 0.5 * (_GL_X + 1.0)
GL_W = 0.5 * _GL_W

NMAX_SUPPORTED = 40


def h_coef(n: int, m: int) -> float:
    """H_n^m = (n+m−1)!!(n−m−1)!! / ((n+m)!!(n−m)!!)  (DESIGN.md §5.3), for n ≥ m ≥ 0."""
    # product form avoids overflow of the double factorials at high n
    r = 1.0
    a, b = n + m, n - m
    while a > 0 or b > 0:
        if a > 0:
            r *= (a - 1) / a if a > 1 else 1.0
            a -= 2
        if b > 0:
            r *= (b - 1) / b if b > 1 else 1.0
            b -= 2
    return r


def khat_coef(n: int, m: int) -> float:
    """K̂_n^m = (π/2)^((−1)^(n+m)) H_n^m  (INFLOW-APPENDIX.md §2)."""
    return (math.pi / 2) ** (1 if (n + m) % 2 == 0 else -1) * h_coef(n, m)


def khat_table(nmax: int, mmax: int) -> np.ndarray:
    """K̂[m, n] for 0 ≤ m ≤ mmax, m ≤ n ≤ nmax (zero elsewhere)."""
    k = np.zeros((mmax + 1, nmax + 1))
    for m in range(mmax + 1):
        for n in range(m, nmax + 1):
            k[m, n] = khat_coef(n, m)
    return k


def im_half_pi_table(mmax: int) -> np.ndarray:
    """I_m(π/2) = ∫₀^(π/2) sin^(2m) u du = (π/2)(2m−1)!!/(2m)!! for 0 ≤ m ≤ mmax."""
    out = np.empty(mmax + 1)
    v = math.pi / 2
    for m in range(mmax + 1):
        if m > 0:
            v *= (2 * m - 1) / (2 * m)
        out[m] = v
    return out


MBIG, NBIG = NMAX_SUPPORTED + 2, 520


def _khat_big() -> np.ndarray:
    """K̂_n^m for m < MBIG, n < NBIG (Miller's recursion starts far above the top index), by
    K̂_(n+1)^m = 1 / (((n+1)² − m²) K̂_n^m) from the diagonal K̂_m^m."""
    out = np.zeros((MBIG, NBIG))
    for m in range(MBIG):
        out[m, m] = khat_coef(m, m)
        for n in range(m, NBIG - 1):
            out[m, n + 1] = 1.0 / (((n + 1.0) ** 2 - m * m) * out[m, n])
    return out


def _pbar_coefficients():
    """a_n^m = √((4n²−1)/(n²−m²)), 1/a_(n−1)^m and the derivative factor
    √((2n+1)(n+m)(n−m)/(2n−1)) for the P̄ recurrences (layout [m, n])."""
    a = np.zeros((MBIG + 1, MBIG + 2))
    ainv_prev = np.zeros_like(a)
    kd = np.zeros_like(a)
    for m in range(MBIG + 1):
        for n in range(m + 1, MBIG + 2):
            a[m, n] = math.sqrt((4.0 * n * n - 1.0) / (n * n - m * m))
            kd[m, n] = math.sqrt((2.0 * n + 1.0) * (n + m) * (n - m) / (2.0 * n - 1.0))
        for n in range(m + 2, MBIG + 2):
            ainv_prev[m, n] = 1.0 / a[m, n - 1]
    return a, ainv_prev, kd


KH_BIG = _khat_big()
PB_A, PB_AINV, PB_KD = _pbar_coefficients()


@njit(cache=True)
def ellipsoidal(x, y, z):
    """(ν, η, ψ) of a point with z ≥ 0 (INFLOW-APPENDIX.md §1, round-off safe branches).
    Returns ν ≥ 0, η ≥ 0, ψ = atan2(y, x)."""
    s = x * x + y * y + z * z
    a = 1.0 - s
    d = math.sqrt(a * a + 4.0 * z * z)
    if a >= 0.0:
        nu2 = 0.5 * (a + d)
        eta2 = 2.0 * z * z / (d + a) if d + a > 0.0 else 0.0
    else:
        nu2 = 2.0 * z * z / (d - a)
        eta2 = 0.5 * (d - a)
    nu = math.sqrt(min(nu2, 1.0))
    return nu, math.sqrt(eta2), math.atan2(y, x)


@njit(cache=True)
def pbar_table(nu, nmax, mmax, p, pt, sdp):
    """Normalised Legendre functions of the first kind at ν ∈ [0, 1].

    Layouts [m, n], shape at least (mmax + 2, nmax + 1); entries with n < m are left untouched:
      p[m, n]   = P̄_n^m(ν)
      pt[m, n]  = P̄_n^m(ν) / s,  s = √(1−ν²)   (m ≥ 1; regular on the axis ν = 1)
      sdp[m, n] = s dP̄_n^m/dν                  (regular everywhere, m ≤ mmax)
    Recurrences: standard fully normalised (sectoral, then three-term in n); derivatives from
    (1−ν²) dP_n^m/dν = −nν P_n^m + (n+m) P_(n−1)^m and, for m = 0, dP̄_n^0/dν = √(n(n+1)) P̄_n^1/s.
    """
    s = math.sqrt(max(0.0, 1.0 - nu * nu))
    mtop = mmax + 1
    diag_t = 1.0  # P̄_m^m / s for m ≥ 1 (starts as P̄_0^0 = 1 before the first multiply)
    for m in range(0, mtop + 1):
        if m == 0:
            d0 = 1.0
            dt0 = 0.0
        else:
            if m == 1:
                diag_t = math.sqrt(1.5)
            else:
                diag_t *= math.sqrt((2.0 * m + 1.0) / (2.0 * m)) * s
            dt0 = diag_t
            d0 = diag_t * s
        if m > nmax:
            break
        p[m, m] = d0
        pt[m, m] = dt0
        if m + 1 <= nmax:
            c = math.sqrt(2.0 * m + 3.0)
            p[m, m + 1] = c * nu * d0
            pt[m, m + 1] = c * nu * dt0
        for n in range(m + 2, nmax + 1):
            an = PB_A[m, n]
            ai = PB_AINV[m, n]
            p[m, n] = an * (nu * p[m, n - 1] - p[m, n - 2] * ai)
            pt[m, n] = an * (nu * pt[m, n - 1] - pt[m, n - 2] * ai)
    for m in range(0, min(mmax, nmax) + 1):
        for n in range(m, nmax + 1):
            if m == 0:
                sdp[0, n] = math.sqrt(n * (n + 1.0)) * p[1, n] if n >= 1 else 0.0
            else:
                prev = pt[m, n - 1] if n > m else 0.0
                sdp[m, n] = -n * nu * pt[m, n] + PB_KD[m, n] * prev


@njit(cache=True)
def _qmm_all(eta, mmax, im_half_pi, gl_t, gl_w, qmm, dqmm, r2, pw):
    """Q̄_m^m(iη) and dQ̄_m^m/dη for m = 0 … mmax (module docstring), η > 0, into qmm, dqmm.
    J_m = ∫₀¹ (sin(u₀t)/sin u₀)^(2m) dt by Gauss-Legendre; the powers are running products."""
    u0 = math.atan2(1.0, eta)
    su0 = math.sin(u0)
    npt = gl_t.shape[0]
    for i in range(npt):
        ratio = math.sin(u0 * gl_t[i]) / su0
        r2[i] = ratio * ratio
        pw[i] = gl_w[i]
    opq = 1.0 + eta * eta
    sq = math.sqrt(opq)
    fac = 1.0
    for m in range(mmax + 1):
        if m > 0:
            for i in range(npt):
                pw[i] *= r2[i]
            fac /= sq
        j = 0.0
        for i in range(npt):
            j += pw[i]
        scale = fac / im_half_pi[m]
        q = u0 * j * scale
        qmm[m] = q
        dqmm[m] = (m * eta * q - scale) / opq


@njit(cache=True)
def qbar_table(eta, nmax, mmax, khat, im_half_pi, gl_t, gl_w, q, dq, work):
    """Normalised Legendre functions of the second kind Q̄_n^m(iη) and dQ̄_n^m/dη, η ≥ 0.

    khat[m, n] = K̂_n^m for n ≤ nmax + 1 (shape (≥ mmax+1, ≥ nmax+2)); im_half_pi[m] = I_m(π/2).
    Layouts [m, n], shape at least (mmax + 1, nmax + 2): q[m, n] for m ≤ n ≤ nmax + 1 and
    dq[m, n] for m ≤ n ≤ nmax (entries with n < m untouched). work: scratch of shape
    (4, ≥ max(len(gl_t), mmax + 1)).
    """
    ntop = nmax + 1
    qmm_all = work[2]
    dqmm_all = work[3]
    if eta > 0.0:
        _qmm_all(eta, mmax, im_half_pi, gl_t, gl_w, qmm_all, dqmm_all, work[0], work[1])
    for m in range(0, mmax + 1):
        if m > ntop:
            break
        if eta == 0.0:
            for n in range(m, ntop + 1):
                q[m, n] = 1.0
            for n in range(m, nmax + 1):
                dq[m, n] = -1.0 / khat[m, n]
            continue
        qmm, dqmm = qmm_all[m], dqmm_all[m]
        opq = 1.0 + eta * eta
        if 2.0 * ntop * math.asinh(eta) < 11.5:
            # forward recurrence: round-off grows like (η+√(1+η²))^(2n) relative to Q̄_n, here
            # below 1e5, i.e. relative error < 1e-11 up to the top index
            q[m, m] = qmm
            if m + 1 <= ntop:
                # Q̄_(m+1)^m = −K̂_m^m [(1+η²) dQ̄_m^m/dη + (m+1) η Q̄_m^m]
                q[m, m + 1] = -khat[m, m] * (opq * dqmm + (m + 1.0) * eta * qmm)
            for n in range(m + 1, ntop):
                q[m, n + 1] = q[m, n - 1] - (2.0 * n + 1.0) * khat[m, n] * eta * q[m, n]
        else:
            # Miller's backward recurrence from k extra indices, normalised by Q̄_m^m;
            # Q̄_(n−1) = Q̄_(n+1) + (2n+1) K̂_n η Q̄_n with K̂ from the precomputed table
            k = int(20.0 / math.asinh(eta)) + 4
            nstart = min(ntop + k, NBIG - 1)
            hi = 0.0
            mid = 1e-280
            for n in range(nstart, m, -1):
                low = hi + (2.0 * n + 1.0) * KH_BIG[m, n] * eta * mid
                hi = mid
                mid = low
                if n - 1 <= ntop:
                    q[m, n - 1] = mid
                    if n <= ntop:
                        q[m, n] = hi
                if abs(mid) > 1e250:
                    mid *= 1e-250
                    hi *= 1e-250
                    for i in range(n - 1, ntop + 1):
                        if i >= m:
                            q[m, i] *= 1e-250
            f = qmm / q[m, m]
            for i in range(m, ntop + 1):
                q[m, i] *= f
        for n in range(m, nmax + 1):
            dq[m, n] = -((n + 1.0) * eta * q[m, n] + q[m, n + 1] / khat[m, n]) / opq


# ---------------------------------------------------------------- convenience (not hot paths)
def pbar(n: int, m: int, nu) -> np.ndarray:
    """P̄_n^m(ν) for an array of ν (slow, for tests and plots)."""
    nu = np.atleast_1d(np.asarray(nu, float))
    out = np.empty_like(nu)
    shape = (m + 2, n + 1)
    p, pt, sdp = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    for i, v in enumerate(nu):
        pbar_table(float(v), n, m, p, pt, sdp)
        out[i] = p[m, n]
    return out


_TABLES: dict = {}


def _tables(nmax: int):
    if nmax not in _TABLES:
        _TABLES[nmax] = (khat_table(nmax + 2, nmax + 1), im_half_pi_table(nmax + 1))
    return _TABLES[nmax]


def _qbar_values(n: int, m: int, eta, derivative: bool) -> np.ndarray:
    """Q̄_n^m(iη) or dQ̄_n^m/dη for an array of η ≥ 0 through :func:`qbar_table` (slow)."""
    if not 0 <= m <= n <= NMAX_SUPPORTED:
        raise ValueError(f"qbar: need 0 <= m <= n <= {NMAX_SUPPORTED}, got n={n}, m={m}")
    eta = np.atleast_1d(np.asarray(eta, float))
    if np.any(~np.isfinite(eta)) or np.any(eta < 0):
        raise ValueError("qbar: η must be finite and ≥ 0")
    kh, imh = _tables(n)
    q = np.zeros((m + 1, n + 2))
    dq = np.zeros((m + 1, n + 2))
    work = np.zeros((4, 64))
    out = np.empty_like(eta)
    for i, e in enumerate(eta):
        qbar_table(float(e), n, m, kh, imh, GL_T, GL_W, q, dq, work)
        out[i] = dq[m, n] if derivative else q[m, n]
    return out


def qbar(n: int, m: int, eta) -> np.ndarray:
    """Q̄_n^m(iη) for an array of η ≥ 0 (slow, for tests and plots)."""
    return _qbar_values(n, m, eta, derivative=False)


def dqbar(n: int, m: int, eta) -> np.ndarray:
    """dQ̄_n^m/dη for an array of η ≥ 0 (slow, for tests)."""
    return _qbar_values(n, m, eta, derivative=True)


# ---------------------------------------------------------------- fast Q̄ (field.py hot path)
# Q̄_n^m at the top two indices from a table in θ = atan η, then the backward recurrence (stable:
# Q̄ is its dominant solution going down), instead of Miller's recursion from k ≫ n and the
# quadrature of Q̄_m^m. Tabulated: g_j^m(θ) = Q̄_(ntop−j)^m(i tan θ) / cos^(ntop−j+1) θ, smooth
# on [0, π/2] (analytic in η and in cot²θ at η → ∞, where Q̄_n ∝ η^(−n−1)).
QTOP_PANELS = 1024
QTOP_POINTS = 8          # local Lagrange interpolation on the uniform θ grid (degree 7)
_QTOP: dict = {}


def qbar_top_table(nmax: int, mmax: int, n_panels: int = QTOP_PANELS) -> np.ndarray:
    """g[i, m, j] = Q̄_(ntop−j)^m(i η_i)(1+η_i²)^((ntop−j+1)/2), ntop = nmax + 1, j = 0, 1, at
    θ_i = i (π/2)/n_panels, η_i = tan θ_i (η = 1e7 for θ = π/2), from :func:`qbar_table`."""
    ntop = nmax + 1
    if mmax > ntop - 1:
        raise ValueError(f"qbar_top_table: need mmax <= nmax, got mmax={mmax}, nmax={nmax}")
    key = (nmax, mmax, n_panels)
    if key not in _QTOP:
        kh, imh = khat_table(ntop + 1, mmax), im_half_pi_table(mmax)
        q = np.zeros((mmax + 1, ntop + 2))
        dq = np.zeros_like(q)
        work = np.zeros((4, 64))
        th = np.linspace(0.0, 0.5 * math.pi, n_panels + 1)
        eta = np.tan(th)
        eta[-1] = 1e7
        g = np.zeros((n_panels + 1, mmax + 1, 2))
        for i, e in enumerate(eta):
            qbar_table(float(e), ntop, mmax, kh, imh, GL_T, GL_W, q, dq, work)
            for j in range(2):
                g[i, :, j] = q[:, ntop - j] * (1.0 + e * e) ** (0.5 * (ntop - j + 1))
        _QTOP[key] = g
    return _QTOP[key]


@njit(cache=True)
def qbar_fast(eta, nmax, mmax, khat, gtab, mact, q, dq, lw):
    """As :func:`qbar_table` (same layouts, q up to nmax + 1, dq up to nmax) for the harmonics
    with mact[m] != 0, from the table g = :func:`qbar_top_table` (nmax, mmax). lw: scratch
    (≥ QTOP_POINTS)."""
    ntop = nmax + 1
    npan = gtab.shape[0] - 1
    npt = lw.shape[0]
    th = math.atan(eta)
    tt = th * (npan / (0.5 * math.pi))
    i0 = min(max(int(tt) - npt // 2 + 1, 0), npan + 1 - npt)
    x = tt - i0
    for j in range(npt):
        wj = 1.0
        for l in range(npt):
            if l != j:
                wj *= (x - l) / (j - l)
        lw[j] = wj
    opq = 1.0 + eta * eta
    c = 1.0 / math.sqrt(opq)
    c1 = c ** ntop           # cos^(ntop) θ, for j = 1
    c0 = c1 * c
    for m in range(mmax + 1):
        if mact[m] == 0:
            continue
        a = 0.0
        b = 0.0
        for j in range(npt):
            a += lw[j] * gtab[i0 + j, m, 0]
            b += lw[j] * gtab[i0 + j, m, 1]
        q[m, ntop] = a * c0
        q[m, ntop - 1] = b * c1
        for n in range(ntop - 1, m, -1):
            q[m, n - 1] = q[m, n + 1] + (2.0 * n + 1.0) * khat[m, n] * eta * q[m, n]
        for n in range(m, nmax + 1):
            dq[m, n] = -((n + 1.0) * eta * q[m, n] + q[m, n + 1] / khat[m, n]) / opq
