"""State sets and matrices of the Peters-He and Morillo finite-state models.

Sources: DESIGN.md §5.3 (Peters-He Γ, L^c, L^s, K, mass flow), INFLOW-APPENDIX.md §3-6 (Morillo's
odd+even states, the extended Γ, L̃, M, D). All dimensionless. A *group* is the cosine group
(m = 0 … M) or the sine group (m = 1 … M); the groups never couple. A state is (m, n); it is
"odd" when n + m is odd (these are Peters-He's states and the only ones loaded by τ).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .special import h_coef, khat_coef


@dataclass(frozen=True)
class Group:
    """The states of one group in a fixed order. m[i], n[i] of state i; odd[i] = (n+m) odd."""

    kind: str                # "cos" | "sin"
    m: np.ndarray
    n: np.ndarray

    @property
    def size(self) -> int:
        return int(self.m.size)

    @property
    def odd(self) -> np.ndarray:
        return (self.m + self.n) % 2 == 1

    def index(self, m: int, n: int) -> int:
        hit = np.nonzero((self.m == m) & (self.n == n))[0]
        if hit.size == 0:
            raise KeyError(f"state (m={m}, n={n}) is not in the {self.kind} group")
        return int(hit[0])

    def subset(self, mask: np.ndarray) -> "Group":
        return Group(self.kind, self.m[mask], self.n[mask])


def make_groups(n_order: int, max_harmonic: int | None = None,
                even: bool = True) -> tuple[Group, Group]:
    """Cosine and sine groups for polynomial order N (INFLOW-APPENDIX.md §3): odd states
    n = m+1, m+3, … ≤ N; even states n = m+2, m+4, … ≤ N+1 (if ``even``); harmonics m ≤ M
    (default N−1). N = 1 gives the single state (0, 1)."""
    if int(n_order) != n_order or n_order < 1:
        raise ValueError(f"n_order must be an integer >= 1, got {n_order!r}")
    mh = n_order - 1 if max_harmonic is None else int(max_harmonic)
    if not 0 <= mh <= n_order - 1:
        raise ValueError(f"max_harmonic must be in 0..n_order-1 = 0..{n_order - 1}, got {max_harmonic!r}")
    out = []
    for kind, m0 in (("cos", 0), ("sin", 1)):
        ms, ns = [], []
        for m in range(m0, mh + 1):
            for n in range(m + 1, n_order + 1, 2):
                ms.append(m), ns.append(n)
            if even:
                for n in range(m + 2, n_order + 2, 2):
                    ms.append(m), ns.append(n)
        out.append(Group(kind, np.array(ms, dtype=np.int64), np.array(ns, dtype=np.int64)))
    return out[0], out[1]


def _sgn(k: int) -> int:
    return (k > 0) - (k < 0)


def gamma_entry(r: int, j: int, m: int, n: int) -> float:
    """Extended Γ for row (r, j), column (m, n), any parities (INFLOW-APPENDIX.md §4)."""
    s = math.sqrt((2 * n + 1) * (2 * j + 1))
    h = math.sqrt(h_coef(n, m) * h_coef(j, r))
    row_odd, col_odd = (j + r) % 2 == 1, (n + m) % 2 == 1
    if (j + n) % 2 == 0:
        d0 = h * (n + j) * (n + j + 2) * ((n - j) ** 2 - 1)
        if row_odd and col_odd:
            return (-1) ** ((n + j - 2 * r) // 2) * 2 * s / d0
        if not row_odd and not col_odd:
            return (-1) ** ((n + j - 2 * r + 2) // 2) * 8 * s / (math.pi ** 2 * d0)
        return _sgn(r - m) * (-1) ** ((3 * n + j + 2 * m - 2 * r) // 2) * 4 * s / (math.pi * d0)
    if abs(n - j) != 1:
        return 0.0
    if row_odd == col_odd:
        return _sgn(r - m) * (math.pi / 2) / (h * s)
    return 1.0 / (h * s)


def skew_factor(kind: str, r: int, m: int, x: float) -> float:
    """Skew factor f(r, m, X) of L̃ (DESIGN.md §5.3; INFLOW-APPENDIX.md §4), l = min(r, m)."""
    l = min(r, m)
    if kind == "cos":
        if r == 0:
            return x ** m
        return x ** abs(m - r) + (-1) ** l * x ** (m + r)
    return x ** abs(m - r) - (-1) ** l * x ** (m + r)


def gamma_matrix(g: Group) -> np.ndarray:
    size = g.size
    out = np.empty((size, size))
    for i in range(size):
        for k in range(size):
            out[i, k] = gamma_entry(int(g.m[i]), int(g.n[i]), int(g.m[k]), int(g.n[k]))
    return out


def skew_factors(kind: str, r: np.ndarray, m: np.ndarray, x: float) -> np.ndarray:
    """:func:`skew_factor` for all pairs of the integer arrays ``r`` (rows) and ``m`` (columns)
    at once: [row, column]. Built per step while χ changes, so it is vectorized."""
    r, m = np.asarray(r)[:, None], np.asarray(m)[None, :]
    sign = np.where(np.minimum(r, m) % 2 == 0, 1.0, -1.0)
    near, far = x ** np.abs(m - r).astype(float), x ** (m + r).astype(float)
    if kind == "cos":
        return np.where(r == 0, x ** np.broadcast_to(m, near.shape).astype(float), near + sign * far)
    return near - sign * far


def l_matrix(g: Group, x: float, gamma: np.ndarray | None = None) -> np.ndarray:
    """L̃ (Morillo, all states) or, for a group of odd states only, Peters-He's L^c / L^s.
    x = X = tan(χ/2) ≥ 0."""
    gamma = gamma_matrix(g) if gamma is None else gamma
    return skew_factors(g.kind, g.m, g.m, float(x)) * gamma


def mass_matrix(g: Group, gamma: np.ndarray | None = None) -> np.ndarray:
    """M = L̃ at X = 0 (INFLOW-APPENDIX.md §5); for odd states it is Peters-He's A = Γ(hover)."""
    return l_matrix(g, 0.0, gamma)


