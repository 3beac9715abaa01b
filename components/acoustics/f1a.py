"""Farassat Formulation 1A kernels in the source-time-dominant (advanced time) algorithm.

Each source sample at source time tau reaches an observer at t = tau + |x(t) - y(tau)|/c; the
observer moves at a constant velocity u from its position x0 at time t_ref (u = 0: fixed), so
the arrival time is the root of a quadratic (exact). The sample's pressure is then deposited on
a uniform observer-time grid t_j = g0 + j*gdt by 4-point Lagrange interpolation between the
arrival times of consecutive samples of the same source (arrival times are monotonic for a
subsonic source).

Formulas (DESIGN.md §5.5; Farassat, NASA TM-2007-214853 eqs. 5-6 (F1A); Lopes 2016 compact
thickness), all at fixed observer position x, dots = d/dtau:
  M_r = r_hat.v/c,   Farassat's Mdot_r = r_hat.(dM/dtau) = r_hat.a/c (r_hat held fixed),
  the full derivative dM_r/dtau = r_hat.a/c + c (M_r^2 - M^2)/r
  4 pi p_L = l_dot_r/(c r (1-M_r)^2) + (l_r - l_M)/(r^2 (1-M_r)^2)
             + l_r (r Mdot_r + c M_r - c M^2)/(c r^2 (1-M_r)^3)   (l = f dr, N; l_dot_r = r_hat.dl/dtau)
  4 pi p_T = rho0 V d^2/dt^2 [1/D],  D = r (1 - M_r),  d/dt = (r/D) d/dtau   (V = section area * dr)
           = rho0 V (r/D^4) (c M_r D' - r D'' + 3 r D'^2/D)
      D' = -c M_r + c M^2 - r r_hat.a/c,   D'' = -c dM_r/dtau + 3 v.a/c - r r_hat.j/c
  panel thickness (non-compact): 4 pi p_T = rho0 [(a.n + v.n_dot) dS/(r (1-M_r)^2)
             + (v.n) dS (r Mdot_r + c M_r - c M^2)/(r^2 (1-M_r)^3)]

Source kinds: KIND_COMPACT (q1 = force per span on the fluid f, q2 = df/dtau, s1 = V, s2 = dr;
thickness and loading), KIND_PANEL (q1 = outward unit normal n, q2 = dn/dtau, s1 = dS, s2
unused; thickness only).

Status codes written per observer: 0 ok, 1 supersonic source (|M| >= 1, F1A singular),
2 observer on a source (r below 1e-9 m).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

KIND_COMPACT = 0
KIND_PANEL = 1
FOUR_PI = 4.0 * math.pi
R_MIN = 1e-9


@njit(cache=True)
def _arrival(x0, u, t_ref, tau, y, c, out_r):
    """Arrival time of a signal emitted at (tau, y) at an observer x(t) = x0 + u (t - t_ref);
    writes the vector x(t) - y into out_r[3]; returns (t, r)."""
    d0 = x0[0] + u[0] * (tau - t_ref) - y[0]
    d1 = x0[1] + u[1] * (tau - t_ref) - y[1]
    d2 = x0[2] + u[2] * (tau - t_ref) - y[2]
    du = d0 * u[0] + d1 * u[1] + d2 * u[2]
    dd = d0 * d0 + d1 * d1 + d2 * d2
    qa = c * c - (u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    # c^2 s^2 = |d + u s|^2  ->  (c^2 - u^2) s^2 - 2 (d.u) s - d^2 = 0, the positive root
    s = (du + math.sqrt(du * du + qa * dd)) / qa
    out_r[0] = d0 + u[0] * s
    out_r[1] = d1 + u[1] * s
    out_r[2] = d2 + u[2] * s
    return tau + s, c * s


@njit(cache=True)
def _sample(kind, rv, r, v, a, jk, q1, q2, s1, s2, rho0, c, out_p):
    """F1A pressures of one source sample at one observer: out_p[0] thickness, out_p[1]
    loading (Pa). Returns a status code."""
    M2 = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) / (c * c)
    if M2 >= 1.0:
        return 1
    if r < R_MIN:
        return 2
    rh0, rh1, rh2 = rv[0] / r, rv[1] / r, rv[2] / r
    Mr = (rh0 * v[0] + rh1 * v[1] + rh2 * v[2]) / c
    ra = rh0 * a[0] + rh1 * a[1] + rh2 * a[2]
    Mdot_r = ra / c
    om = 1.0 - Mr
    if kind == KIND_COMPACT:
        # loading, Farassat F1A (compact: l = f dr)
        lr = (q1[0] * rh0 + q1[1] * rh1 + q1[2] * rh2) * s2
        lM = (q1[0] * v[0] + q1[1] * v[1] + q1[2] * v[2]) * s2 / c
        ldr = (q2[0] * rh0 + q2[1] * rh1 + q2[2] * rh2) * s2
        pL = (ldr / (c * r * om * om) + (lr - lM) / (r * r * om * om)
              + lr * (r * Mdot_r + c * Mr - c * M2) / (c * r * r * om * om * om))
        out_p[1] = pL / FOUR_PI
        # thickness, Lopes 2016 compact form: rho0 V d2/dt2 (1/D)
        if s1 != 0.0:
            D = r * om
            rj = rh0 * jk[0] + rh1 * jk[1] + rh2 * jk[2]
            va = v[0] * a[0] + v[1] * a[1] + v[2] * a[2]
            Dd = -c * Mr + c * M2 - r * ra / c
            Ddd = -c * (Mdot_r + c * (Mr * Mr - M2) / r) + 3.0 * va / c - r * rj / c
            out_p[0] = rho0 * s1 * (r / D ** 4) * (c * Mr * Dd - r * Ddd + 3.0 * r * Dd * Dd / D) / FOUR_PI
        else:
            out_p[0] = 0.0
    else:
        vn = v[0] * q1[0] + v[1] * q1[1] + v[2] * q1[2]
        vn_dot = a[0] * q1[0] + a[1] * q1[1] + a[2] * q1[2] + v[0] * q2[0] + v[1] * q2[1] + v[2] * q2[2]
        out_p[0] = rho0 * s1 * (vn_dot / (r * om * om)
                                + vn * (r * Mdot_r + c * Mr - c * M2) / (r * r * om * om * om)) / FOUR_PI
        out_p[1] = 0.0
    return 0


@njit(cache=True)
def _deposit(tw, pw, g0, gdt, ng, acc, first, last):
    """Add the cubic (4-point Lagrange) interpolant through the samples (tw[i], pw[i, :]),
    i = 0..3, to acc[term, j] on grid times t_j in [tw[1], tw[2]) (and [tw[0], tw[1]) if
    ``first``; the closed [tw[2], tw[3]] if ``last``)."""
    lo = tw[0] if first else tw[1]
    hi = tw[3] if last else tw[2]
    j0 = max(0, int(math.ceil((lo - g0) / gdt)))
    j1 = min(ng - 1, int(math.floor((hi - g0) / gdt)))
    for j in range(j0, j1 + 1):
        t = g0 + j * gdt
        if t < lo or t > hi or (t == hi and not last):
            continue
        for i in range(4):
            w = 1.0
            for m in range(4):
                if m != i:
                    w *= (t - tw[m]) / (tw[i] - tw[m])
            acc[0, j] += w * pw[i, 0]
            acc[1, j] += w * pw[i, 1]


@njit(cache=True, parallel=True)
def advanced_time_pressure(kind, tau, y, v, a, jk, q1, q2, s1, s2, obs_x0, obs_u, t_ref,
                           rho0, c, g0, gdt, ng, out, status):
    """Batch advanced-time F1A.

    tau[n] source times (increasing, n >= 4); y, v, a, jk, q1, q2 [n, source, 3] positions,
    velocities, accelerations, jerks and the kind's vectors (see module doc); s1, s2 [source];
    obs_x0, obs_u [observer, 3] observer positions at t_ref and velocities; grid t_j = g0 + j gdt,
    j < ng. Adds into out[observer, term(0 thickness, 1 loading), j]; status[observer, 3] =
    (code, time index, source index) of the first failure. Parallel over observers only, each
    observer summed in a fixed order: results do not depend on the thread count.
    """
    n, ns = tau.shape[0], y.shape[1]
    for o in prange(obs_x0.shape[0]):
        tw = np.empty(4)
        pw = np.empty((4, 2))
        rv = np.empty(3)
        p = np.empty(2)
        for s in range(ns):
            for k in range(n):
                tk, r = _arrival(obs_x0[o], obs_u[o], t_ref, tau[k], y[k, s], c, rv)
                code = _sample(kind, rv, r, v[k, s], a[k, s], jk[k, s], q1[k, s], q2[k, s],
                               s1[s], s2[s], rho0, c, p)
                if code != 0 and status[o, 0] == 0:
                    status[o, 0], status[o, 1], status[o, 2] = code, k, s
                for i in range(3):
                    tw[i] = tw[i + 1]
                    pw[i, 0], pw[i, 1] = pw[i + 1, 0], pw[i + 1, 1]
                tw[3], pw[3, 0], pw[3, 1] = tk, p[0], p[1]
                if k >= 3:
                    _deposit(tw, pw, g0, gdt, ng, out[o], k == 3, k == n - 1)


@njit(cache=True, parallel=True)
def stream_step(tau, y, v, a, jk, f, fdot, vol, dr, obs_x0, obs_u, t_ref, rho0, c,
                tw, pw, count, g0, gdt, ng, acc, status):
    """One source-time sample of compact sources for the streaming component.

    y, v, a, jk, f, fdot [source, 3] at source time tau; vol, dr [source]; observers as in
    :func:`advanced_time_pressure`. State: tw[observer, source, 4] arrival times and
    pw[observer, source, 4, 2] pressures of the last four samples; ``count`` samples seen before
    this one. Adds into acc[observer, term, j]. Returns nothing; after the call every grid time
    below min over sources of tw[o, s, 2] is final for observer o (when count + 1 >= 4).
    """
    ns = y.shape[0]
    for o in prange(obs_x0.shape[0]):
        rv = np.empty(3)
        p = np.empty(2)
        for s in range(ns):
            tk, r = _arrival(obs_x0[o], obs_u[o], t_ref, tau, y[s], c, rv)
            code = _sample(KIND_COMPACT, rv, r, v[s], a[s], jk[s], f[s], fdot[s], vol[s], dr[s],
                           rho0, c, p)
            if code != 0 and status[o, 0] == 0:
                status[o, 0], status[o, 1], status[o, 2] = code, count, s
            for i in range(3):
                tw[o, s, i] = tw[o, s, i + 1]
                pw[o, s, i, 0], pw[o, s, i, 1] = pw[o, s, i + 1, 0], pw[o, s, i + 1, 1]
            tw[o, s, 3], pw[o, s, 3, 0], pw[o, s, 3, 1] = tk, p[0], p[1]
            if count >= 3:
                _deposit(tw[o, s], pw[o, s], g0, gdt, ng, acc[o], count == 3, False)


# ----- Python side: checks and the batch entry point ------------------------------------------
class AcousticsError(ValueError):
    """Bad input to the acoustics: the message names the input and what would be valid."""


def _raise_status(status, what, obs_names=None):
    bad = np.nonzero(status[:, 0])[0]
    if bad.size == 0:
        return
    o = int(bad[0])
    code, k, s = (int(x) for x in status[o])
    who = obs_names[o] if obs_names is not None else f"observer {o}"
    if code == 1:
        raise AcousticsError(
            f"{what}: source {s} is supersonic at source-time sample {k} (|M| >= 1): Formulation "
            f"1A is singular there (|M_r| can reach 1); only subsonic sources are valid")
    raise AcousticsError(
        f"{what}: {who} lies on source {s} (distance < {R_MIN} m) at source-time sample {k}; "
        f"move the observer off the blade")


def check_finite(name, arr, shape=None):
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if shape is not None and arr.shape != tuple(shape):
        raise AcousticsError(f"{name} has shape {arr.shape}; expected {tuple(shape)}")
    if arr.size == 0:
        raise AcousticsError(f"{name} is empty; give at least one value")
    if not np.all(np.isfinite(arr)):
        idx = np.argwhere(~np.isfinite(arr))[0]
        raise AcousticsError(f"{name} has a non-finite value (NaN or Inf) at index {tuple(idx)}")
    return arr


def uniform_grid(times):
    """(g0, gdt, n) of a uniformly spaced increasing time array (relative spacing error < 1e-6)."""
    t = check_finite("observer times", times)
    if t.ndim != 1:
        raise AcousticsError(f"observer times must be a 1-D array, got shape {t.shape}")
    if t.size == 1:
        return float(t[0]), 1.0, 1
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0 or np.max(np.abs(np.diff(t) - dt)) > 1e-6 * dt:
        raise AcousticsError("observer times must be increasing and uniformly spaced")
    return float(t[0]), float(dt), int(t.size)


def advanced_pressure(src, obs_x0, t_obs, rho0, c, obs_u=None, t_ref=0.0, what="acoustics"):
    """p[observer, term(0 thickness, 1 loading), time] on the uniform grid ``t_obs`` from the
    sampled sources ``src`` (a :class:`components.acoustics.sources.SampledSources`)."""
    obs_x0 = check_finite("observer positions", obs_x0)
    if obs_x0.ndim != 2 or obs_x0.shape[1] != 3:
        raise AcousticsError(f"observer positions must have shape (n_observers, 3), got {obs_x0.shape}")
    obs_u = np.zeros_like(obs_x0) if obs_u is None else check_finite("observer velocities", obs_u, obs_x0.shape)
    if np.any(np.sum(obs_u ** 2, axis=1) >= c * c):
        raise AcousticsError("observer velocities must be subsonic")
    if not (rho0 > 0 and c > 0):
        raise AcousticsError(f"air density and speed of sound must be positive, got {rho0}, {c}")
    g0, gdt, ng = uniform_grid(t_obs)
    if src.tau.size < 4:
        raise AcousticsError(f"{what}: need at least 4 source-time samples, got {src.tau.size}")
    out = np.zeros((obs_x0.shape[0], 2, ng))
    status = np.zeros((obs_x0.shape[0], 3), dtype=np.int64)
    advanced_time_pressure(src.kind, src.tau, src.y, src.v, src.a, src.jerk, src.q1, src.q2,
                           src.s1, src.s2, obs_x0, obs_u, float(t_ref), float(rho0), float(c),
                           g0, gdt, ng, out, status)
    _raise_status(status, what)
    return out
