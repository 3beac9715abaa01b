"""Blade and hub geometry: radial stations, chord/twist/sweep distributions, hub frame.

Hub frame H (DESIGN.md §4): z_h along the shaft toward the thrust side, x_h the body's aft
direction projected on the disk (or the body's up direction when the disk contains the body x
axis, as for a pusher propeller), y_h = z_h x x_h. ``R_bh`` has x_h, y_h, z_h as columns.
"""
from __future__ import annotations

import math

import numpy as np


def stations(r_root: float, radius: float, n: int, spacing: str) -> tuple[np.ndarray, np.ndarray]:
    """Element mid-radii and widths [element]. ``cosine`` clusters elements at root and tip
    (edges at r_root + (R - r_root)(1 - cos(pi k/n))/2); ``equal`` spaces them evenly."""
    k = np.arange(n + 1)
    if spacing == "cosine":
        edges = r_root + (radius - r_root) * 0.5 * (1.0 - np.cos(np.pi * k / n))
    elif spacing == "equal":
        edges = r_root + (radius - r_root) * k / n
    else:
        raise ValueError(f"spacing {spacing!r} is not 'cosine' or 'equal'")
    return 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)


def table_at(table, x: np.ndarray, label: str) -> np.ndarray:
    """Linear interpolation of a table [[x, value], ...] (x increasing) at x."""
    t = np.asarray(table, dtype=float)
    if t.ndim != 2 or t.shape[1] != 2 or len(t) < 1:
        raise ValueError(f"{label} must be a list of [r/R, value] pairs")
    if np.any(np.diff(t[:, 0]) <= 0):
        raise ValueError(f"{label}: r/R must increase from row to row")
    return np.interp(x, t[:, 0], t[:, 1])


def sweep_offset(r: np.ndarray, radius: float, sweep_table_deg) -> np.ndarray:
    """Aft displacement of the quarter-chord line d(r) = int_0^r tan(sweep) dr' [element];
    positive sweep moves the section behind the pitch axis (against the direction of motion)."""
    if not sweep_table_deg:
        return np.zeros_like(r)
    fine = np.linspace(0.0, radius, 2001)
    tan_l = np.tan(np.radians(table_at(sweep_table_deg, fine / radius, "sweep_table_deg")))
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (tan_l[1:] + tan_l[:-1]) * np.diff(fine))])
    return np.interp(r, fine, cum)


def hub_frame(shaft_b) -> np.ndarray:
    """R_bh (hub -> body) from the shaft direction z_h in B (must be a unit vector)."""
    z = np.asarray(shaft_b, dtype=float)
    ref = np.array([-1.0, 0.0, 0.0])                      # body aft
    x = ref - np.dot(ref, z) * z
    if np.linalg.norm(x) < 1e-6:                          # disk contains the body x axis
        ref = np.array([0.0, 0.0, 1.0])                   # body up
        x = ref - np.dot(ref, z) * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def disks_intersect(c1, n1, r1, c2, n2, r2, tol: float = 1e-9) -> bool:
    """Whether two flat disks (centre c, unit normal n, radius r) share a point."""
    c1, n1, c2, n2 = (np.asarray(v, dtype=float) for v in (c1, n1, c2, n2))
    d = np.cross(n1, n2)
    if np.linalg.norm(d) < 1e-9:                          # parallel planes
        if abs(np.dot(c2 - c1, n1)) > tol:
            return False
        return np.linalg.norm(c2 - c1) < r1 + r2
    d /= np.linalg.norm(d)
    # a point on the line where the two planes meet
    a = np.array([n1, n2, d])
    p0 = np.linalg.solve(a, np.array([np.dot(n1, c1), np.dot(n2, c2), np.dot(d, c1)]))
    spans = []
    for c, r in ((c1, r1), (c2, r2)):
        tc = np.dot(c - p0, d)
        dist2 = np.sum((p0 + tc * d - c) ** 2)
        if dist2 >= r * r:
            return False
        h = math.sqrt(r * r - dist2)
        spans.append((tc - h, tc + h))
    return max(spans[0][0], spans[1][0]) < min(spans[0][1], spans[1][1])