def damping_matrix(g: Group) -> np.ndarray:
    """Morillo's D (INFLOW-APPENDIX.md §5): δ_jn/K̂_n^m for equal parity, the closed form for
    mixed parity within one harmonic, 0 between harmonics."""
    size = g.size
    d = np.zeros((size, size))
    for i in range(size):
        for k in range(size):
            m, j, n = int(g.m[i]), int(g.n[i]), int(g.n[k])
            if int(g.m[k]) != m:
                continue
            if (j + n) % 2 == 0:
                if j == n:
                    d[i, k] = 1.0 / khat_coef(n, m)
            else:
                s = math.sqrt((2 * n + 1) * (2 * j + 1))
                h = math.sqrt(h_coef(n, m) * h_coef(j, m))
                d[i, k] = 2 * s * (-1) ** ((j + 3 * n - 1) // 2) / (math.pi * h * (j + n + 1) * (j - n))
    return d


def k_peters_he(g: Group) -> np.ndarray:
    """Diagonal of Peters-He's [K]: K_n^m = (2/π) H_n^m (DESIGN.md §5.3), odd states."""
    return np.array([(2 / math.pi) * h_coef(int(n), int(m)) for m, n in zip(g.m, g.n)])


def k_adjoint(g: Group) -> np.ndarray:
    """Diagonal of Fei's K = (−1)^(n+1) (INFLOW-APPENDIX.md §8)."""
    return np.where(g.n % 2 == 1, 1.0, -1.0)


def psi_coefficients(g: Group) -> tuple[np.ndarray, np.ndarray]:
    """σ_n^m and ζ_n^m of Ψ_n^m = σ Φ_(n+1)^m + ζ Φ_(n−1)^m, so that ∂Ψ/∂z = Φ
    (INFLOW-APPENDIX.md §7)."""
    sig = np.empty(g.size)
    zet = np.empty(g.size)
    for i, (m, n) in enumerate(zip(g.m, g.n)):
        m, n = int(m), int(n)
        sig[i] = -math.sqrt((n + 1) ** 2 - m * m) * khat_coef(n + 1, m) / math.sqrt((2 * n + 1) * (2 * n + 3))
        zet[i] = (-math.sqrt(n * n - m * m) * khat_coef(n - 1, m) / math.sqrt((2 * n - 1) * (2 * n + 1))
                  if n - 1 >= m else 0.0)
    return sig, zet
