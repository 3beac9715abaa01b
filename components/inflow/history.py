"""Readers of an inflow model's ring buffer of field coefficients (model.py push_history,
sync_history): interpolated values and cell averages at earlier times, for the delayed terms of
the off-disk field (field.py).

Layouts: hist[slot, set, group, m, k] with the sets of model.coefficients() (0-5) and the
running time integrals of the pressure sets 4, 5 (sets 6, 7); hist_t[slot] (t̄); count slots
from head. Each harmonic m is stored in its blade frame (model.py, "History frame") and turned
back to the fixed frame at the time it is read (_to_fixed, fixed-frame frequency wsh[m]).
"""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def _bracket(hist_t, head, count, tq):
    """Ring-buffer slots (i0, i1) around time tq, strictly inside the buffer's span, and the
    linear weight w of i1 (bisection over the count slots that start at head)."""
    size = hist_t.shape[0]
    lo, hi = 0, count - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if hist_t[(head + mid) % size] <= tq:
            lo = mid
        else:
            hi = mid
    i0 = (head + lo) % size
    i1 = (head + hi) % size
    return i0, i1, (tq - hist_t[i0]) / (hist_t[i1] - hist_t[i0])


@njit(cache=True)
def _to_fixed(out, wsh, tm, fac):
    """Turn blade-frame coefficients out[group, m, k] to the fixed frame at time tm (multiply
    by e^(i w_m tm), C = c − i s, model.rotate_harmonics), scaled by fac(w_m) = sinc(w_m h)."""
    for m in range(out.shape[1]):
        if wsh[m] == 0.0:
            continue
        ph = wsh[m] * tm
        cs = math.cos(ph)
        sn = math.sin(ph)
        if fac > 0.0:
            x = wsh[m] * fac
            sc = math.sin(x) / x
            cs *= sc
            sn *= sc
        for k in range(out.shape[2]):
            c = out[0, m, k]
            s = out[1, m, k]
            out[0, m, k] = c * cs + s * sn
            out[1, m, k] = s * cs - c * sn


@njit(cache=True)
def _coef_at(hist_t, hist, head, count, tq, si, wsh, out):
    """Coefficient set si at time tq from the ring buffer into out: linear interpolation in
    the blade frame of each harmonic, clamped to the buffer's ends, turned to the fixed frame
    at tq (model.py, "History frame")."""
    size = hist_t.shape[0]
    last = (head + count - 1) % size
    if count == 1 or tq >= hist_t[last]:
        out[:] = hist[last, si]
    elif tq <= hist_t[head]:
        out[:] = hist[head, si]
    else:
        i0, i1, w = _bracket(hist_t, head, count, tq)
        a = hist[i0, si]
        b = hist[i1, si]
        for g in range(out.shape[0]):
            for m in range(out.shape[1]):
                for k in range(out.shape[2]):
                    out[g, m, k] = (1.0 - w) * a[g, m, k] + w * b[g, m, k]
    _to_fixed(out, wsh, tq, 0.0)


@njit(cache=True)
def _cum_at(hist_t, hist, head, count, tq, si, g, m, k):
    """Running integral C(t) of set si − 2 (stored in set si) at time tq for entry [g, m, k],
    linear between snapshots and continued with the end values outside the buffer."""
    size = hist_t.shape[0]
    last = (head + count - 1) % size
    if tq >= hist_t[last]:
        return hist[last, si, g, m, k] + (tq - hist_t[last]) * hist[last, si - 2, g, m, k]
    if tq <= hist_t[head]:
        return hist[head, si, g, m, k] - (hist_t[head] - tq) * hist[head, si - 2, g, m, k]
    i0, i1, w = _bracket(hist_t, head, count, tq)
    return (1.0 - w) * hist[i0, si, g, m, k] + w * hist[i1, si, g, m, k]


