"""Revolution-averaged loads and their derivatives with respect to the controls, from blade-
element theory with uniform momentum inflow: the trim's initial Jacobian (DESIGN.md §5.4).

The rotor copy is flown alone, at 10 deg steps, with a uniform induced velocity -v_i z_h from
Glauert's momentum relation (Glauert 1926; Johnson, *Rotorcraft Aeromechanics*, eq. 4.25):

    v_i = T / (2 rho A sqrt(V_ip^2 + (V_down + v_i)^2))

V_ip the in-plane and V_down the downward through-disk components of the free stream. The
derivatives are central differences of 0.5 deg on theta0, theta1c, theta1s.
"""
from __future__ import annotations

import math

import numpy as np

LOAD_ROWS = ("thrust", "torque", "force_x", "force_y", "force_z", "moment_x", "moment_y",
             "moment_z")


def glauert_inflow(thrust: float, rho: float, area: float, v_ip: float, v_down: float) -> float:
    """Uniform induced velocity (positive down through the disk) for a thrust, by Newton."""
    if thrust == 0.0:
        return 0.0
    sgn, T = math.copysign(1.0, thrust), abs(thrust)
    k = T / (2 * rho * area)
    v = math.sqrt(k) if v_ip == 0 and v_down <= 0 else k / max(math.hypot(v_ip, v_down), 1e-9)
    v = max(v, math.sqrt(k))
    for _ in range(50):
        w = math.hypot(v_ip, v_down + v)
        g = v * w - k
        dg = w + v * (v_down + v) / w
        step = g / dg
        v -= step
        if v < 0:
            v = 1e-6
        if abs(step) < 1e-10 * (1 + v):
            break
    return sgn * v


def averaged_loads(model, controls, v_air_b, v_i: float, state=None, revs: int = 2,
                   steps_per_rev: int = 36):
    """Loads averaged over the last revolution [LOAD_ROWS], and the final flap state."""
    nb, ne = model.nb, model.ne
    beta, dbeta = state if state is not None else (np.zeros(nb), np.zeros(nb))
    v_ind = np.broadcast_to(-v_i * model.z_h, (nb, ne, 3)).copy()
    om = np.zeros(3)
    dt = 2 * math.pi / model.omega / steps_per_rev
    acc = np.zeros(len(LOAD_ROWS))
    t = 0.0
    for k in range(revs * steps_per_rev):
        beta, dbeta = model.advance(t, dt, beta, dbeta, controls, v_air_b, om, v_ind)
        t += dt
        if k >= (revs - 1) * steps_per_rev:
            model.outputs(t, beta, dbeta, controls, v_air_b, om, v_ind)
            force, moment, thrust, torque = model.hub_loads(beta)
            acc += np.concatenate([[thrust, torque], force, moment])
    return acc / steps_per_rev, (beta, dbeta)


def trimmed_inflow_loads(model, controls, v_air_b, v_i0=None, iterations: int = 4):
    area = math.pi * model.R ** 2
    v_air = np.asarray(v_air_b, dtype=float)
    v_down = -float(np.dot(v_air, model.z_h))
    v_ip = float(np.linalg.norm(v_air + v_down * model.z_h))
    v_i = v_i0 if v_i0 is not None else 0.0
    state = None
    for _ in range(iterations):
        loads, state = averaged_loads(model, controls, v_air, v_i, state)
        v_new = glauert_inflow(loads[0], model.rho, area, v_ip, v_down)
        v_i = 0.5 * (v_i + v_new) if v_i else v_new
    return loads, v_i


def load_sensitivity(model, controls, v_air_b, delta: float = math.radians(0.5)) -> np.ndarray:
    """d loads / d controls [LOAD_ROWS, (theta0, theta1c, theta1s)] per radian."""
    base = np.asarray(controls, dtype=float)
    _, v_i = trimmed_inflow_loads(model, base, v_air_b)
    out = np.zeros((len(LOAD_ROWS), 3))
    for j in range(3):
        dc = np.zeros(3)
        dc[j] = delta
        plus, _ = trimmed_inflow_loads(model, base + dc, v_air_b, v_i, iterations=3)
        minus, _ = trimmed_inflow_loads(model, base - dc, v_air_b, v_i, iterations=3)
        out[:, j] = (plus - minus) / (2 * delta)
    return out
