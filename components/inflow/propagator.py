"""Time marching of the finite-state inflow states (model.py, DESIGN.md §5.3).

Each of the four state blocks (α cos, α sin, a cos, a sin) obeys ẋ = B(τ̂ − V∘(C x)) with
B = K⁻¹, C = L⁻¹ (Peters-He) or B = M⁻¹D, C = L̃⁻¹M (Morillo), V = diag(V_T for the (0,1) state,
V otherwise). With τ̂ held over a step (zero-order hold) the exact update is

    x ← x_ss + Φ (x − x_ss),   x_ss = C⁻¹(τ̂/V),   Φ = expm(−dt̄ B diag(V) C).

The split matters for cost: x_ss is formed every step from the current C⁻¹ (the skew χ of this
step) and the current V, so a steady state is exact whatever Φ is, and Φ only sets the transient
rates. Φ is therefore rebuilt only when those rates would move by more than REBUILD_TOL: by the
relative change of V_T or V plus RATE_PER_C times the relative change of C (Frobenius norm) since
Φ was built, or when dt̄ changes. The change of C is estimated from the move of the skew
parameter X and the sensitivity of C to it measured at the build, so C itself (a solve) is
formed only on a rebuild. REBUILD_TOL = 1 %, half the 2 % contract of model.step: a thrust step
with V frozen within 2 % strayed from the exact exponential by 2.0 % of the transient
(tests/inflow/test_propagator.py), with 1 % by 1 %; a rebuild costs a few ms. In forward flight
χ moves a little every step (with λ_m); rebuilding Φ on every such move made the exponentials
the dominant inflow cost.

RATE_PER_C: the relative change of B V C (and of Φ − I) per relative change of C is ≤ 1.25 over
χ = 0…88° at N = 13 (checked with numpy, tests/inflow/test_propagator.py checks the trajectories
against expm at every step); 1.5 leaves a margin.

The per-step update is one numba kernel (advance_states); the stored layouts are flat, row-major
blocks concatenated in block order, described in its docstring.
"""
from __future__ import annotations

import numpy as np
from numba import njit
from scipy.linalg import expm

from . import matrices as mx

REBUILD_TOL = 0.01      # rates within 1 %: trajectories within 2 % of the exact exponential
RATE_PER_C = 1.5        # relative rate change per relative change of C (module doc)
SENS_DX = 1e-3          # secant step in X = tan(χ/2) for the sensitivity of C (rate_change)


@njit(cache=True, fastmath=True)
def advance_states(x, offs, odd_offs, phi, cinv, tau_cos, tau_sin, odd_cos, odd_sin, v_t, v_m):
    """x_b ← x_ss,b + Φ_b (x_b − x_ss,b), x_ss,b = C⁻¹_b y_g, for the blocks b = (α cos, α sin,
    a cos, a sin), group g = b mod 2, y = τ̂_odd / V (V_T for the first odd cosine state, (0,1);
    V for the others). Layouts: x[state], block b at offs[b]:offs[b+1]; phi = row-major Φ_b
    [state, state] concatenated; cinv = row-major C⁻¹_b [state, odd state] concatenated (its
    loaded columns only); tau_cos, tau_sin[state of the group]; odd_cos, odd_sin the odd states'
    indices in their group, y[odd state] at odd_offs[g]:odd_offs[g+1]. Blocks are taken as
    slices so the inner loops see non-negative indices and vectorise; fastmath only reassociates
    (the order is fixed: reproducible run to run)."""
    ny = odd_offs[2]
    y = np.empty(ny)
    n0 = odd_offs[1]
    for i in range(n0):
        y[i] = tau_cos[odd_cos[i]] / v_m
    for i in range(ny - n0):
        y[n0 + i] = tau_sin[odd_sin[i]] / v_m
    if n0 > 0:
        y[0] = tau_cos[odd_cos[0]] / v_t
    d = np.empty(x.shape[0])
    xss = np.empty(x.shape[0])
    pp = 0
    pc = 0
    for b in range(4):
        o0 = offs[b]
        n = offs[b + 1] - o0
        g = b % 2
        y0 = odd_offs[g]
        m = odd_offs[g + 1] - y0
        cb = cinv[pc:pc + n * m].reshape((n, m))
        yb = y[y0:y0 + m]
        xb = x[o0:o0 + n]
        sb = xss[o0:o0 + n]
        db = d[o0:o0 + n]
        for i in range(n):
            acc = 0.0
            for j in range(m):
                acc += cb[i, j] * yb[j]
            sb[i] = acc
            db[i] = xb[i] - acc
        pb = phi[pp:pp + n * n].reshape((n, n))
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += pb[i, j] * db[j]
            xb[i] = sb[i] + acc
        pp += n * n
        pc += n * m


