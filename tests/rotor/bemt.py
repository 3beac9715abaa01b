"""Independent blade-element momentum theory for axial flight (no tip loss), the reference the
co-simulated rotor + finite-state inflow is checked against (Leishman, Principles of Helicopter
Aerodynamics, §3.5: dT = 4 pi rho r v (V_c + v) dr on each annulus, solved with the section
force from the same airfoil tables)."""
import math

import numpy as np
from scipy.optimize import brentq


def bemt_hover(r, dr, chord, theta, omega, n_blades, foil, rho, c_sound, v_climb=0.0):
    """Thrust, power and the induced velocity per annulus [element]."""
    v_out = np.zeros_like(r)
    thrust = power = 0.0
    for k, (rk, ck, tk) in enumerate(zip(r, chord, theta)):
        ut = omega * rk

        def section(v):
            up = v_climb + v
            u2 = ut * ut + up * up
            phi = math.atan2(up, ut)
            cl, cd = foil.coefficients(tk - phi, math.sqrt(u2) / c_sound)
            q = 0.5 * rho * u2 * ck * n_blades
            return q * (cl * math.cos(phi) - cd * math.sin(phi)), q * (cl * math.sin(phi)
                                                                        + cd * math.cos(phi))

        def balance(v):
            return section(v)[0] - 4 * math.pi * rho * rk * v * (v_climb + v)

        v = brentq(balance, 0.0, 0.5 * ut + 50.0, xtol=1e-12)
        dT, dQ = section(v)
        v_out[k] = v
        thrust += dT * dr[k]
        power += dQ * rk * omega * dr[k]
    return thrust, power, v_out
