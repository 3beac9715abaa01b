"""Plots of one rotor's inflow (matplotlib, Agg): the induced velocity over the disk (seed 000
Fig. 5 style) and the axial velocity along the rotor axis above and below the disk (Fig. 1b).
Both take an Inflow or ActuatorDisk component after it has run (or been initialised)."""
from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def disk_grid(radius: float, n_r: int = 30, n_psi: int = 73):
    """Polar grid over the disk: r [m] (n_r,), ψ [rad] (n_psi,), points [r, ψ, xyz] (hub frame)."""
    r = radius * np.linspace(0.0, 0.98, n_r)
    psi = np.linspace(0.0, 2 * math.pi, n_psi)
    pts = np.zeros((n_r, n_psi, 3))
    pts[..., 0] = r[:, None] * np.cos(psi)[None, :]
    pts[..., 1] = r[:, None] * np.sin(psi)[None, :]
    return r, psi, pts


def plot_disk_inflow(component, path=None, ax=None, n_r: int = 30, n_psi: int = 73,
                     title: str | None = None):
    """Filled polar contour of the downwash −v_z [m/s] on the disk (z = 0⁺, hub frame; ψ from
    x_h counter-clockwise seen from above). Returns the figure."""
    r, psi, pts = disk_grid(component.radius, n_r, n_psi)
    v = component.velocity_at(pts.reshape(-1, 3)).reshape(pts.shape)
    if ax is None:
        fig, ax = plt.subplots(subplot_kw={"projection": "polar"}, figsize=(5.5, 4.5))
    else:
        fig = ax.figure
    cs = ax.contourf(psi, r / component.radius, -v[..., 2], levels=20, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="downwash −v_z [m/s]")
    ax.set_title(title or f"{component.name}: induced velocity over the disk")
    if path:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    return fig


def axis_profile(component, z_over_r=(-3.0, 3.0), n: int = 121):
    """(z [m], v_z [m/s]) along the rotor axis (hub frame, z > 0 above the disk)."""
    z = component.radius * np.linspace(z_over_r[0], z_over_r[1], n)
    pts = np.zeros((n, 3))
    pts[:, 2] = z
    return z, component.velocity_at(pts)[:, 2]


def plot_axis_profile(component, path=None, ax=None, z_over_r=(-3.0, 3.0), classical: bool = True):
    """v_z along the axis above and below the disk; with classical=True also the uniformly
    loaded actuator disk's w(z) = w0 [1 + z'/√(R² + z'²)] (z' = −z downstream), w0 from the
    component's λ_m. Returns the figure."""
    z, vz = axis_profile(component, z_over_r)
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 4))
    else:
        fig = ax.figure
    rad = component.radius
    ax.plot(-vz, z / rad, label="finite-state (Morillo above, Fei below)")
    if classical:
        w0 = float(component["lambda_m"]) * component.omega_r
        zd = -z
        ax.plot(w0 * (1 + zd / np.sqrt(rad ** 2 + zd ** 2)), z / rad, "--",
                label="actuator disk, uniform loading")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("downwash −v_z [m/s]")
    ax.set_ylabel("z / R (above the disk > 0)")
    ax.legend()
    ax.set_title(f"{component.name}: axial velocity on the rotor axis")
    if path:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    return fig