def exact_propagators(b_blocks, c_blocks, v_blocks, dt_bar: float) -> list:
    """Φ_b = expm(−dt̄ B_b diag(V_b) C_b) for each block (scipy's scaling-and-squaring Padé):
    the reference every rebuild uses and the tests compare against."""
    return [expm(-dt_bar * (b @ (v[:, None] * c))) if v.size else np.zeros((0, 0))
            for b, c, v in zip(b_blocks, c_blocks, v_blocks)]


def mass_flow_vectors(sizes, i01: int, v_t: float, v_m: float) -> list:
    """diag(V) of each block: V_T at the (0,1) state (index i01 of both cosine blocks, Peters-He
    and Morillo), V elsewhere; sizes = block sizes (α cos, α sin, a cos, a sin)."""
    out = []
    for k, n in enumerate(sizes):
        v = np.full(n, v_m)
        if k in (0, 2) and n:
            v[i01 if k == 2 else 0] = v_t
        out.append(v)
    return out


class Propagator:
    """Φ of the four blocks for one (dt̄, V_T, V, C), rebuilt only when stale (module doc)."""

    def __init__(self, b_blocks, i01: int):
        self.b_blocks = tuple(b_blocks)
        self.i01 = int(i01)
        self.dt_bar = None
        self.v_t = self.v_m = 0.0
        self.c_blocks = None
        self.x_skew = 0.0
        self.c_sensitivity = None
        self.phi = np.zeros(0)
        self.n_builds = 0

    def rate_change(self, dt_bar: float, v_t: float, v_m: float, x_skew: float, c_at) -> float:
        """Estimated relative change of the transient rates since the build (inf: none yet or
        dt̄ changed): that of V, plus RATE_PER_C times that of C, which is the skew parameter's
        move |X − X_b| times the secant sensitivity of C at X_b (the rebuild threshold is small,
        so C is linear in X over it). The sensitivity costs two C's (solves): it is measured only
        once X has moved since the build (never in hover or at a prescribed skew)."""
        if self.c_blocks is None or dt_bar != self.dt_bar:
            return np.inf
        dv = max(abs(v_t - self.v_t) / self.v_t, abs(v_m - self.v_m) / self.v_m)
        if x_skew == self.x_skew or dv > REBUILD_TOL:
            return dv
        if self.c_sensitivity is None:
            shifted = c_at(self.x_skew + SENS_DX)
            self.c_sensitivity = max((float(np.linalg.norm(c1 - c0) / np.linalg.norm(c0)) / SENS_DX
                                      for c0, c1 in zip(self.c_blocks, shifted) if c0.size and np.any(c0)),
                                     default=0.0)
        return dv + RATE_PER_C * self.c_sensitivity * abs(x_skew - self.x_skew)

    def update(self, dt_bar: float, v_t: float, v_m: float, x_skew: float, c_at) -> bool:
        """Rebuild Φ if the rates moved by more than REBUILD_TOL; True if rebuilt. c_at(X): the
        C blocks at skew parameter X (called on a rebuild, and for the sensitivity)."""
        if self.rate_change(dt_bar, v_t, v_m, x_skew, c_at) <= REBUILD_TOL:
            return False
        c_blocks = c_at(x_skew)
        sizes = [b.shape[0] for b in self.b_blocks]
        vv = mass_flow_vectors(sizes, self.i01, v_t, v_m)
        phis = exact_propagators(self.b_blocks, c_blocks, vv, dt_bar)
        self.phi = np.concatenate([p.ravel() for p in phis])
        self.dt_bar, self.v_t, self.v_m, self.x_skew = dt_bar, v_t, v_m, x_skew
        self.c_blocks = tuple(c_blocks)
        self.c_sensitivity = None          # relative change of C per unit X, measured when needed
        self.n_builds += 1
        return True


def skew_structure(g: mx.Group, gamma: np.ndarray):
    """L̃(X) = Γ ∘ (X^near + sign·X^far) (matrices.skew_factors): the integer exponents and signs
    of one group, from which skew_powers forms L̃'s coefficient matrices."""
    r, m = g.m[:, None], g.m[None, :]
    near = np.abs(m - r)
    far = np.broadcast_to(m + r, near.shape)
    sign = np.where(np.minimum(r, m) % 2 == 0, 1.0, -1.0)
    if g.kind == "cos":
        sign = np.where(r == 0, 0.0, sign)        # row r = 0: X^m only
    else:
        sign = -sign
    # exponents and signs are small integers; gamma is shared, not copied
    return (gamma, near.astype(np.int8), far.astype(np.int8),
            np.broadcast_to(sign, near.shape).astype(np.int8))


def skew_powers(structure) -> np.ndarray:
    """L̃(X) = Σ_p X^p T_p: the coefficient matrices T[p] of skew_structure (L̃ is a polynomial in
    X of degree 2M), so that L̃ and M⁻¹L̃ at any skew are sums of fixed matrices, no solve."""
    gamma, near, far, sign = structure
    top = int(max(near.max(initial=0), far.max(initial=0)))
    p = np.arange(top + 1)[:, None, None]
    return gamma[None] * ((near[None] == p) + sign[None] * (far[None] == p))
