"""Figures like seed 000 Figs. 5-14 (matplotlib, no pyplot state, Agg-safe), from
:mod:`analysis` data. Each function takes runs (interacting and/or isolated) and a path,
writes one PNG and returns the path."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.tri import Triangulation

from .analysis import DiskSamples

DPI = 110


def _disk_axes(ax, s: DiskSamples, vmin, vmax, cmap="viridis"):
    tri = Triangulation(s.x, s.y)
    m = ax.tripcolor(tri, s.value, shading="gouraud", vmin=vmin, vmax=vmax, cmap=cmap)
    th = np.linspace(0, 2 * np.pi, 200)
    ax.plot(s.radius * np.cos(th), s.radius * np.sin(th), "k", lw=0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x_h (m)")
    ax.set_ylabel("y_h (m)")
    return m


def disk_panels(panels: list[tuple[str, DiskSamples]], title: str, path, diverging=False):
    """One disk map per panel (seed 000 Figs. 5-7 inflow, Fig. 12 V_psi), common colour scale."""
    vals = np.concatenate([s.value for _, s in panels])
    lo, hi = np.percentile(vals, [1, 99])
    if diverging:
        hi = max(abs(lo), abs(hi))
        lo = -hi
    fig = Figure(figsize=(4.2 * len(panels) + 0.8, 4.2), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    m = None
    for ax, (name, s) in zip(axes, panels):
        m = _disk_axes(ax, s, lo, hi, "RdBu_r" if diverging else "viridis")
        ax.set_title(name, fontsize=10)
    fig.colorbar(m, ax=list(axes), label=panels[0][1].what, shrink=0.85)
    fig.suptitle(title, fontsize=11)
    fig.savefig(path, dpi=DPI)
    return path


def polar_spl_panels(panels: list[tuple[str, tuple]], title: str, path, diverging=False,
                     label="max-pressure SPL (dB re 20 µPa)"):
    """Maps on the radial observer lines (seed 000 Figs. 8-11, 13): each panel is
    (name, (azimuth_deg[a], radius_m[r], map[a, r])), drawn in the observer plane."""
    allv = np.concatenate([p[1][2].ravel() for p in panels])
    lo, hi = float(np.min(allv)), float(np.max(allv))
    if diverging:
        hi = max(abs(lo), abs(hi), 1e-3)
        lo = -hi
    fig = Figure(figsize=(4.2 * len(panels) + 0.8, 4.2), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False, subplot_kw={"projection": "polar"})[0]
    m = None
    for ax, (name, (az, rad, vals)) in zip(axes, panels):
        az_c = np.radians(np.append(az, az[0] + 360.0))
        vals_c = np.vstack([vals, vals[:1]])
        A, Rr = np.meshgrid(az_c, rad, indexing="ij")
        m = ax.pcolormesh(A, Rr, vals_c, shading="gouraud", vmin=lo, vmax=hi,
                          cmap="RdBu_r" if diverging else "viridis")
        ax.set_ylim(0, rad.max())
        ax.set_title(name, fontsize=10)
        ax.tick_params(labelsize=7)
    fig.colorbar(m, ax=list(axes), label=label, shrink=0.85)
    fig.suptitle(title, fontsize=11)
    fig.savefig(path, dpi=DPI)
    return path


def pressure_histories(panels: list[tuple[str, np.ndarray, dict]], title: str, path):
    """Pressure histories at one observer (seed 000 Fig. 14): each panel is (name, t[time],
    {term: p[time]}); times are shown from the start of the window."""
    fig = Figure(figsize=(4.6 * len(panels) + 0.6, 3.6), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False, sharey=True)[0]
    for ax, (name, t, terms) in zip(axes, panels):
        for term, p in terms.items():
            ax.plot(t - t[0], p, lw=1.6 if term == "total" else 1.0,
                    color="k" if term == "total" else None, label=term)
        ax.set_xlabel("observer time in the window (s)")
        ax.set_title(name, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("acoustic pressure p' (Pa)")
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=11)
    fig.savefig(path, dpi=DPI)
    return path


def radial_profiles(curves: list[tuple[str, np.ndarray, np.ndarray]], title: str, path,
                    ylabel: str):
    """Azimuth-averaged profiles (e.g. the axisymmetry of the hover map): (label, x, y)."""
    fig = Figure(figsize=(5.5, 3.6), layout="constrained")
    ax = fig.add_subplot()
    for name, x, y in curves:
        ax.plot(x, y, marker="o", ms=3, label=name)
    ax.set_xlabel("distance from the centre (m)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.savefig(path, dpi=DPI)
    return path
