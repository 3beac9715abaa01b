"""Inflow speed figures (issue 3), at the default state count (N = 13):

- state update time per step (both state sets, steady operation: no propagator rebuild) and the
  propagator rebuild time (when V moves by more than 2 % or χ changes);
- field evaluation throughput (points/s, one core) of the numba kernel for points far above the
  disk, near the plane above (exact lift) and below (characteristic), against a plain-numpy
  evaluation of the same Morillo series (ℓ_z above the disk, vectorised over points) and against
  the exact reference kernel (field_lambda(exact=True), the kernel before the fast path) in the
  same run.

Run: python benchmarks/inflow.py [--n-order N] [--points P]
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

from components.inflow.field import field_lambda, model_tables
from components.inflow.model import FiniteStateInflow
from components.inflow.special import GL_T, GL_W, khat_table


def numpy_vz_above(model, pts):
    """Plain-numpy ℓ_z = Σ a P̄_n^m(ν) Q̄_n^m(iη) {cos, sin} mψ for points with z > 0: the same
    recurrences as special.py (P̄ three-term, Q̄ Miller from a common start index, Q̄_m^m by
    Gauss-Legendre), vectorised over points."""
    x, y, z = pts.T
    s = x * x + y * y + z * z
    a = 1 - s
    d = np.sqrt(a * a + 4 * z * z)
    nu2 = np.where(a >= 0, 0.5 * (a + d), 2 * z * z / np.where(a < 0, d - a, 1.0))
    eta2 = np.where(a >= 0, 2 * z * z / np.where(d + a > 0, d + a, 1.0), 0.5 * (d - a))
    nu, eta, psi = np.sqrt(np.minimum(nu2, 1)), np.sqrt(eta2), np.arctan2(y, x)
    coef = model.coefficients()[0]                 # [group, m, n]
    nmax, mmax = model.kb - 1, model.mmax
    kstart = nmax + int(20 / np.arcsinh(eta.min())) + 4
    kh = khat_table(kstart + 1, mmax)
    sn = np.sqrt(1 - nu * nu)
    u0 = np.arctan2(1.0, eta)
    ratio2 = (np.sin(np.outer(GL_T, u0)) / np.sin(u0)) ** 2        # [node, point]
    pw = np.tile(GL_W[:, None], (1, len(pts)))
    out = np.zeros(len(pts))
    pmm = np.ones(len(pts))
    imh = math.pi / 2
    for m in range(mmax + 1):
        if m > 0:
            pmm = pmm * math.sqrt((2 * m + 1) / (2 * m)) * sn
            pw = pw * ratio2
            imh *= (2 * m - 1) / (2 * m)
        p = np.zeros((nmax + 1, len(pts)))
        p[m] = pmm
        if m + 1 <= nmax:
            p[m + 1] = math.sqrt(2 * m + 3) * nu * pmm
        for n in range(m + 2, nmax + 1):
            an = math.sqrt((4 * n * n - 1) / (n * n - m * m))
            an1 = math.sqrt((4 * (n - 1) ** 2 - 1) / ((n - 1) ** 2 - m * m))
            p[n] = an * (nu * p[n - 1] - p[n - 2] / an1)
        qmm = (1 + eta * eta) ** (-0.5 * m) * u0 * pw.sum(axis=0) / imh
        hi, mid = np.zeros(len(pts)), np.full(len(pts), 1e-200)
        q = np.zeros((nmax + 1, len(pts)))
        for n in range(kstart, m, -1):
            hi, mid = mid, hi + (2 * n + 1) * kh[m, n] * eta * mid
            if n - 1 <= nmax:
                q[n - 1] = mid
        q = q * (qmm / q[m])
        for g in (0, 1):
            c = coef[g, m]
            if np.any(c != 0):
                out += np.sum(c[:nmax + 1, None] * p * q, axis=0) * (np.cos(m * psi) if g == 0 else np.sin(m * psi))
    return out


def _model(n_order):
    m = FiniteStateInflow(n_order, mass_flow="uniform")
    m.set_flow(0.1, 0.0, math.radians(45.0))
    m.set_steady(m.tau_from_pressure(lambda r, p: 0.012 * np.sqrt(1 - r ** 2) * (1 + 0.3 * np.cos(p))))
    return m


def _rate(fn, n):
    fn()                                   # warm-up (compilation)
    t = time.perf_counter()
    reps = 0
    while True:
        fn()
        reps += 1
        el = time.perf_counter() - t
        if el > 1.0:
            return n * reps / el


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n-order", type=int, default=13)
    ap.add_argument("--points", type=int, default=20000)
    args = ap.parse_args(argv)
    m = _model(args.n_order)
    n_ph = sum(g.size for g in m.ph)
    print(f"N = {args.n_order}: {m.n_states} Morillo states, {n_ph} Peters-He states")

    for n_order in sorted({2, 4, 8, args.n_order}):
        mm = _model(n_order)
        tau = mm.tau_hat
        mm.step(0.01745, tau)
        reps = 2000
        t = time.perf_counter()
        for _ in range(reps):
            mm.step(0.01745, tau)
        upd = (time.perf_counter() - t) / reps
        t = time.perf_counter()
        mm._prop = None
        mm.step(0.01745, tau)
        rebuild = time.perf_counter() - t
        print(f"N = {n_order:2d} ({mm.n_states:3d} + {sum(g.size for g in mm.ph):3d} states): state update "
              f"per step {upd * 1e6:7.1f} us (steady V; propagator rebuild {rebuild * 1e3:6.1f} ms)")

    rng = np.random.default_rng(0)
    n = args.points
    far = np.column_stack([rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(1.0, 3.0, n)])
    near = np.column_stack([rng.uniform(-1.5, 1.5, n), rng.uniform(-1.5, 1.5, n), rng.uniform(0.0, 1.0, n)])
    below = np.column_stack([rng.uniform(-1.5, 1.5, n), rng.uniform(-1.5, 1.5, n), rng.uniform(-2.0, 0.0, n)])
    rate_np = _rate(lambda: numpy_vz_above(m, far), n)
    centre = abs(field_lambda(m, np.zeros((1, 3)), exact=True)[0, 2])
    # exact=True is the evaluation of the kernel before the fast path (same code: Miller's Q̄
    # at every node, per-entry bracketing of the delayed coefficients), timed in the same run
    for label, pts in (("above, z >= z_lift (series)", far), ("above, 0 <= z < z_lift (lift)", near),
                       ("below (characteristic + lift)", below)):
        rate = _rate(lambda: field_lambda(m, pts), n)
        rate_old = _rate(lambda: field_lambda(m, pts, exact=True), n)
        err = np.max(np.abs(field_lambda(m, pts) - field_lambda(m, pts, exact=True))) / centre
        print(f"field, numba kernel, {label:32s}: {rate:12.3e} points/s ({rate / rate_np:5.2f}x numpy, "
              f"{rate / rate_old:4.1f}x the exact kernel {rate_old:9.3e}; max difference {err:.0e} "
              f"of the centre value)")
    vz_np = numpy_vz_above(m, far)
    vz_nb = field_lambda(m, far)[:, 2]
    rel = np.max(np.abs(vz_np - vz_nb)) / np.max(np.abs(vz_nb))
    print(f"plain numpy, l_z only, same points above         : {rate_np:12.3e} points/s "
          f"(max difference {rel:.1e})")


if __name__ == "__main__":
    main()
