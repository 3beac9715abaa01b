"""Farassat Formulation 1A kernels in the source-time-dominant (advanced time) algorithm.

Each source sample at source time tau reaches an observer at t = tau + |x(t) - y(tau)|/c; the
observer moves at a constant velocity u from its position x0 at time t_ref (u = 0: fixed), so
the arrival time is the root of a quadratic (exact). The sample's pressure is then deposited on
a uniform observer-time grid t_j = g0 + j*gdt by 4-point Lagrange interpolation between the
arrival times of consecutive samples of the same source (arrival times are monotonic for a
subsonic source).

Formulas (DESIGN.md §5.5; seed 000 §3, Formulation 1A as written after its eq. 1, from Brentner &
Farassat; Farassat, NASA TM-2007-214853; Lopes 2016 compact thickness, re-derived here as
rho0 V d2/dt2 [1/(r (1 - M_r))] of a moving point volume), at fixed observer position x, dots = d/dtau:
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
INV_FOUR_PI = 1.0 / FOUR_PI
R_MIN = 1e-9


@njit(cache=True, inline="always")
def _geometry(k, m, tau_k, x0, x1, x2, u0, u1, u2, dref, qa, iqa, y, v, a, c, ic):
    """Arrival and source-observer geometry of sample [k, m] (arrays [n, xyz, source]).
    Arrival: c^2 s^2 = |d + u s|^2, d = x(tau) - y  ->  (c^2 - u^2) s^2 - 2 (d.u) s - d^2 = 0."""
    d0 = x0 + u0 * dref - y[k, 0, m]
    d1 = x1 + u1 * dref - y[k, 1, m]
    d2 = x2 + u2 * dref - y[k, 2, m]
    du = d0 * u0 + d1 * u1 + d2 * u2
    dd = d0 * d0 + d1 * d1 + d2 * d2
    sd = (du + math.sqrt(du * du + qa * dd)) * iqa
    r0, r1, r2 = d0 + u0 * sd, d1 + u1 * sd, d2 + u2 * sd
    r = c * sd
    v0, v1, v2 = v[k, 0, m], v[k, 1, m], v[k, 2, m]
    M2 = (v0 * v0 + v1 * v1 + v2 * v2) * ic * ic
    rv = r0 * v0 + r1 * v1 + r2 * v2
    D = r - rv * ic                          # r (1 - M_r)
    inv = 1.0 / (r * D)                      # one division gives 1/r and 1/(1 - M_r)
    ir = D * inv
    rh0, rh1, rh2 = r0 * ir, r1 * ir, r2 * ir
    ra = rh0 * a[k, 0, m] + rh1 * a[k, 1, m] + rh2 * a[k, 2, m]
    return tau_k + sd, r, rh0, rh1, rh2, M2, rv * ir * ic, ra, ir, r * r * inv, r * inv


@njit(cache=True, inline="always")
def _row(kind, k, tau_k, x0, x1, x2, u0, u1, u2, t_ref, y, v, a, jk, q1, q2, s1, s2, rho0, c,
         tk, pT, pL, bad):
    """Sample k of every source at one observer: arrival times tk[source] and pressures
    pT, pL[source] (Pa); bad[source] = M^2, + 4 if the observer is on the source
    (:func:`_status_code`). Source arrays are [n, xyz, source] (structure of arrays) and the
    kind test is outside the loops, so the loops over sources vectorize."""
    ic = 1.0 / c
    qa = c * c - (u0 * u0 + u1 * u1 + u2 * u2)
    iqa = 1.0 / qa
    dref = tau_k - t_ref
    if kind == KIND_COMPACT:
        for m in range(y.shape[2]):
            tk[m], r, rh0, rh1, rh2, M2, Mr, ra, ir, iom, iD = _geometry(
                k, m, tau_k, x0, x1, x2, u0, u1, u2, dref, qa, iqa, y, v, a, c, ic)
            bad[m] = M2 + (4.0 if r < R_MIN else 0.0)
            Mdot_r = ra * ic                         # Farassat: r_hat . dM/dtau
            # loading, Farassat F1A (compact: l = f dr)
            lr = (q1[k, 0, m] * rh0 + q1[k, 1, m] * rh1 + q1[k, 2, m] * rh2) * s2[m]
            lM = (q1[k, 0, m] * v[k, 0, m] + q1[k, 1, m] * v[k, 1, m] + q1[k, 2, m] * v[k, 2, m]) * s2[m] * ic
            ldr = (q2[k, 0, m] * rh0 + q2[k, 1, m] * rh1 + q2[k, 2, m] * rh2) * s2[m]
            pL[m] = iom * iom * ir * (ldr * ic + (lr - lM) * ir
                                      + lr * (r * Mdot_r + c * Mr - c * M2) * ir * iom * ic) * INV_FOUR_PI
            # thickness, Lopes 2016 compact form: rho0 V d2/dt2 (1/D), D = r (1 - M_r)
            rj = rh0 * jk[k, 0, m] + rh1 * jk[k, 1, m] + rh2 * jk[k, 2, m]
            va = v[k, 0, m] * a[k, 0, m] + v[k, 1, m] * a[k, 1, m] + v[k, 2, m] * a[k, 2, m]
            Dd = -c * Mr + c * M2 - r * ra * ic
            Ddd = -c * (Mdot_r + c * (Mr * Mr - M2) * ir) + (3.0 * va - r * rj) * ic
            pT[m] = (rho0 * s1[m] * r * iD * iD * iD * iD
                     * (c * Mr * Dd - r * Ddd + 3.0 * r * Dd * Dd * iD) * INV_FOUR_PI)
    else:
        for m in range(y.shape[2]):
            tk[m], r, rh0, rh1, rh2, M2, Mr, ra, ir, iom, iD = _geometry(
                k, m, tau_k, x0, x1, x2, u0, u1, u2, dref, qa, iqa, y, v, a, c, ic)
            bad[m] = M2 + (4.0 if r < R_MIN else 0.0)
            # panel thickness, Farassat F1A (q1 = n, q2 = dn/dtau, s1 = dS)
            vn = v[k, 0, m] * q1[k, 0, m] + v[k, 1, m] * q1[k, 1, m] + v[k, 2, m] * q1[k, 2, m]
            vn_dot = (a[k, 0, m] * q1[k, 0, m] + a[k, 1, m] * q1[k, 1, m] + a[k, 2, m] * q1[k, 2, m]
                      + v[k, 0, m] * q2[k, 0, m] + v[k, 1, m] * q2[k, 1, m] + v[k, 2, m] * q2[k, 2, m])
            pT[m] = (rho0 * s1[m] * iom * iom * ir
                     * (vn_dot + vn * (r * ra * ic + c * Mr - c * M2) * ir * iom) * INV_FOUR_PI)
            pL[m] = 0.0


@njit(cache=True, inline="always")
def _status_code(bad):
    return 2 if bad >= 4.0 else (1 if bad >= 1.0 else 0)


@njit(cache=True, inline="always")
def _deposit(tw, pw, m, g0, gdt, ng, acc, first, last):
    """Add the cubic (4-point Lagrange) interpolant through the window of source m
    (tw[m, i], pw[m, i, :]), i = 0..3, to acc[term, j] on grid times t_j in [tw[m, 1], tw[m, 2])
    (and [tw[m, 0], tw[m, 1]) if ``first``; the closed [tw[m, 2], tw[m, 3]] if ``last``)."""
    lo = tw[m, 0] if first else tw[m, 1]
    hi = tw[m, 3] if last else tw[m, 2]
    if hi < g0 or lo > g0 + (ng - 1) * gdt:
        return
    j0 = max(0, int(math.ceil((lo - g0) / gdt)))
    j1 = min(ng - 1, int(math.floor((hi - g0) / gdt)))
    t0, t1, t2, t3 = tw[m, 0], tw[m, 1], tw[m, 2], tw[m, 3]
    for j in range(j0, j1 + 1):
        t = g0 + j * gdt
        if t < lo or t > hi or (t == hi and not last):
            continue
        w0 = (t - t1) * (t - t2) * (t - t3) / ((t0 - t1) * (t0 - t2) * (t0 - t3))
        w1 = (t - t0) * (t - t2) * (t - t3) / ((t1 - t0) * (t1 - t2) * (t1 - t3))
        w2 = (t - t0) * (t - t1) * (t - t3) / ((t2 - t0) * (t2 - t1) * (t2 - t3))
        w3 = (t - t0) * (t - t1) * (t - t2) / ((t3 - t0) * (t3 - t1) * (t3 - t2))
        acc[0, j] += w0 * pw[m, 0, 0] + w1 * pw[m, 1, 0] + w2 * pw[m, 2, 0] + w3 * pw[m, 3, 0]
        acc[1, j] += w0 * pw[m, 0, 1] + w1 * pw[m, 1, 1] + w2 * pw[m, 2, 1] + w3 * pw[m, 3, 1]


@njit(cache=True, inline="always")
def _push(tw, pw, m, tk, pT, pL):
    tw[m, 0], tw[m, 1], tw[m, 2], tw[m, 3] = tw[m, 1], tw[m, 2], tw[m, 3], tk
    pw[m, 0, 0], pw[m, 1, 0], pw[m, 2, 0], pw[m, 3, 0] = pw[m, 1, 0], pw[m, 2, 0], pw[m, 3, 0], pT
    pw[m, 0, 1], pw[m, 1, 1], pw[m, 2, 1], pw[m, 3, 1] = pw[m, 1, 1], pw[m, 2, 1], pw[m, 3, 1], pL


@njit(cache=True, parallel=True)
def advanced_time_pressure(kind, tau, y, v, a, jk, q1, q2, s1, s2, obs_x0, obs_u, t_ref,
                           rho0, c, g0, gdt, ng, out, status):
    """Batch advanced-time F1A.

    tau[n] source times (increasing, n >= 4); y, v, a, jk, q1, q2 [n, xyz, source] positions,
    velocities, accelerations, jerks and the kind's vectors (module doc); s1, s2 [source];
    obs_x0, obs_u [observer, 3] observer positions at t_ref and velocities; grid t_j = g0 + j gdt,
    j < ng. Adds into out[observer, term(0 thickness, 1 loading), j]; status[observer, 3] =
    (code, time index, source index) of the first failure. Parallel over observers only, each
    observer summed in a fixed order: results do not depend on the thread count.
    """
    n, ns = tau.shape[0], y.shape[2]
    for o in prange(obs_x0.shape[0]):
        tw = np.zeros((ns, 4))
        pw = np.zeros((ns, 4, 2))
        tk, pT, pL, bad = np.empty(ns), np.empty(ns), np.empty(ns), np.empty(ns)
        acc = out[o]
        for k in range(n):
            _row(kind, k, tau[k], obs_x0[o, 0], obs_x0[o, 1], obs_x0[o, 2], obs_u[o, 0], obs_u[o, 1],
                 obs_u[o, 2], t_ref, y, v, a, jk, q1, q2, s1, s2, rho0, c, tk, pT, pL, bad)
            for m in range(ns):
                if bad[m] >= 1.0 and status[o, 0] == 0:
                    status[o, 0], status[o, 1], status[o, 2] = _status_code(bad[m]), k, m
                _push(tw, pw, m, tk[m], pT[m], pL[m])
                if k >= 3:
                    _deposit(tw, pw, m, g0, gdt, ng, acc, k == 3, k == n - 1)


@njit(cache=True, parallel=True)
def stream_step(kind, tau, y, v, a, jk, q1, q2, s1, s2, obs_x0, obs_u, t_ref, rho0, c,
                tw, pw, count, g0, gdt, ng, acc_all, status):
    """One source-time sample of sources of one kind for the streaming component.

    y, v, a, jk, q1, q2 [1, xyz, source] (position, velocity, acceleration, jerk and the kind's
    vectors, module doc) at source time tau; s1, s2 [source]; observers as in
    :func:`advanced_time_pressure`. State: tw[observer, source, 4] arrival times and
    pw[observer, source, 4, 2] pressures of the last four samples; ``count`` samples seen before
    this one. Adds into acc_all[observer, term, j]. After the call every grid time below min over
    sources of tw[o, s, 2] is final for observer o (when count + 1 >= 4).
    """
    ns = y.shape[2]
    for o in prange(obs_x0.shape[0]):
        tk, pT, pL, bad = np.empty(ns), np.empty(ns), np.empty(ns), np.empty(ns)
        two, pwo, acc = tw[o], pw[o], acc_all[o]
        _row(kind, 0, tau, obs_x0[o, 0], obs_x0[o, 1], obs_x0[o, 2], obs_u[o, 0], obs_u[o, 1],
             obs_u[o, 2], t_ref, y, v, a, jk, q1, q2, s1, s2, rho0, c, tk, pT, pL, bad)
        for m in range(ns):
            if bad[m] >= 1.0 and status[o, 0] == 0:
                status[o, 0], status[o, 1], status[o, 2] = _status_code(bad[m]), count, m
            _push(two, pwo, m, tk[m], pT[m], pL[m])
            if count >= 3:
                _deposit(two, pwo, m, g0, gdt, ng, acc, count == 3, False)


# The same step without the thread pool: waking threads costs milliseconds on a busy machine,
# far more than a step of a few hundred source-observer pairs.
stream_step_serial = njit(cache=True)(stream_step.py_func)
PARALLEL_MIN_WORK = 20000


# ----- Python side: checks and the batch entry point ------------------------------------------
class AcousticsError(ValueError):
    """Bad input to the acoustics: the message names the input and what would be valid."""


def raise_status(status, what, obs_names=None):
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


def to_soa(q):
    """[n, source, 3] -> the kernels' [n, xyz, source] layout (contiguous)."""
    return np.ascontiguousarray(np.transpose(np.asarray(q, dtype=np.float64), (0, 2, 1)))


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
    soa = [to_soa(q) for q in (src.y, src.v, src.a, src.jerk, src.q1, src.q2)]
    advanced_time_pressure(src.kind, src.tau, *soa, src.s1, src.s2, obs_x0, obs_u, float(t_ref),
                           float(rho0), float(c), g0, gdt, ng, out, status)
    raise_status(status, what)
    return out
