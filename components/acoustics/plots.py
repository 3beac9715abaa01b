"""Plots (matplotlib, no pyplot state; Agg-safe): pressure histories split by term, max-pressure
SPL maps on planes and spheres (seed 000 Figs. 3-4, 8-11)."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .metrics import spl_max


def pressure_history(t, p_thickness, p_loading, title="", path=None):
    """Figure of p(t) for one observer: thickness, loading and their sum (Pa)."""
    fig = Figure(figsize=(7, 3.5), layout="constrained")
    ax = fig.add_subplot()
    t = np.asarray(t)
    ax.plot(t, p_thickness, label="thickness")
    ax.plot(t, p_loading, label="loading")
    ax.plot(t, np.asarray(p_thickness) + np.asarray(p_loading), "k", lw=1.5, label="total")
    ax.set_xlabel("observer time t (s)")
    ax.set_ylabel("acoustic pressure p' (Pa)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    if path:
        fig.savefig(path, dpi=120)
    return fig


def spl_map_sphere(azimuth_deg, elevation_deg, spl, title="", path=None):
    """Map of SPL (dB) [elevation, azimuth] on a sphere or hemisphere (azimuth-elevation chart)."""
    fig = Figure(figsize=(7, 3.8), layout="constrained")
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(azimuth_deg, elevation_deg, spl, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="max-pressure SPL (dB re 20 µPa)")
    ax.set_xlabel("azimuth (deg)")
    ax.set_ylabel("elevation (deg, + toward +z)")
    ax.set_title(title)
    if path:
        fig.savefig(path, dpi=120)
    return fig


def spl_map_plane(points, spl, title="", path=None):
    """Map of SPL (dB) [n1, n2] on a plane grid of points[n1, n2, 3], drawn in the plane's own
    coordinates (distances along its two edges, m)."""
    pts = np.asarray(points, float)
    o = pts[0, 0]
    e1 = pts[-1, 0] - o
    e2 = pts[0, -1] - o
    u1 = e1 / max(np.linalg.norm(e1), 1e-300)
    u2 = e2 / max(np.linalg.norm(e2), 1e-300)
    s1 = (pts - o) @ u1
    s2 = (pts - o) @ u2
    fig = Figure(figsize=(5.5, 4.5), layout="constrained")
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(s1, s2, spl, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="max-pressure SPL (dB re 20 µPa)")
    ax.set_aspect("equal")
    ax.set_xlabel("along edge 1 (m)")
    ax.set_ylabel("along edge 2 (m)")
    ax.set_title(title)
    if path:
        fig.savefig(path, dpi=120)
    return fig


def component_maps(comp, term="total", rotor=None, window_s=None, prefix=None):
    """Max-pressure SPL maps of every plane, sphere and hemisphere group of an Acoustics
    component over the last ``window_s`` seconds of final observer time (default: all).
    Returns {group name: Figure}; saves ``<prefix><group>.png`` if prefix is given."""
    t = comp.times()
    p = comp.pressure(term, rotor)
    if window_s is not None:
        p = p[:, t >= t[-1] - window_s]
    spl = spl_max(p)
    obs = comp.observers()
    figs = {}
    for g in obs.groups:
        sl = slice(g.start, g.start + g.size)
        path = f"{prefix}{g.name}.png" if prefix else None
        if g.type in ("sphere", "hemisphere"):
            figs[g.name] = spl_map_sphere(g.axes["azimuth_deg"], g.axes["elevation_deg"],
                                          spl[sl].reshape(g.shape), f"{g.name}: {term}", path)
        elif g.type == "plane":
            figs[g.name] = spl_map_plane(obs.positions[sl].reshape(g.shape + (3,)),
                                         spl[sl].reshape(g.shape), f"{g.name}: {term}", path)
    return figs