@njit(cache=True)
def _coef_avg(hist_t, hist, head, count, ta, tb, si, wsh, out):
    """Time average of pressure set si over [ta, tb], the delayed pressure of a quadrature cell:
    the blade-frame average from the running integrals (set si + 2), times the exact average of
    the turn e^(i w t) over the cell (sinc), so a blade-passage pattern that the cell cannot
    resolve averages out instead of being aliased."""
    if tb - ta < 1e-9 or count == 1:
        _coef_at(hist_t, hist, head, count, 0.5 * (ta + tb), si, wsh, out)
        return
    inv = 1.0 / (tb - ta)
    for g in range(out.shape[0]):
        for m in range(out.shape[1]):
            for k in range(m, out.shape[2]):
                out[g, m, k] = (_cum_at(hist_t, hist, head, count, tb, si + 2, g, m, k) -
                                _cum_at(hist_t, hist, head, count, ta, si + 2, g, m, k)) * inv
    _to_fixed(out, wsh, 0.5 * (ta + tb), 0.5 * (tb - ta))


@njit(cache=True)
def _cum_add(hist_t, hist, head, count, tq, si, fac, out):
    """out += fac · C(tq) for every entry (C: running integral in set si, as :func:`_cum_at`)."""
    size = hist_t.shape[0]
    last = (head + count - 1) % size
    if tq >= hist_t[last]:
        i0, i1, w, d, j = last, last, 0.0, tq - hist_t[last], last
    elif tq <= hist_t[head]:
        i0, i1, w, d, j = head, head, 0.0, -(hist_t[head] - tq), head
    else:
        i0, i1, w = _bracket(hist_t, head, count, tq)
        d, j = 0.0, i0
    a = hist[i0, si]
    b = hist[i1, si]
    r = hist[j, si - 2]
    for g in range(out.shape[0]):
        for m in range(out.shape[1]):
            for k in range(m, out.shape[2]):
                out[g, m, k] += fac * ((1.0 - w) * a[g, m, k] + w * b[g, m, k] + d * r[g, m, k])


@njit(cache=True)
def _coef_avg_fast(hist_t, hist, head, count, ta, tb, si, wsh, vconv, vmode, out, memo):
    """:func:`_coef_avg` divided by the mass flows as in :func:`_segment`, with one bracketing
    per cell end instead of one per entry, and memo = (ta, tb, si) of the set now in out (the
    cells of points at the same height and time coincide; memo is reset by each kernel call)."""
    if memo[0] == ta and memo[1] == tb and memo[2] == si:
        return
    memo[0], memo[1], memo[2] = ta, tb, si
    if tb - ta < 1e-9 or count == 1:
        _coef_at(hist_t, hist, head, count, 0.5 * (ta + tb), si, wsh, out)
    else:
        inv = 1.0 / (tb - ta)
        out[:] = 0.0
        _cum_add(hist_t, hist, head, count, tb, si + 2, inv, out)
        _cum_add(hist_t, hist, head, count, ta, si + 2, -inv, out)
        _to_fixed(out, wsh, 0.5 * (ta + tb), 0.5 * (tb - ta))
    # Φ_p = Σ (τ̂/V) Φ: V_T for (0,1), vmode for the rest (as in _segment)
    sc = 1.0 / vmode
    for g in range(out.shape[0]):
        for m in range(out.shape[1]):
            for k in range(out.shape[2]):
                out[g, m, k] *= sc
    out[0, 0, 1] *= vmode / vconv


@njit(cache=True)
def _coef_at_memo(hist_t, hist, head, count, tq, si, wsh, out, memo):
    """:func:`_coef_at`, skipped when out already holds set si at tq (memo = (tq, si))."""
    if memo[0] == tq and memo[1] == si:
        return
    memo[0], memo[1] = tq, si
    _coef_at(hist_t, hist, head, count, tq, si, wsh, out)


@njit(cache=True)
def _active_m(hist, count, s0, s1, out):
    """out[m] = 1 if any of the sets s0 … s1−1 has a non-zero harmonic m in the first count
    slots (all slots if the buffer is full), else 0."""
    n = hist.shape[0] if count >= hist.shape[0] else max(count, 1)
    for m in range(hist.shape[3]):
        out[m] = 0
        for i in range(n):
            for si in range(s0, s1):
                for g in range(hist.shape[2]):
                    for k in range(hist.shape[4]):
                        if hist[i, si, g, m, k] != 0.0:
                            out[m] = 1
                            break
                    if out[m]:
                        break
                if out[m]:
                    break
            if out[m]:
                break
