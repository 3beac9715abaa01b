"""Compact F1A throughput: source-observer-time evaluations per second, the numba advanced-time
kernel against a plain vectorized numpy implementation of the same formula (arrival time, F1A
integrands, interpolation onto the observer grid) in the same run, and the observer-grid scaling.

    python benchmarks/acoustics.py [--threads N] [--quick]
"""
from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from components.acoustics.f1a import advanced_pressure
from components.acoustics.reference import f1a_compact_numpy
from components.acoustics.sources import rotor_compact_sources

C, RHO = 340.0, 1.225


def _setup(n_obs, n_blades=4, n_elem=25, samples_per_rev=360, revs=1.0):
    omega = 0.6 * C / 5.0
    radius = np.linspace(1.0, 5.0, n_elem)
    loads = np.stack([np.zeros(n_elem), 50 * radius, -400 * radius], -1)[None]
    T = 2 * np.pi / omega
    tau = np.arange(0.0, revs * T, T / samples_per_rev)
    src = rotor_compact_sources(tau, omega=omega, axis=[0, 0, 1], ref_dir=[1, 0, 0], n_blades=n_blades,
                                radius=radius, dr=np.full(n_elem, 4.0 / n_elem), area=np.full(n_elem, 0.02),
                                loads_b=loads)
    rng = np.random.default_rng(0)
    d = rng.standard_normal((n_obs, 3))
    obs = 50.0 * d / np.linalg.norm(d, axis=1, keepdims=True)
    t_obs = 50.0 / C + np.linspace(0.3 * T, 0.7 * T, 200)
    return src, obs, t_obs


def numpy_advanced(src, obs, t_obs):
    """The same advanced-time evaluation in plain numpy (fixed observers, linear interpolation)."""
    out = np.zeros((obs.shape[0], 2, t_obs.size))
    for o in range(obs.shape[0]):
        rv = obs[o] - src.y                                       # [n, m, 3]
        t_arr = src.tau[:, None] + np.linalg.norm(rv, axis=-1) / C
        pT, pL = f1a_compact_numpy(rv, src.v, src.a, src.jerk, src.q1, src.q2, src.s1, src.s2, RHO, C)
        for s in range(src.y.shape[1]):
            out[o, 0] += np.interp(t_obs, t_arr[:, s], pT[:, s], left=0.0, right=0.0)
            out[o, 1] += np.interp(t_obs, t_arr[:, s], pL[:, s], left=0.0, right=0.0)
    return out


def _time(fn, repeat):
    """(best wall time, CPU time of that run summed over threads, result). On a shared machine
    the CPU time shows the per-core speed when other jobs take cores away."""
    best, cpu = np.inf, np.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        res = fn()
        t1, c1 = time.perf_counter(), time.process_time()
        if t1 - t0 < best:
            best, cpu = t1 - t0, c1 - c0
    return best, cpu, res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--threads", type=int, default=numba.config.NUMBA_NUM_THREADS)
    ap.add_argument("--quick", action="store_true", help="100 and 1000 observers only")
    args = ap.parse_args(argv)
    numba.set_num_threads(args.threads)
    src, obs, t_obs = _setup(8)
    advanced_pressure(src, obs, t_obs, RHO, C)                    # compile / load the cache
    n_src, n_tau = src.y.shape[1], src.tau.size
    print(f"compact F1A, {n_src} sources x {n_tau} source times, numba threads = {args.threads}")
    print(f"{'observers':>10} {'numba s':>9} {'Meval/s':>9} {'Meval/cpu-s':>12} {'numpy s':>9} {'Meval/s':>9} {'Meval/cpu-s':>12} {'speed-up':>9}")
    sizes = (100, 1000) if args.quick else (100, 1000, 10000)
    for n_obs in sizes:
        src, obs, t_obs = _setup(n_obs)
        evals = n_obs * n_src * n_tau
        tn, cn, pn = _time(lambda: advanced_pressure(src, obs, t_obs, RHO, C), 3 if n_obs < 10000 else 1)
        line = f"{n_obs:>10} {tn:>9.3f} {evals / tn / 1e6:>9.1f} {evals / cn / 1e6:>12.1f}"
        if n_obs <= 100:
            tp, cp, pp = _time(lambda: numpy_advanced(src, obs, t_obs), 1)
            diff = np.max(np.abs(pp - pn)) / np.max(np.ptp(pn, axis=-1))
            line += (f" {tp:>9.3f} {evals / tp / 1e6:>9.2f} {evals / cp / 1e6:>12.2f} {tp / tn:>8.1f}x"
                     f"  (max diff {diff:.1e} of p-p: numpy interpolates linearly, numba cubically)")
        print(line)


if __name__ == "__main__":
    main()
